#include "planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <stdexcept>

#include "mrta/infer/policy.h"
#include "mrta/infer/training_range.h"
#include "mrta/sim/evaluate.h"
#include "network_cache.h"

namespace mrta::studio {

std::shared_ptr<const infer::Network> NetworkOf(const PolicyChoice& choice) {
  if (choice.network) return choice.network;
  if (const std::optional<infer::NetworkSpec> spec = infer::ParseNetworkSpec(choice.spec)) return CachedNetwork(*spec);
  return nullptr;
}

std::unique_ptr<sim::Policy> MakePolicy(const PolicyChoice& choice) {
  if (choice.network) return infer::MakeNetworkPolicy(choice.network, choice.decode, choice.Label());
  if (const std::optional<infer::NetworkSpec> spec = infer::ParseNetworkSpec(choice.spec)) {
    // As infer::MakeNetworkPolicyFromSpec, with the network from the studio's cache.
    return infer::MakeNetworkPolicy(CachedNetwork(*spec), spec->decode, choice.spec);
  }
  if (auto p = sim::MakeClassicalPolicy(choice.spec)) return p;
  throw std::invalid_argument("unknown policy '" + choice.spec + "'");
}

namespace {

/// Milliseconds since an arbitrary start.
double NowMs() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// K of a network spec's ",best=K" (0 if it has none).
int BestOfSamples(const std::string& spec) {
  const size_t at = spec.find(",best=");
  return at == std::string::npos ? 0 : std::max(1, std::atoi(spec.c_str() + at + 6));
}

}  // namespace

struct Flight::State {
  sim::Scenario scenario;
  sim::RuleSet rules;
  PolicyChoice choice;
  uint64_t seed = 1;

