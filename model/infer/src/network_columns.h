// The columns a decision's kernels run over, for network_kernels.cpp (native and web
// builds alike), after the build's kernel header (which defines MRTA_KERNEL).
#pragma once

#include <algorithm>
#include <cstddef>
#include <limits>
#include <vector>

#include "mrta/sim/mission.h"

namespace mrta::infer::MRTA_ISA_NAMESPACE {
namespace {

/// The sum of x[at[i]] over i < n, in four running sums by i % 4: the same grouping for the
/// same nodes wherever their columns are.
MRTA_KERNEL float SumAt(const float* x, const int* at, int n) {
  float s[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    for (int k = 0; k < 4; ++k) s[k] += x[at[i + k]];
  }
  for (int k = 0; i < n; ++i, ++k) s[k] += x[at[i]];
  return (s[0] + s[1]) + (s[2] + s[3]);
}

/// The `rows` rows (`stride` apart) of `from` at nodes[0, used), into `to`, `width` (a
/// multiple of kTile) columns wide, padded with `pad`: feature-major (row r's columns
/// contiguous) for kTile == 0; else in tiles of kTile columns, each holding its columns'
/// rows one after the other (row r of the tile at r * kTile), so that a block of
/// columns reads one contiguous run of memory, not a cache line from each of `rows`
/// streams.
template <int kTile, typename Buffer>
void GatherColumns(const float* from, int rows, int stride, const int* nodes, int used, int width, float pad, Buffer* to) {
  to->resize(static_cast<size_t>(rows) * width);
  float* out = to->data();
  if (kTile == 0 || rows == 1) {
    for (int r = 0; r < rows; ++r) {
      const float* src = from + static_cast<size_t>(r) * stride;
      float* dst = out + static_cast<size_t>(r) * width;
      for (int i = 0; i < used; ++i) dst[i] = src[nodes[i]];
      std::fill(dst + used, dst + width, pad);
    }
    return;
  }
  const int tile = kTile > 0 ? kTile : 1;
  for (int c0 = 0; c0 < width; c0 += tile) {
    float* dst = out + static_cast<size_t>(c0) * rows;
    const int n = std::max(0, std::min(tile, used - c0));
    for (int r = 0; r < rows; ++r, dst += tile) {
      const float* src = from + static_cast<size_t>(r) * stride;
      for (int i = 0; i < n; ++i) dst[i] = src[nodes[c0 + i]];
      std::fill(dst + n, dst + tile, pad);
    }
  }
}

/// The columns a decision runs over: the depot and the mission's active tasks
/// (sim::Mission::ActiveNodes: a visited or expired task is never feasible again),
/// ascending, with their glimpse and logit keys copied feature-major, `Width()` (a
/// multiple of kNodes) apart. Rebuilt when an eighth of the columns, and at least a whole
/// block, hold tasks no longer active (a gather of every live key each time, so a
/// mission pays for about 8 log(N) of them, against a decision's pass over the same
/// keys), or when a feasible node is missing (the encoding now serves another mission of
/// its problem, or a task was put back). A node's arithmetic is the same in any column,
/// and the sums run over the feasible nodes in node order (SumAt), so the decisions do
/// not depend on the layout. The keys are laid out as GatherColumns<kTile> (kTile a
/// multiple of kNodes, or 0). One per Encoding; not thread-safe.
template <int kNodes, int kTile, typename Floats>
class LiveColumns {
 public:
  /// Forgets the layout (a new encoding).
  void Reset() { m_nodes.clear(); }

  /// Makes the layout fit `mission`'s decision, whose feasible nodes are `feasible`; keys
  /// and logitKeys are the encoding's d rows of `stride` (every node's) columns.
  /// With kTile != 0 (native builds) the layout keeps the columns' value rows too
  /// (`values`: the encoding's (N + 1) x d, node-major), in column order.
  MRTA_KERNEL void Update(const sim::Mission& mission, const sim::NodeSpan& feasible, const float* keys, const float* logitKeys,
                          const float* values, int d, int stride) {
    const int nodes = mission.problem().NumNodes();
    const sim::NodeSpan active = mission.ActiveNodes();
    bool rebuild = m_nodes.empty() || static_cast<int>(m_column.size()) != nodes;
    for (size_t i = 0; !rebuild && i < feasible.size(); ++i) rebuild = m_column[feasible[i]] < 0;
    if (!rebuild) {
      int live = 0;  // the active nodes with a column (the depot is one)
      for (const int j : active) live += m_column[j] >= 0;
      const int used = static_cast<int>(m_nodes.size()), dead = used - live;
      rebuild = RoundUp(live) < m_width && 8 * dead >= used;
    }
    if (rebuild) {
      m_nodes.clear();
      m_column.assign(static_cast<size_t>(nodes), -1);
      for (const int j : feasible) m_column[j] = 0;  // kept whatever the active list says
      for (const int j : active) m_column[j] = 0;
      m_column[0] = 0;
      for (int j = 0; j < nodes; ++j) {
        if (m_column[j] < 0) continue;
        m_column[j] = static_cast<int>(m_nodes.size());
        m_nodes.push_back(j);
      }
      m_width = RoundUp(static_cast<int>(m_nodes.size()));
      m_all = m_width >= stride;  // nothing to drop: the encoding's own columns
      if (m_all) {
        for (int j = 0; j < nodes; ++j) m_column[j] = j;
        m_nodes.resize(static_cast<size_t>(nodes));
        for (int j = 0; j < nodes; ++j) m_nodes[j] = j;
        m_width = stride;
      }
      if (!m_all || kTile != 0) {
        const int used = static_cast<int>(m_nodes.size());
        GatherColumns<kTile>(keys, d, stride, m_nodes.data(), used, m_width, 0.0f, &m_keys);
        GatherColumns<kTile>(logitKeys, d, stride, m_nodes.data(), used, m_width, 0.0f, &m_logitKeys);
      }
      if (!m_all && kTile != 0) {
        m_values.resize(m_nodes.size() * static_cast<size_t>(d));
        for (size_t i = 0; i < m_nodes.size(); ++i) {
          std::copy_n(values + static_cast<size_t>(m_nodes[i]) * d, d, m_values.data() + i * d);
        }
      }
    }
    m_valuesAt = m_all ? values : m_values.data();
    const bool own = m_all && kTile == 0;  // the encoding's arrays themselves
    m_keysAt = own ? keys : m_keys.data();
    m_logitKeysAt = own ? logitKeys : m_logitKeys.data();
    m_feasibleColumn.resize(feasible.size());
    for (size_t i = 0; i < feasible.size(); ++i) m_feasibleColumn[i] = m_column[feasible[i]];
  }

