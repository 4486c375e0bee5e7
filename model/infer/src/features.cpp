#include "mrta/infer/features.h"

#include "mrta/sim/policy.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace mrta::infer {

Scales ScalesOf(const sim::Scenario& s) {
  Scales sc;
  sc.lengthKm = std::max(s.widthKm, s.heightKm);
  sc.timeH = 10.0 * sc.lengthKm / s.fleet.speedKmh;
  return sc;
}

std::vector<float> NodeFeatures(const sim::Problem& p) {
  const Scales sc = ScalesOf(p.scenario());
  std::vector<float> f(static_cast<size_t>(p.NumNodes()) * 3);
  for (int k = 0; k < p.NumNodes(); ++k) {
    f[3 * k + 0] = static_cast<float>(p.X(k) / sc.lengthKm);
    f[3 * k + 1] = static_cast<float>(p.Y(k) / sc.lengthKm);
    f[3 * k + 2] = k == 0 ? 0.0f : static_cast<float>(p.DeadlineH(k) / sc.timeH);
  }
  return f;
}

int EffectiveNeighbours(int k, int tasks) { return std::max(0, std::min(k, tasks - 1)); }

std::vector<int> Neighbours(const sim::Problem& p, int k) {
  const int n = p.NumTasks();
  const int ke = EffectiveNeighbours(k, n);
  std::vector<int> out(static_cast<size_t>(n) * ke);
  std::vector<std::pair<double, int>> cand(n > 0 ? n - 1 : 0);
  for (int i = 1; i <= n; ++i) {
    size_t c = 0;
    for (int j = 1; j <= n; ++j) {
      if (j == i) continue;
      const double dx = p.X(i) - p.X(j), dy = p.Y(i) - p.Y(j);
      cand[c++] = {dx * dx + dy * dy, j};
    }
    std::partial_sort(cand.begin(), cand.begin() + ke, cand.end());
    for (int m = 0; m < ke; ++m) out[static_cast<size_t>(i - 1) * ke + m] = cand[m].second;
  }
  return out;
}

void ComputeDecisionFeatures(const sim::Mission& m, const ModelConfig& config, DecisionFeatures* out) {
  const sim::Problem& p = m.problem();
  const sim::Fleet& fleet = p.scenario().fleet;
  const Scales sc = ScalesOf(p.scenario());
  const int robots = m.NumRobots();
  if (config.context == ContextKind::kPaper && robots != config.robots) {
    throw std::invalid_argument("this policy's paper context is built for " + std::to_string(config.robots) +
                                " robots, the mission has " + std::to_string(robots) +
                                " (a pooled policy flies any fleet size)");
  }
  const int me = m.Robot();
  const sim::RobotState& self = m.robot(me);
  const double now = m.NowH();
  auto rangeFrac = [&](const sim::RobotState& r) { return static_cast<float>(r.rangeKm / fleet.rangeKm); };
  auto loadFrac = [&](const sim::RobotState& r) {
    return static_cast<float>(static_cast<double>(r.load) / fleet.capacity);
  };
  out->current = self.node;
  out->own[0] = static_cast<float>(now / sc.timeH);
  out->own[1] = rangeFrac(self);
  out->own[2] = loadFrac(self);
  if (config.context == ContextKind::kPaper) {
    out->others.clear();
    out->robots.resize(4 * static_cast<size_t>(robots));
    for (int r = 0; r < robots; ++r) {
      const sim::RobotState& rs = m.robot(r);
      float* f = &out->robots[4 * static_cast<size_t>(r)];
      if (m.Lost(r)) {  // a lost robot's slot: all zero (docs/model.md#dynamic-missions)
        std::fill(f, f + 4, 0.0f);
        continue;
      }
      f[0] = static_cast<float>(p.X(rs.node) / sc.lengthKm);
      f[1] = static_cast<float>(p.Y(rs.node) / sc.lengthKm);
      f[2] = rangeFrac(rs);
      f[3] = loadFrac(rs);
    }
    return;
  }
  // The other robots not lost (all of them in a static mission).
  int others = 0;
  for (int r = 0; r < robots; ++r) others += r != me && !m.Lost(r);
  out->robots.assign(1, static_cast<float>(others / 20.0));
  out->others.resize(static_cast<size_t>(others) * kOtherFeatures);
  size_t o = 0;
  for (int r = 0; r < robots; ++r) {
    if (r == me || m.Lost(r)) continue;
    const sim::RobotState& rs = m.robot(r);
    float* f = &out->others[o];
    f[0] = static_cast<float>(p.X(rs.node) / sc.lengthKm);
    f[1] = static_cast<float>(p.Y(rs.node) / sc.lengthKm);
    f[2] = rangeFrac(rs);
    f[3] = loadFrac(rs);
    f[4] = static_cast<float>((rs.arrivalH - now) / sc.timeH);
    o += kOtherFeatures;
  }
}