  Plan plan;
  std::shared_ptr<const sim::Problem> problem;
  std::unique_ptr<sim::Policy> policy;  // flies `mission`: the sampling policy for best-of-K
  std::unique_ptr<sim::Mission> mission;
  sim::Rng rng = sim::Rng::ForStream(1, 0);
  // A weight file not cached, being read (Start): a piece per call, then its network.
  std::unique_ptr<infer::WeightFileReader> reading;
  bool read = false;  // `reading` is done: its network is built next
  bool started = false;
  bool begun = false;  // the policy's Begin() is done (best-of-K: each sample begins its own)
  // Best-of-K: K, the next sample, the streams' base, and the cheapest mission so far.
  int samples = 0;
  int sample = 0;
  uint64_t base = 0;
  double bestCost = 0;
  std::unique_ptr<sim::Mission> best;
};

Flight::Flight(const sim::Scenario& scenario, sim::RuleSet rules, const PolicyChoice& choice, uint64_t seed)
    : m_state(std::make_unique<State>()) {
  m_state->scenario = scenario;
  m_state->rules = rules;
  m_state->choice = choice;
  m_state->seed = seed;
  m_state->plan.policy = choice.Label();
}

Flight::~Flight() = default;

bool Flight::Start() {
  State& s = *m_state;
  // A weight file not in the cache is read a piece per call (the file, then 256 KiB of its
  // checksum or tensors, their check: a slice each) and its network built in the next.
  if (const std::optional<infer::NetworkSpec> spec =
          s.choice.network ? std::nullopt : infer::ParseNetworkSpec(s.choice.spec);
      spec && !FindCachedNetwork(*spec)) {
    if (!s.reading) s.reading = std::make_unique<infer::WeightFileReader>(spec->path);
    if (!s.read) {
      s.read = s.reading->Step();
    } else {
      CacheNetwork(*spec, s.reading->Take());
      s.reading.reset();
      s.read = false;
    }
    return false;
  }
  s.started = true;
  s.problem = std::make_shared<const sim::Problem>(s.scenario, s.rules);
  s.mission = std::make_unique<sim::Mission>(s.problem);
  s.rng = sim::Rng::ForStream(s.seed, 0);
  // Best-of-K, from a live snapshot or a spec: its sampling policy flies the samples.
  PolicyChoice sampling = s.choice;
  if (s.choice.network && s.choice.decode.mode == infer::DecodeOptions::Mode::kBestOf) {
    s.samples = std::max(1, s.choice.decode.samples);
    sampling.decode.mode = infer::DecodeOptions::Mode::kSample;
  } else if (!s.choice.network && (s.samples = BestOfSamples(s.choice.spec)) > 0) {
    sampling.spec += ",sample";  // the later option wins: the same network, sampling
  }
  s.policy = MakePolicy(sampling);
  if (s.samples == 0) return true;
  // As infer's best-of-K policy at Begin(): the samples' streams derive from one draw.
  s.base = s.rng.Bits();
  s.sample = -1;
  return true;
}

bool Flight::Advance(double budgetMs) {
  if (m_result) return true;
  State& s = *m_state;
  double t0 = NowMs();
  try {
    if (!s.started) {
      // Reading the weight file is not planning (planMs counts from the policy's Begin),
      // and takes slices of its own when it is slow.
      const bool ready = Start();
      if (!ready) return false;
      budgetMs -= NowMs() - t0;
      if (budgetMs <= 0) return false;
      t0 = NowMs();
    }
    for (bool first = true; first || NowMs() - t0 < budgetMs; first = false) {
      if (s.samples > 0 && (s.sample < 0 || (s.begun && s.mission->Done()))) {
        // Best-of-K: keep the finished sample if it is the cheapest, start the next one.
        if (s.sample >= 0) {
          const double cost = s.mission->Result().cost;
          if (!s.best || cost < s.bestCost) s.bestCost = cost, s.best = std::move(s.mission);
        }
        if (++s.sample == s.samples) {
          s.mission = std::move(s.best);
          break;
        }
        s.mission = std::make_unique<sim::Mission>(s.problem);
        sim::Rng stream = sim::Rng::ForStream(s.base, static_cast<uint64_t>(s.sample));
        s.rng = stream;
        s.begun = false;
        continue;
      }
      if (!s.begun) {
        // The policy's Begin() a step at a time (a network's encoder: a block of rows a step).
        s.begun = s.policy->BeginStep(*s.mission, s.rng);
        continue;
      }
      if (s.mission->Done()) break;
      s.mission->Step(s.policy->Choose(*s.mission, s.rng));
    }
  } catch (const std::exception& e) {
    s.plan.error = e.what();
  }
  s.plan.planMs += NowMs() - t0;
  const bool finished = !s.plan.error.empty() || (s.mission && s.mission->Done() && (s.samples == 0 || s.sample == s.samples));
  if (finished) Finish();
  return finished;
}

void Flight::Finish() {
  State& s = *m_state;
  Plan& plan = s.plan;
  if (plan.error.empty()) {
    plan.outcome = s.mission->Result();
    plan.msPerDecision = plan.planMs / std::max(1, plan.outcome.decisions);
    plan.problem = s.problem;
    plan.timeline = std::make_shared<const sim::Timeline>(*s.mission);
    // A network flies what it was not trained on without a word: say so.
    try {
      if (const std::shared_ptr<const infer::Network> network = NetworkOf(s.choice)) {
        plan.warnings = infer::TrainingRangeWarnings(network->weights(), {s.scenario});
      }
    } catch (const std::exception&) {
      // The policy flew; a file that cannot be read again only loses the warning.
    }
  }
  m_result = std::make_shared<const Plan>(std::move(plan));
  m_state.reset();  // the missions and the policy go now, not with the job
}

std::shared_ptr<const Plan> FlyPlan(const sim::Scenario& scenario, sim::RuleSet rules, const PolicyChoice& choice,
                                    uint64_t seed) {
  Flight flight(scenario, rules, choice, seed);
  while (!flight.Advance(1e9)) {
  }
  return flight.Result();
}

uint64_t Planner::Request(const sim::Scenario& scenario, sim::RuleSet rules, const PolicyChoice& choice,
                          uint64_t seed, uint64_t revision) {
  const uint64_t id = ++m_next;
  auto flight = std::make_shared<Flight>(scenario, rules, choice, seed);
  m_job.Submit([flight, revision, id](JobOutbox<std::shared_ptr<const Plan>>& out) {
    if (!flight->Advance(kFlightSliceMs)) return Slice::kMore;
    Plan plan = *flight->Result();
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
