#include "mrta/infer/features.h"

#include "mrta/sim/policy.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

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

namespace {

/// The tasks in square cells of a grid over their bounding box, about two a cell; each
/// cell's tasks in ascending order.
class TaskGrid {
 public:
  explicit TaskGrid(const sim::Problem& p) {
    const int n = p.NumTasks();
    double minX = p.X(1), maxX = minX, minY = p.Y(1), maxY = minY;
    for (int j = 2; j <= n; ++j) {
      minX = std::min(minX, p.X(j)), maxX = std::max(maxX, p.X(j));
      minY = std::min(minY, p.Y(j)), maxY = std::max(maxY, p.Y(j));
    }
    m_minX = minX, m_minY = minY;
    const double extent = std::max(maxX - minX, maxY - minY);
    const double area = std::max((maxX - minX) * (maxY - minY), extent * extent / 1024.0);
    m_cellKm = extent > 0 ? std::sqrt(2.0 * area / n) : 1.0;
    // At most about 4 N cells however thin the box (the area's floor above).
    m_nx = std::min(n + 1, static_cast<int>((maxX - minX) / m_cellKm) + 1);
    m_ny = std::min(n + 1, static_cast<int>((maxY - minY) / m_cellKm) + 1);
    // Counting sort of the tasks by cell; ascending within a cell.
    m_start.assign(static_cast<size_t>(m_nx) * m_ny + 1, 0);
    m_cell.resize(n + 1);
    for (int j = 1; j <= n; ++j) {
      m_cell[j] = Cell(p.X(j), p.Y(j));
      ++m_start[m_cell[j] + 1];
    }
    for (size_t c = 1; c < m_start.size(); ++c) m_start[c] += m_start[c - 1];
    m_tasks.resize(n);
    std::vector<int> fill(m_start.begin(), m_start.end() - 1);
    for (int j = 1; j <= n; ++j) m_tasks[fill[m_cell[j]]++] = j;
  }

  int Column(int cell) const { return cell % m_nx; }
  int Row(int cell) const { return cell / m_nx; }
  int Columns() const { return m_nx; }
  int Rows() const { return m_ny; }
  int CellOf(int task) const { return m_cell[task]; }
  double CellKm() const { return m_cellKm; }
  /// The tasks of the cell at (column, row).
  const int* Begin(int column, int row) const { return m_tasks.data() + m_start[Index(column, row)]; }
  const int* End(int column, int row) const { return m_tasks.data() + m_start[Index(column, row) + 1]; }

 private:
  int Index(int column, int row) const { return row * m_nx + column; }
  int Cell(double x, double y) const {
    const int cx = std::min(m_nx - 1, std::max(0, static_cast<int>((x - m_minX) / m_cellKm)));
    const int cy = std::min(m_ny - 1, std::max(0, static_cast<int>((y - m_minY) / m_cellKm)));
    return Index(cx, cy);
  }

  double m_minX = 0, m_minY = 0, m_cellKm = 1;
  int m_nx = 1, m_ny = 1;
  std::vector<int> m_start, m_cell, m_tasks;
};

}  // namespace

sim::Scenario KnownScenario(const sim::Problem& p, const uint8_t* known, std::vector<int>* rows) {
  sim::Scenario sub = p.scenario();
  sub.tasks.clear();
  sub.losses.clear();
  rows->clear();
  for (int k = 1; k < p.NumNodes(); ++k) {
    if (!known[k]) continue;
    sim::Task t = p.scenario().tasks[k - 1];
    t.releaseH = 0.0;
    sub.tasks.push_back(t);
    rows->push_back(k);
  }
  return sub;
}