  int Width() const { return m_width; }
  /// The node of each of the first Used() columns (the rest are padding).
  const int* Nodes() const { return m_nodes.data(); }
  int Used() const { return static_cast<int>(m_nodes.size()); }
  /// The glimpse and logit keys of the columns, d rows in GatherColumns<kTile>'s layout.
  const float* Keys() const { return m_keysAt; }
  const float* LogitKeys() const { return m_logitKeysAt; }
  /// kTile != 0: the value rows of the columns, in column order.
  const float* Values() const { return m_valuesAt; }
  /// The column of each feasible node given to Update().
  const int* FeasibleColumns() const { return m_feasibleColumn.data(); }

  /// `rows` rows of per-node values (`stride` apart) in the layout's columns, padded with
  /// `pad`; `from` itself when the layout is every node.
  template <typename Buffer>
  const float* Gather(const float* from, int rows, int stride, float pad, Buffer* to) const {
    if (m_all) return from;
    GatherColumns<0>(from, rows, stride, m_nodes.data(), static_cast<int>(m_nodes.size()), m_width, pad, to);
    return to->data();
  }

  /// 0 at the columns of feasible nodes (mask), -inf elsewhere and in the padding.
  MRTA_KERNEL const float* Penalty(const uint8_t* mask) {
    constexpr float kInf = std::numeric_limits<float>::infinity();
    m_penalty.assign(static_cast<size_t>(m_width), -kInf);
    for (size_t i = 0; i < m_nodes.size(); ++i) m_penalty[i] = mask[m_nodes[i]] ? 0.0f : -kInf;
    return m_penalty.data();
  }

 private:
  static int RoundUp(int n) { return (n + kNodes - 1) / kNodes * kNodes; }

  std::vector<int> m_nodes;           // the node of each column
  std::vector<int> m_column;          // per node, its column or -1
  std::vector<int> m_feasibleColumn;  // this decision's
  int m_width = 0;
  bool m_all = false;
  Floats m_keys, m_logitKeys, m_penalty, m_values;
  const float* m_valuesAt = nullptr;
  const float* m_keysAt = nullptr;
  const float* m_logitKeysAt = nullptr;
};

/// A decision over few feasible nodes (late in a mission) runs over a compact copy of just
/// their keys and features: feasible node i in column i, `Width()` their count rounded up
/// to kNodes, keys as GatherColumns<kTile>. Per decision; not thread-safe.
template <int kNodes, int kTile, typename Floats>
class FeasibleColumns {
 public:
  void Update(const sim::NodeSpan& feasible, const float* keys, const float* logitKeys, int d, int stride) {
    constexpr float kInf = std::numeric_limits<float>::infinity();
    m_feasible = feasible;
    const int count = static_cast<int>(feasible.size());
    m_width = (count + kNodes - 1) / kNodes * kNodes;
    GatherColumns<kTile>(keys, d, stride, feasible.first, count, m_width, 0.0f, &m_keys);
    GatherColumns<kTile>(logitKeys, d, stride, feasible.first, count, m_width, 0.0f, &m_logitKeys);
    m_penalty.assign(static_cast<size_t>(m_width), -kInf);
    std::fill(m_penalty.begin(), m_penalty.begin() + count, 0.0f);  // every column feasible
    m_columns.resize(static_cast<size_t>(count));
    for (int i = 0; i < count; ++i) m_columns[i] = i;
  }
  int Width() const { return m_width; }
  const float* Keys() const { return m_keys.data(); }
  const float* LogitKeys() const { return m_logitKeys.data(); }
  const float* Penalty() const { return m_penalty.data(); }
  const int* Columns() const { return m_columns.data(); }
  /// One row of per-node values (`from`, every node's) in the columns, padded with 0.
  template <typename Buffer>
  const float* Gather(const float* from, int stride, Buffer* to) const {
    GatherColumns<0>(from, 1, stride, m_feasible.first, static_cast<int>(m_feasible.size()), m_width, 0.0f, to);
    return to->data();
  }

 private:
  sim::NodeSpan m_feasible;
  int m_width = 0;
  Floats m_keys, m_logitKeys, m_penalty;
  std::vector<int> m_columns;  // 0, 1, ...
};

}  // namespace
}  // namespace mrta::infer::MRTA_ISA_NAMESPACE
