#include "planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "mrta/infer/policy.h"
#include "mrta/infer/training_range.h"
#include "mrta/sim/evaluate.h"

namespace mrta::studio {

std::unique_ptr<sim::Policy> MakePolicy(const PolicyChoice& choice) {
  if (choice.network) return infer::MakeNetworkPolicy(choice.network, choice.decode, choice.Label());
  if (auto p = infer::MakeNetworkPolicyFromSpec(choice.spec)) return p;
  if (auto p = sim::MakeClassicalPolicy(choice.spec)) return p;
  throw std::invalid_argument("unknown policy '" + choice.spec + "'");
}

std::shared_ptr<const Plan> FlyPlan(const sim::Scenario& scenario, sim::RuleSet rules, const PolicyChoice& choice,
                                    uint64_t seed) {
  auto plan = std::make_shared<Plan>();
  plan->policy = choice.Label();
  try {
    auto problem = std::make_shared<const sim::Problem>(scenario, rules);
    std::unique_ptr<sim::Policy> policy = MakePolicy(choice);
    sim::Mission mission(problem);
    sim::Rng rng = sim::Rng::ForStream(seed, 0);
    const auto t0 = std::chrono::steady_clock::now();
    plan->outcome = sim::FlyMission(mission, *policy, rng);
    plan->planMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    plan->msPerDecision = plan->planMs / std::max(1, plan->outcome.decisions);
    plan->problem = problem;
    plan->timeline = std::make_shared<const sim::Timeline>(mission);
    // A network flies what it was not trained on without a word: say so.
    if (choice.network) {
      plan->warnings = infer::TrainingRangeWarnings(choice.network->weights(), {scenario});
    } else if (const std::optional<infer::NetworkSpec> spec = infer::ParseNetworkSpec(choice.spec)) {
      plan->warnings = infer::TrainingRangeWarnings(infer::WeightFile::Read(spec->path), {scenario});
    }
  } catch (const std::exception& e) {
    plan->error = e.what();
  }
  return plan;
}

uint64_t Planner::Request(const sim::Scenario& scenario, sim::RuleSet rules, const PolicyChoice& choice,
                          uint64_t seed, uint64_t revision) {
  const uint64_t id = ++m_next;
  m_job.Submit([scenario, rules, choice, seed, revision, id](JobOutbox<std::shared_ptr<const Plan>>& out) {
    Plan plan = *FlyPlan(scenario, rules, choice, seed);
    plan.request = id;
    plan.revision = revision;
    out.Publish(std::make_shared<const Plan>(std::move(plan)));
    return Slice::kDone;
  });
  return id;
}

std::shared_ptr<const Plan> Planner::Latest() {
  // Requests run one after another, so each plan taken is newer than the last.
  if (std::optional<std::shared_ptr<const Plan>> plan = m_job.Poll()) m_latest = std::move(*plan);
  return m_latest;
}

UavState UavStateAt(const Plan& plan, int robot, double tH) {
  const sim::Problem& pb = *plan.problem;
  const sim::Fleet& fleet = pb.scenario().fleet;
  UavState s;
  s.x = pb.X(0);
  s.y = pb.Y(0);
  s.rangeLeftKm = fleet.rangeKm;
  s.payloadLeft = fleet.capacity;
  // A lost UAV stays where it fell: its state is the one at the loss.
  const double lostAtH = plan.timeline->LostAtH(robot);
  s.lost = tH >= lostAtH;
  tH = std::min(tH, lostAtH);
  const std::vector<sim::Leg>& legs = plan.timeline->Legs(robot);
  for (const sim::Leg& leg : legs) {
    if (leg.departH > tH) break;
    const double len = pb.Dist(leg.from, leg.to);
    s.target = leg.to;
    s.headingRad = std::atan2(pb.Y(leg.to) - pb.Y(leg.from), pb.X(leg.to) - pb.X(leg.from));
    if (leg.from == 0 && leg.to != 0) ++s.tours;
    if (leg.arriveH <= tH) {
      s.distanceKm += len;
      s.rangeLeftKm -= len;
      s.x = pb.X(leg.to);
      s.y = pb.Y(leg.to);
      s.flying = false;
      if (leg.to == 0) {
        s.rangeLeftKm = fleet.rangeKm;
        s.payloadLeft = fleet.capacity;
      } else {
        --s.payloadLeft;
        if (plan.timeline->TaskStateAt(leg.to, leg.arriveH) == sim::TaskState::kCompleted) ++s.delivered;
      }
    } else {
      const double span = leg.arriveH - leg.departH;
      const double u = span > 0 ? std::clamp((tH - leg.departH) / span, 0.0, 1.0) : 1.0;
      s.distanceKm += u * len;
      s.rangeLeftKm -= u * len;
      s.x = pb.X(leg.from) + u * (pb.X(leg.to) - pb.X(leg.from));
      s.y = pb.Y(leg.from) + u * (pb.Y(leg.to) - pb.Y(leg.from));
      s.flying = true;
      break;
    }
  }
  s.rangeLeftKm = std::max(0.0, s.rangeLeftKm);
  return s;
}

MissionStateAt MissionAt(const Plan& plan, double tH) {
  MissionStateAt m;
  const int n = plan.problem->NumTasks();
  for (int k = 1; k <= n; ++k) {
    switch (plan.timeline->TaskStateAt(k, tH)) {
      case sim::TaskState::kCompleted: ++m.completed; break;
      case sim::TaskState::kMissed: ++m.missed; break;
      case sim::TaskState::kAssigned: ++m.assigned; break;
      default: ++m.pending; break;
    }
  }
  for (int r = 0; r < plan.timeline->NumRobots(); ++r) m.distanceKm += UavStateAt(plan, r, tH).distanceKm;
  m.decisions = plan.timeline->DecisionsUpTo(tH);
  return m;
}

std::vector<int> MissedTasks(const Plan& plan) {
  std::vector<int> out;
  const double end = plan.timeline->EndH() + 1.0;
  for (int k = 1; k <= plan.problem->NumTasks(); ++k) {
    if (plan.timeline->TaskStateAt(k, end) == sim::TaskState::kMissed) out.push_back(k);
  }
  std::sort(out.begin(), out.end(),
            [&](int a, int b) { return plan.problem->DeadlineH(a) < plan.problem->DeadlineH(b); });
  return out;
}

}  // namespace mrta::studio