std::vector<int> Neighbours(const sim::Problem& p, int k) {
  const int n = p.NumTasks();
  const int ke = EffectiveNeighbours(k, n);
  std::vector<int> out(static_cast<size_t>(n) * ke);
  if (ke == 0) return out;
  const TaskGrid grid(p);
  // Per task, the (squared distance, index) pairs of the cells in rings 0, 1, 2, ... around
  // its own, until the k-th smallest is nearer than anything outside them: a task outside
  // ring r lies at least r cells' widths away (less a margin for the rounding of the cell
  // arithmetic), so it could not be among the k smallest pairs, ties included. The pairs
  // and their order are then those of a sort of all N - 1 (the definition).
  std::vector<std::pair<double, int>> cand;
  for (int i = 1; i <= n; ++i) {
    const int cx = grid.Column(grid.CellOf(i)), cy = grid.Row(grid.CellOf(i));
    cand.clear();
    for (int r = 0;; ++r) {
      for (int y = cy - r; y <= cy + r; ++y) {
        if (y < 0 || y >= grid.Rows()) continue;
        const bool edge = y == cy - r || y == cy + r;
        for (int x = cx - r; x <= cx + r; x += edge ? 1 : 2 * r) {
          if (x >= 0 && x < grid.Columns()) {
            for (const int* t = grid.Begin(x, y); t != grid.End(x, y); ++t) {
              const int j = *t;
              if (j == i) continue;
              const double dx = p.X(i) - p.X(j), dy = p.Y(i) - p.Y(j);
              cand.push_back({dx * dx + dy * dy, j});
            }
          }
        }
      }
      const bool everything = cx - r <= 0 && cy - r <= 0 && cx + r >= grid.Columns() - 1 && cy + r >= grid.Rows() - 1;
      if (everything) break;
      if (static_cast<int>(cand.size()) < ke) continue;
      // The k-th smallest is nearer than `outside` exactly when k of them are.
      const double outside = r * grid.CellKm() * (1.0 - 1e-9), limit = outside * outside;
      int nearer = 0;
      for (const auto& c : cand) nearer += c.first < limit;
      if (nearer >= ke) break;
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

namespace {

/// DynamicFeatures of node j from node features f, the current node at (cx, cy).
inline void DynamicAt(const float* f, int j, float cx, float cy, float timeFeature, float* distance, float* slack) {
  const float dx = f[3 * j] - cx, dy = f[3 * j + 1] - cy;
  const float dist = std::sqrt(dx * dx + dy * dy);
  *distance = dist;
  *slack = j == 0 ? 0.0f : f[3 * j + 2] - timeFeature - dist * kTravelPerLength;
}

}  // namespace

void DynamicFeatures(const float* f, int nodes, int current, float timeFeature, float* distance, float* slack) {
  const float cx = f[3 * current], cy = f[3 * current + 1];
  for (int j = 0; j < nodes; ++j) DynamicAt(f, j, cx, cy, timeFeature, &distance[j], &slack[j]);
}

void DynamicFeaturesAt(const float* f, const int* at, int count, int width, int current, float timeFeature, float* distance,
                       float* slack) {
  const float cx = f[3 * current], cy = f[3 * current + 1];
  for (int i = 0; i < count; ++i) DynamicAt(f, at[i], cx, cy, timeFeature, &distance[i], &slack[i]);
  std::fill(distance + count, distance + width, 0.0f);
  std::fill(slack + count, slack + width, 0.0f);
}

namespace {

/// RivalFeatures' definition at task j: sim::AnotherRobotSooner than the deciding robot
/// flying there straight.
float RivalAt(const sim::Mission& m, int j) {
  const sim::Problem& p = m.problem();
  const double mine = m.NowH() + p.Dist(m.robot(m.Robot()).node, j) / p.scenario().fleet.speedKmh;
  return sim::AnotherRobotSooner(m, j, mine) ? 1.0f : 0.0f;
}

}  // namespace

void RivalFeatures(const sim::Mission& m, const uint8_t* mask, float* out) {
  out[0] = 0.0f;
  for (int j = 1; j < m.problem().NumNodes(); ++j) out[j] = mask[j] ? RivalAt(m, j) : 0.0f;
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

namespace {

/// in[j] = whether a robot in state (x, y, arrival, range, ...) reaches task j in time, for
/// j = 1..n: RobotInTime's tests with its expressions (sim::StraightArrivalH, Dist), lane by
/// lane. sqrt, + and / are correctly rounded in every lane and FMA contraction is off, so
/// the wider clones give the same flags (as sim's NeedKm).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__EMSCRIPTEN__)
__attribute__((target_clones("avx512f", "avx2", "default")))
#endif
void InTimeColumn(const double* __restrict xs, const double* __restrict ys, const double* __restrict home,
                  const double* __restrict deadline, const uint8_t* __restrict servable, int n, double x, double y,
                  double arrivalH, double rangeKm, bool loaded, bool atDepot, double homeKm, double speed,
                  uint8_t* __restrict in) {
  for (int j = 1; j <= n; ++j) {
    const double dx = x - xs[j], dy = y - ys[j];
    const double there = std::sqrt(dx * dx + dy * dy);
    const bool straight = loaded && !(rangeKm < there + home[j]) && arrivalH + there / speed < deadline[j];
    const bool depot = !atDepot && servable[j] && arrivalH + (homeKm + home[j]) / speed < deadline[j];
    in[j] = straight | depot;
  }
}

/// out[j] = sim::StraightArrivalH of a robot in state (x, y, arrival, range, loaded) at task
/// j, for j = 1..n, with its expressions lane by lane (the same numbers, as InTimeColumn).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__EMSCRIPTEN__)
__attribute__((target_clones("avx512f", "avx2", "default")))
#endif
void ArrivalColumn(const double* __restrict xs, const double* __restrict ys, const double* __restrict home, int n,
                   double x, double y, double arrivalH, double rangeKm, bool loaded, double speed,
                   double* __restrict out) {
  constexpr double kNever = std::numeric_limits<double>::infinity();
  for (int j = 1; j <= n; ++j) {
    const double dx = x - xs[j], dy = y - ys[j];
    const double there = std::sqrt(dx * dx + dy * dy);
    out[j] = loaded && !(rangeKm < there + home[j]) ? arrivalH + there / speed : kNever;
  }
}

/// out[r] = sim::StraightArrivalH at the task (x, y, `home` km from the depot) of away robot
/// r (at (rx, ry), arriving at arrivalH, rangeKm left, loaded != 0), for r < n: Straight's
/// expressions lane by lane, the same numbers.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__EMSCRIPTEN__)
__attribute__((target_clones("avx512f", "avx2", "default")))
#endif
void RobotArrivals(const double* __restrict rx, const double* __restrict ry, const double* __restrict arrivalH,
                   const double* __restrict rangeKm, const double* __restrict loaded, int n, double x, double y, double home,
                   double speed, double* __restrict out) {
  constexpr double kNever = std::numeric_limits<double>::infinity();
  for (int r = 0; r < n; ++r) {
    const double dx = rx[r] - x, dy = ry[r] - y;
    const double there = std::sqrt(dx * dx + dy * dy);
    out[r] = loaded[r] != 0.0 && !(rangeKm[r] < there + home) ? arrivalH[r] + there / speed : kNever;
  }
}

/// out[j] = nowH + the distance from (x, y) to node j / speed for j = nodes[0, count):
/// ReachableInTime's arrival, Problem::Dist's expressions lane by lane.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__EMSCRIPTEN__)
__attribute__((target_clones("avx512f", "avx2", "default")))
#endif
void ArrivalsAt(const double* __restrict xs, const double* __restrict ys, const int* __restrict nodes, int count, double x,
                double y, double nowH, double speed, double* __restrict out) {
  for (int i = 0; i < count; ++i) {
    const int j = nodes[i];
    const double dx = x - xs[j], dy = y - ys[j];
    out[j] = nowH + std::sqrt(dx * dx + dy * dy) / speed;
  }
}

}  // namespace

void RobotsInTime::Reset() {
  m_problem = nullptr;
  m_robots.clear();
}

void RobotsInTime::Update(const sim::Mission& m) {
  const sim::Problem& p = m.problem();
  const int robots = m.NumRobots(), n = p.NumTasks();
  if (m_problem != &p || m_nodes != p.NumNodes() || static_cast<int>(m_robots.size()) != robots) {
    m_problem = &p;
    m_nodes = p.NumNodes();
    m_robots.assign(robots, Snapshot{});
    m_in.assign(static_cast<size_t>(robots) * m_nodes, 0);
    m_count.assign(m_nodes, 0);
    constexpr double kNever = std::numeric_limits<double>::infinity();
    m_old.assign(m_nodes, kNever);
    m_new.assign(m_nodes, kNever);
    m_earliest.assign(m_nodes, Earliest{kNever, kNever, 0, 0});
    m_isStale.assign(m_nodes, 0);
    m_speed = p.scenario().fleet.speedKmh;
    m_fullRangeKm = p.scenario().fleet.rangeKm;
    m_servable.resize(m_nodes);
    for (int j = 0; j < m_nodes; ++j) m_servable[j] = p.Servable(j);
  }
  const sim::Fleet& fleet = p.scenario().fleet;
  std::vector<double> deadline;  // filled on the first recount only
  for (int r = 0; r < robots; ++r) {
    const sim::RobotState& o = m.robot(r);
    Snapshot now{o.node, o.load, o.arrivalH, o.rangeKm, m.Lost(r)};
    Snapshot& was = m_robots[r];
    if (now.node == was.node && now.load == was.load && now.arrivalH == was.arrivalH && now.rangeKm == was.rangeKm &&
        now.lost == was.lost) {
      continue;
    }
    MoveArrivals(was, now);
    was = now;
    uint8_t* in = m_in.data() + static_cast<size_t>(r) * m_nodes;
    for (int j = 1; j <= n; ++j) m_count[j] -= in[j];
    if (now.lost) {  // decides no more, reaches nothing
      std::fill(in, in + m_nodes, 0);
      continue;
    }
    if (deadline.empty()) {
      deadline.resize(m_nodes);
      for (int j = 0; j < m_nodes; ++j) deadline[j] = p.DeadlineH(j);
    }
    const bool atDepot = o.node == 0;
    InTimeColumn(p.Xs(), p.Ys(), p.HomesKm(), deadline.data(), m_servable.data(), n, p.X(o.node), p.Y(o.node),
                 o.arrivalH, atDepot ? fleet.rangeKm : o.rangeKm, atDepot || o.load >= 1, atDepot, p.HomeKm(o.node),
                 fleet.speedKmh, in);
    for (int j = 1; j <= n; ++j) m_count[j] += in[j];
  }
  // Tasks whose earliest time lost its last robot: every away robot's time again, from
  // the robots packed once (RobotArrivals, vectorised over the robots); only at the tasks
  // feasible now (the only ones read: OthersEarliest), the others when they are next.
  const sim::NodeSpan feasible = m.Done() ? sim::NodeSpan{} : m.FeasibleNodes();
  bool packed = false;
  for (const int j : feasible) {
    if (!m_isStale[j]) continue;
    if (!packed) {
      m_away.Pack(p, m_robots);
      m_times.resize(static_cast<size_t>(m_away.Count()));
      packed = true;
    }
    m_isStale[j] = 0;
    RobotArrivals(m_away.x.data(), m_away.y.data(), m_away.arrivalH.data(), m_away.rangeKm.data(), m_away.loaded.data(),
                  m_away.Count(), p.X(j), p.Y(j), p.HomeKm(j), m_speed, m_times.data());
    m_earliest[j] = Earliest::Of(m_times.data(), m_away.Count());
  }
  constexpr double kNever = std::numeric_limits<double>::infinity();
  m_depot = Earliest{kNever, kNever, 0, 0};
  for (const Snapshot& s : m_robots) {
    if (s.node == 0 && !s.lost) m_depot.Add(s.arrivalH);
  }
  // The deciding robot's straight arrival at its feasible nodes.
  m_mine.resize(m_nodes);
  if (!m.Done()) {
    const int here = m.robot(m.Robot()).node;
    ArrivalsAt(p.Xs(), p.Ys(), feasible.first, static_cast<int>(feasible.size()), p.X(here), p.Y(here), m.NowH(), m_speed,
               m_mine.data());
  }
}

void RobotsInTime::Earliest::Add(double h) {
  if (h < first) {
    second = first, secondCount = firstCount, first = h, firstCount = 1;
  } else if (h == first) {
    ++firstCount;
  } else if (h < second) {
    second = h, secondCount = 1;
  } else if (h == second) {
    ++secondCount;
  }
}

RobotsInTime::Earliest RobotsInTime::Earliest::Of(const double* h, int n) {
  constexpr double kNever = std::numeric_limits<double>::infinity();
  Earliest e{kNever, kNever, 0, 0};
  if (n == 0) return e;
  // Vectorised passes (a minimum is exact in any order).
  const Eigen::Map<const Eigen::ArrayXd> t(h, n);
  e.first = t.minCoeff();
  e.firstCount = static_cast<int>((t == e.first).count());
  if (e.first == kNever) return e;  // Add() counts infinities as the first then, never as the second
  e.second = (t > e.first).select(t, kNever).minCoeff();
  e.secondCount = static_cast<int>((t == e.second).count());
  return e;
}

void RobotsInTime::AwayRobots::Pack(const sim::Problem& p, const std::vector<Snapshot>& robots) {
  x.clear(), y.clear(), arrivalH.clear(), rangeKm.clear(), loaded.clear();
  for (const Snapshot& s : robots) {
    if (!Away(s)) continue;
    x.push_back(p.X(s.node));
    y.push_back(p.Y(s.node));
    arrivalH.push_back(s.arrivalH);
    rangeKm.push_back(s.rangeKm);
    loaded.push_back(s.load >= 1 ? 1.0 : 0.0);
  }
}

double RobotsInTime::Straight(const Snapshot& s, int j) const {
  constexpr double kNever = std::numeric_limits<double>::infinity();
  if (s.lost) return kNever;
  const sim::Problem& p = *m_problem;
  const bool atDepot = s.node == 0;
  const double dx = p.X(s.node) - p.X(j), dy = p.Y(s.node) - p.Y(j);
  const double there = std::sqrt(dx * dx + dy * dy);
  const bool loaded = atDepot || s.load >= 1;
  return loaded && !((atDepot ? m_fullRangeKm : s.rangeKm) < there + p.HomeKm(j)) ? s.arrivalH + there / m_speed : kNever;
}

void RobotsInTime::MoveArrivals(const Snapshot& was, const Snapshot& now) {
  const bool had = Away(was), will = Away(now);
  if (!had && !will) return;  // at the depot (or lost) before and after: m_depot's
  const sim::Problem& p = *m_problem;
  const int n = p.NumTasks();
  auto column = [&](const Snapshot& s, std::vector<double>* out) {
    ArrivalColumn(p.Xs(), p.Ys(), p.HomesKm(), n, p.X(s.node), p.Y(s.node), s.arrivalH, s.rangeKm, s.load >= 1, m_speed,
                  out->data());
  };
  if (had) column(was, &m_old);
  if (will) column(now, &m_new);
  for (int j = 1; j <= n; ++j) {
    if (m_isStale[j]) continue;  // every robot's time again once it is feasible (Update)
    Earliest& e = m_earliest[j];
    if (had) {
      const double v = m_old[j];
      if (v == e.first ? --e.firstCount == 0 : v == e.second && --e.secondCount == 0) {
        m_isStale[j] = 1;  // which time comes next is unknown
        continue;
      }
    }
    if (will) e.Add(m_new[j]);
  }
}

double RobotsInTime::OthersEarliest(int robot, int j) const {
  constexpr double kNever = std::numeric_limits<double>::infinity();
  const Snapshot& me = m_robots[robot];
  const double away = Away(me) ? m_earliest[j].Without(Straight(me, j)) : m_earliest[j].first;
  // The robots at the depot: one distance to j, so the earliest there arrives first
  // (x + c is monotone in floating point: the minimum of the sums is the sum of the minimum).
  const double depotH = me.node == 0 && !me.lost ? m_depot.Without(me.arrivalH) : m_depot.first;
  // From the depot a straight leg is the task's precomputed home distance, and it is in
  // range exactly when the task is servable at all (the range test of sim::StraightArrivalH).
  const sim::Problem& p = *m_problem;
  if (depotH == kNever || !p.Servable(j)) return away;
  return std::min(away, depotH + p.HomeKm(j) / m_speed);
}

void LastChanceFeatures(const sim::Mission& m, const RobotsInTime& counts, const uint8_t* mask, float* out) {
  out[0] = 0.0f;
  for (int j = 1; j < m.problem().NumNodes(); ++j) {
    out[j] = mask[j] && m.IsFeasible(j) && counts.MineInTime(j) && counts.Others(m.Robot(), j) == 0 ? 1.0f : 0.0f;
  }
}

void CoverFeatures(const sim::Mission& m, const RobotsInTime& counts, const uint8_t* mask, float* out) {
  out[0] = 0.0f;
  for (int j = 1; j < m.problem().NumNodes(); ++j) {
    out[j] = 0.0f;
    if (!mask[j] || !m.IsFeasible(j) || !counts.MineInTime(j)) continue;  // sim::ReachableInTime
    out[j] = CoverFraction(std::min(counts.Others(m.Robot(), j), 254));
  }
}

void RivalFeatures(const sim::Mission& m, const RobotsInTime& counts, const uint8_t* mask, float* out) {
  const sim::Problem& p = m.problem();
  const int me = m.Robot();
  out[0] = 0.0f;
  for (int j = 1; j < p.NumNodes(); ++j) {
    if (!mask[j]) {
      out[j] = 0.0f;
    } else if (!m.IsFeasible(j)) {
      out[j] = RivalAt(m, j);  // outside what the counts keep (a mask wider than the feasible set)
    } else {
      // sim::AnotherRobotSooner: some other robot's straight arrival before both this
      // robot's and the deadline, i.e. the earliest of the others' before the smaller.
      out[j] = counts.OthersEarliest(me, j) < std::min(counts.MineH(j), p.DeadlineH(j)) ? 1.0f : 0.0f;
    }
  }
}

void ActionSet::Compute(const sim::Mission& m, ActionKind kind) {
  const sim::NodeSpan feasible = m.FeasibleNodes();
  m_mask = m.Mask();
  m_nodes = feasible;
  if (kind == ActionKind::kRules) return;
  m_ownNodes.clear();
  // sim::ReachableInTime at every feasible node, its arrivals in one vectorised pass.
  const sim::Problem& p = m.problem();
  const int here = m.robot(m.Robot()).node;
  m_arrivalH.resize(static_cast<size_t>(p.NumNodes()));
  ArrivalsAt(p.Xs(), p.Ys(), feasible.first, static_cast<int>(feasible.size()), p.X(here), p.Y(here), m.NowH(),
             p.scenario().fleet.speedKmh, m_arrivalH.data());
  for (int k : feasible) {
    if (k == 0 || m_arrivalH[k] < p.DeadlineH(k)) m_ownNodes.push_back(k);
  }
  if (m_ownNodes.empty() || m_ownNodes.size() == feasible.size()) return;  // nothing timely, or nothing late
  m_ownMask.assign(static_cast<size_t>(m.problem().NumNodes()), 0);
  for (int k : m_ownNodes) m_ownMask[k] = 1;
  m_mask = m_ownMask.data();
  m_nodes = sim::NodeSpan{m_ownNodes.data(), m_ownNodes.size()};
}

}  // namespace mrta::infer
