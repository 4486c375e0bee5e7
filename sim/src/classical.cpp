// Classical constructive policies. All but `random` choose among the feasible tasks the
// robot reaches before their deadline, else the depot; at the depot, where the rules
// forbid idling while a task is feasible, they fall back to all feasible tasks.
#include <limits>

#include "mrta/sim/policy.h"

namespace mrta::sim {

bool ReachableInTime(const Mission& m, int node) {
  if (node <= 0 || !m.IsFeasible(node)) return false;
  const Problem& p = m.problem();
  const RobotState& rs = m.robot(m.Robot());
  const double arrival = m.NowH() + p.Dist(rs.node, node) / p.scenario().fleet.speedKmh;
  return arrival < p.DeadlineH(node);
}

double StraightArrivalH(const Mission& m, int robot, int node) {
  const Problem& p = m.problem();
  const Fleet& fleet = p.scenario().fleet;
  if (m.Lost(robot)) return std::numeric_limits<double>::infinity();  // decides no more
  const RobotState& o = m.robot(robot);
  const bool atDepot = o.node == 0;
  const double there = p.Dist(o.node, node);
  const double range = atDepot ? fleet.rangeKm : o.rangeKm;
  if ((!atDepot && o.load < 1) || range < there + p.HomeKm(node)) return std::numeric_limits<double>::infinity();
  return o.arrivalH + there / fleet.speedKmh;
}

bool AnotherRobotSooner(const Mission& m, int node, double mine) {
  const int me = m.Robot();
  const double deadline = m.problem().DeadlineH(node);
  for (int r = 0; r < m.NumRobots(); ++r) {
    if (r == me) continue;
    const double theirs = StraightArrivalH(m, r, node);
    if (theirs < mine && theirs < deadline) return true;
  }
  return false;
}

double SlackScoreH(const Mission& m, int node, double travelH) {
  constexpr double kAlpha = 1.0, kPenaltyH = 0.1;  // the shipped `slack`
  return m.problem().DeadlineH(node) + kAlpha * travelH +
         (AnotherRobotSooner(m, node, m.NowH() + travelH) ? kPenaltyH : 0.0);
}

namespace {

/// Picks the feasible task minimising `score` among those reachable in time; else the
/// depot if feasible; else the feasible task minimising `score` regardless of deadline.
/// Ties go to the lowest node index.
template <typename Score>
int ChooseByScore(const Mission& m, Score score) {
  const Problem& p = m.problem();
  const RobotState& rs = m.robot(m.Robot());
  const double speed = p.scenario().fleet.speedKmh;
  int best = -1, fallback = -1;
  double bestScore = std::numeric_limits<double>::infinity();
  double fallbackScore = bestScore;
  for (int k : m.FeasibleNodes()) {
    if (k == 0) continue;
    const double travelH = p.Dist(rs.node, k) / speed;
    const double s = score(k, travelH);
    if (m.NowH() + travelH < p.DeadlineH(k)) {
      if (s < bestScore) bestScore = s, best = k;
    } else if (s < fallbackScore) {
      fallbackScore = s, fallback = k;
    }
  }
  if (best >= 0) return best;
  if (m.IsFeasible(0)) return 0;
  return fallback;
}

class RandomFeasible final : public Policy {
 public:
  std::string Name() const override { return "random"; }
  int Choose(const Mission& m, Rng& rng) override {
    const NodeSpan f = m.FeasibleNodes();
    return f[rng.Below(f.size())];
  }
  std::unique_ptr<Policy> Clone() const override { return std::make_unique<RandomFeasible>(*this); }
};

class FeasRnd final : public Policy {
 public:
  std::string Name() const override { return "feas-rnd"; }
  int Choose(const Mission& m, Rng& rng) override {
    m_candidates.clear();
    for (int k : m.FeasibleNodes()) {
      if (ReachableInTime(m, k)) m_candidates.push_back(k);
    }
    if (!m_candidates.empty()) return m_candidates[rng.Below(m_candidates.size())];
    if (m.IsFeasible(0)) return 0;
    const NodeSpan f = m.FeasibleNodes();
    return f[rng.Below(f.size())];
  }
  std::unique_ptr<Policy> Clone() const override { return std::make_unique<FeasRnd>(); }

 private:
  std::vector<int> m_candidates;
};

class EarliestDeadline final : public Policy {
 public:
  std::string Name() const override { return "edf"; }
  int Choose(const Mission& m, Rng&) override {
    const Problem& p = m.problem();
    return ChooseByScore(m, [&](int k, double) { return p.DeadlineH(k); });
  }
  std::unique_ptr<Policy> Clone() const override { return std::make_unique<EarliestDeadline>(); }
};

class Nearest final : public Policy {
 public:
  std::string Name() const override { return "nearest"; }
  int Choose(const Mission& m, Rng&) override {
    return ChooseByScore(m, [](int, double travelH) { return travelH; });
  }
  std::unique_ptr<Policy> Clone() const override { return std::make_unique<Nearest>(); }
};

/// `slack`: earliest deadline corrected for travel and for the rest of the fleet.
/// score = deadline + alpha * travel time, plus a penalty when another robot (after its
/// current leg, with payload and range for it) would reach the task earlier and in time:
/// the deciding robot then leaves it to that robot unless nothing else is worth flying.
class Slack final : public Policy {
 public:
  std::string Name() const override { return "slack"; }
  int Choose(const Mission& m, Rng&) override {
    return ChooseByScore(m, [&](int k, double travelH) { return SlackScoreH(m, k, travelH); });
  }
  std::unique_ptr<Policy> Clone() const override { return std::make_unique<Slack>(*this); }
};

}  // namespace

std::vector<std::string> ClassicalPolicyNames() {
  return {"random", "feas-rnd", "edf", "nearest", "slack"};
}

std::string DescribeClassicalPolicy(const std::string& name) {
  if (name == "random") return "uniform among all feasible nodes";
  if (name == "feas-rnd") return "uniform among tasks reachable before their deadline, else depot";
  if (name == "edf") return "earliest deadline among tasks reachable in time, else depot";
  if (name == "nearest") return "nearest task reachable in time, else depot";
  if (name == "slack") return "deadline + travel, leaving tasks to robots that arrive sooner";
  return "";
}

std::unique_ptr<Policy> MakeClassicalPolicy(const std::string& name) {
  if (name == "random") return std::make_unique<RandomFeasible>();
  if (name == "feas-rnd") return std::make_unique<FeasRnd>();
  if (name == "edf") return std::make_unique<EarliestDeadline>();
  if (name == "nearest") return std::make_unique<Nearest>();
  if (name == "slack") return std::make_unique<Slack>();
  return nullptr;
}

}  // namespace mrta::sim