void DynamicFeatures(const float* f, int nodes, int current, float timeFeature, float* distance, float* slack) {
  const float cx = f[3 * current], cy = f[3 * current + 1];
  for (int j = 0; j < nodes; ++j) {
    const float dx = f[3 * j] - cx, dy = f[3 * j + 1] - cy;
    const float dist = std::sqrt(dx * dx + dy * dy);
    distance[j] = dist;
    slack[j] = j == 0 ? 0.0f : f[3 * j + 2] - timeFeature - dist * kTravelPerLength;
  }
}

void RivalFeatures(const sim::Mission& m, const uint8_t* mask, float* out) {
  const sim::Problem& p = m.problem();
  const int here = m.robot(m.Robot()).node;
  const double speed = p.scenario().fleet.speedKmh;
  out[0] = 0.0f;
  for (int j = 1; j < p.NumNodes(); ++j) {
    out[j] = mask[j] && sim::AnotherRobotSooner(m, j, m.NowH() + p.Dist(here, j) / speed) ? 1.0f : 0.0f;
  }
}

namespace {

/// True if robot r (not the deciding one) can reach task j before its deadline:
/// straight (sim::StraightArrivalH) or through the depot (refilled there).
bool RobotInTime(const sim::Mission& m, int r, int j) {
  if (m.Lost(r)) return false;
  const sim::Problem& p = m.problem();
  const double deadline = p.DeadlineH(j), speed = p.scenario().fleet.speedKmh;
  if (sim::StraightArrivalH(m, r, j) < deadline) return true;
  const sim::RobotState& o = m.robot(r);
  return o.node != 0 && p.Servable(j) && o.arrivalH + (p.HomeKm(o.node) + p.HomeKm(j)) / speed < deadline;
}

bool AnotherRobotInTime(const sim::Mission& m, int j) {
  for (int r = 0; r < m.NumRobots(); ++r) {
    if (r != m.Robot() && RobotInTime(m, r, j)) return true;
  }
  return false;
}

}  // namespace

void LastChanceFeatures(const sim::Mission& m, const uint8_t* mask, float* out) {
  out[0] = 0.0f;
  for (int j = 1; j < m.problem().NumNodes(); ++j) {
    out[j] = mask[j] && sim::ReachableInTime(m, j) && !AnotherRobotInTime(m, j) ? 1.0f : 0.0f;
  }
}

void FleetHats(int robots, float* out) {
  const float r = static_cast<float>(std::min(30, std::max(5, robots)));
  for (int k = 0; k < kFleetCodes; ++k) out[k] = std::max(0.0f, 1.0f - std::fabs(r - 5.0f * (k + 1)) / 5.0f);
}

float CoverFraction(int others) { return 1.0f / static_cast<float>(1 + others); }

uint8_t CoverCode(float fraction) {
  if (fraction == 0.0f) return 0;
  return static_cast<uint8_t>(std::min(255L, std::lround(1.0f / fraction)));
}

void CoverFeatures(const sim::Mission& m, const uint8_t* mask, float* out) {
  out[0] = 0.0f;
  for (int j = 1; j < m.problem().NumNodes(); ++j) {
    out[j] = 0.0f;
    if (!mask[j] || !sim::ReachableInTime(m, j)) continue;
    int others = 0;
    for (int r = 0; r < m.NumRobots(); ++r) others += r != m.Robot() && RobotInTime(m, r, j);
    out[j] = CoverFraction(std::min(others, 254));
  }
}

void ActionSet::Compute(const sim::Mission& m, ActionKind kind) {
  const sim::NodeSpan feasible = m.FeasibleNodes();
  m_mask = m.Mask();
  m_nodes = feasible;
  if (kind == ActionKind::kRules) return;
  m_ownNodes.clear();
  for (int k : feasible) {
    if (k == 0 || sim::ReachableInTime(m, k)) m_ownNodes.push_back(k);
  }
  if (m_ownNodes.empty() || m_ownNodes.size() == feasible.size()) return;  // nothing timely, or nothing late
  m_ownMask.assign(static_cast<size_t>(m.problem().NumNodes()), 0);
  for (int k : m_ownNodes) m_ownMask[k] = 1;
  m_mask = m_ownMask.data();
  m_nodes = sim::NodeSpan{m_ownNodes.data(), m_ownNodes.size()};
}

}  // namespace mrta::infer
