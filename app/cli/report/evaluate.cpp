// The evaluation of `mrta report` (evaluate.h).
#include "cli/report/evaluate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "cli/common.h"
#include "cli/progress.h"
#include "cli/report/text.h"
#include "mrta/eval/evaluate.h"
#include "mrta/infer/weights.h"
#include "mrta/sim/generators.h"
#include "shipped_policies.h"

namespace mrta::cli::report {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// [SECTION] policies

std::vector<NetworkFile> FindNetworks(const std::string& dir) {
  if (!fs::is_directory(dir)) throw std::runtime_error("--policies " + dir + ": not a directory");
  std::vector<NetworkFile> out;
  for (const app::ShippedPolicy& shipped : app::kShippedPolicies) {
    NetworkFile n;
    n.role = shipped.role;
    n.label = shipped.label;
    n.path = dir + "/" + n.role + ".bin";
    n.metricsPath = dir + "/" + n.role + ".metrics.jsonl";
    n.present = fs::is_regular_file(n.path);
    n.metricsPresent = fs::is_regular_file(n.metricsPath);
    if (n.present) n.config = infer::WeightFile::Read(n.path).config;
    out.push_back(n);
  }
  if (std::none_of(out.begin(), out.end(), [](const NetworkFile& n) { return n.present; })) {
    std::string names;
    for (const NetworkFile& n : out) names += (names.empty() ? "" : ", ") + n.role + ".bin";
    throw std::runtime_error("--policies " + dir + ": none of " + names + " is there");
  }
  return out;
}

std::string Describe(const infer::ModelConfig& c) {
  std::string s = std::string(infer::ModelKindName(c.kind)) + ", " + infer::ContextKindName(c.context) + " context";
  if (c.context == infer::ContextKind::kPaper) s += Fmt(" (%d UAVs)", c.robots);
  if (c.actions == infer::ActionKind::kTimely) s += ", timely actions";
  if (c.dynamic == infer::DynamicKind::kSlack) s += ", dynamic slack features";
  if (c.dynamic == infer::DynamicKind::kRivals) s += ", dynamic slack and rival features";
  if (c.dynamic == infer::DynamicKind::kLast) s += ", dynamic slack, rival and last-chance features";
  if (c.dynamic == infer::DynamicKind::kCover) s += ", dynamic slack, rival, last-chance and cover features";
  if (c.fleet == infer::FleetCode::kHat) s += ", a hat code of the fleet size";
  return s;
}

std::vector<Candidate> Candidates(const std::vector<NetworkFile>& networks, const ReportOptions& opt, bool bestOf,
                                  int bestThreads) {
  std::vector<Candidate> out;
  for (const std::string& name : sim::ClassicalPolicyNames()) out.push_back({name, MakePolicy(name), nullptr});
  for (const NetworkFile& n : networks) {
    if (!n.present) continue;
    const std::string spec = std::string(infer::ModelKindName(n.config.kind)) + ":" + n.path;
    out.push_back({n.label, MakePolicy(spec), &n});
    if (bestOf && n.config.kind == infer::ModelKind::kCam) {
      for (size_t i = 0; i < opt.temperatures.size(); ++i) {
        const double t = opt.temperatures[i];
        if (std::find(opt.temperatures.begin(), opt.temperatures.begin() + i, t) != opt.temperatures.begin() + i) continue;
        out.push_back({n.label + Fmt(" best-of-%d", opt.best) + (t == 1.0 ? std::string() : Fmt(", t=%g", t)),
                       MakePolicy(spec + Fmt(",best=%d,t=%g,threads=%d", opt.best, t, bestThreads)), &n});
      }
    }
    if (bestOf && n.config.actions == infer::ActionKind::kRules) {
      // Ablation: the same weights choosing only timely actions (docs/model.md), untrained for it.
      out.push_back({n.label + ", timely actions", MakePolicy(spec + ",actions=timely"), &n});
    }
  }
  return out;
}

std::vector<Setting> ReportSettings() {
  std::vector<Setting> out;
  for (int tasks : kScalingTasks) out.push_back({tasks, 20});
  for (const Setting& s : kHarder) out.push_back(s);
  return out;
}

// [SECTION] the evaluator

Setting Clairvoyant(Setting live) {
  live.set = SetKind::kClairvoyant;
  return live;
}

const std::vector<std::shared_ptr<const sim::Problem>>& Evaluator::Problems(Setting s) {
  auto& problems = m_problems[KeyOf(s)];
  if (!problems.empty()) return problems;
  sim::GeneratorSpec spec;
  spec.tasks = s.tasks;
  spec.fleet.robots = s.robots;
  std::vector<sim::Scenario> scenarios;
  if (s.set == SetKind::kAuthors) {
    spec.generator = "authors";
    spec.seed = 1234;
    spec.count = std::max(m_opt.scenarios, kAuthorsScenarios);
    scenarios = sim::GenerateAuthors(spec);
    scenarios.resize(m_opt.scenarios);
  } else {
    spec.generator = "flood";
    spec.seed = kLiveSeed;
    spec.count = m_opt.scenarios;
    spec.dynamic.knownShare = kLiveKnownShare;
    spec.dynamic.lossesPerMission = s.losses;
    scenarios = sim::Generate(spec);
    // What a clairvoyant dispatcher would fly: every victim known at t = 0, the same losses.
    if (s.set == SetKind::kClairvoyant) {
      for (sim::Scenario& sc : scenarios) {
        for (sim::Task& t : sc.tasks) t.releaseH = 0.0;
      }
    }
  }
  for (sim::Scenario& sc : scenarios) problems.push_back(std::make_shared<const sim::Problem>(sc, sim::RuleSet::kPaper));
  return problems;
}

const Evaluator::Result& Evaluator::Get(Setting s, const Candidate& c) {
  Result& r = m_results[{KeyOf(s), c.label}];
  if (r.ran || !r.why.empty()) return r;
  // A paper context is tied to its fleet size; the network refuses any other.
  if (c.network && c.network->config.context == infer::ContextKind::kPaper && c.network->config.robots != s.robots) {
    r.why = Fmt("paper context built for %d UAVs", c.network->config.robots);
    return r;
  }
  const auto& problems = Problems(s);
  ProgressBar bar(Fmt("%dx%d %s", s.tasks, s.robots, c.label.c_str()), static_cast<int>(problems.size()));
  try {
    r.records = eval::EvaluatePolicy(problems, *c.policy, kSeed, m_opt.threads, eval::DecisionRecord::kDrop,
                                     [&](int done, int) { bar.Update(done); });
  } catch (const std::invalid_argument& e) {
    if (!c.network) throw;
    r.why = e.what();
    return r;
  }
  r.summary = sim::Summarize(r.records);
  r.ran = true;
  return r;
}

namespace {

/// The results columns of a CSV row: scenario,cost,completed,completion_pct,distance_km,decisions.
std::string OutcomeColumns(size_t scenario, const sim::Outcome& o) {
  return Fmt("%zu,%.6f,%d,%.4f,%.4f,%d\n", scenario, o.cost, o.completed, 100.0 * o.completed / o.tasks, o.distanceKm,
             o.decisions);
}

}  // namespace

std::string Evaluator::Csv() const {
  std::string out = "tasks,robots,policy,scenario,cost,completed,completion_pct,distance_km,decisions\n";
  for (const auto& [key, r] : m_results) {
    const auto& [set, label] = key;
    const auto& [kind, tasks, robots, losses] = set;
    if (kind != static_cast<int>(SetKind::kAuthors)) continue;
    for (size_t i = 0; i < r.records.size(); ++i) {
      out += Fmt("%d,%d,\"%s\",", tasks, robots, label.c_str()) + OutcomeColumns(i, r.records[i].outcome);
    }
  }
  return out;
}

std::string Evaluator::LiveCsv() const {
  std::string out = "set,tasks,robots,known_pct,losses_per_mission,policy,scenario,cost,completed,completion_pct,"
                    "distance_km,decisions\n";
  for (const auto& [key, r] : m_results) {
    const auto& [set, label] = key;
    const auto& [kind, tasks, robots, losses] = set;
    if (kind == static_cast<int>(SetKind::kAuthors)) continue;
    const bool live = kind == static_cast<int>(SetKind::kLive);
    for (size_t i = 0; i < r.records.size(); ++i) {
      out += Fmt("%s,%d,%d,%g,%g,\"%s\",", live ? "live" : "clairvoyant", tasks, robots,
                 live ? 100.0 * kLiveKnownShare : 100.0, losses, label.c_str()) +
             OutcomeColumns(i, r.records[i].outcome);
    }
  }
  return out;
}

std::vector<double> Costs(const Evaluator::Result& r) {
  std::vector<double> v;
  for (const sim::MissionRecord& m : r.records) v.push_back(m.outcome.cost);
  return v;
}

std::vector<double> CompletionsPct(const Evaluator::Result& r) {
  std::vector<double> v;
  for (const sim::MissionRecord& m : r.records) v.push_back(100.0 * m.outcome.completed / m.outcome.tasks);
  return v;
}

// [SECTION] statistics and timing

MeanCi Ci95(const std::vector<double>& v) {
  MeanCi r;
  if (v.empty()) return r;
  for (double x : v) r.mean += x;
  r.mean /= v.size();
  if (v.size() < 2) return r;
  double ss = 0.0;
  for (double x : v) ss += (x - r.mean) * (x - r.mean);
  r.half = 1.96 * std::sqrt(ss / (v.size() - 1)) / std::sqrt(static_cast<double>(v.size()));
  return r;
}

double ReachablePct(const std::vector<std::shared_ptr<const sim::Problem>>& problems) {
  double sum = 0;
  for (const auto& p : problems) {
    int reachable = 0;
    for (int k = 1; k <= p->NumTasks(); ++k) {
      reachable += p->Servable(k) && p->HomeKm(k) / p->scenario().fleet.speedKmh <= p->DeadlineH(k);
    }
    sum += 100.0 * reachable / p->NumTasks();
  }
  return problems.empty() ? NAN : sum / problems.size();
}

Timing TimePolicy(const sim::Policy& proto, const std::vector<std::shared_ptr<const sim::Problem>>& problems) {
  const auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  std::unique_ptr<sim::Policy> policy = proto.Clone();
  std::vector<double> decision, begin, mission;
  for (size_t i = 0; i < problems.size(); ++i) {
    sim::Mission m(problems[i]);
    sim::Rng rng = sim::Rng::ForStream(kSeed, i);
    const auto t0 = Clock::now();
    policy->Begin(m, rng);
    begin.push_back(ms(t0, Clock::now()));
    while (!m.Done()) {
      const auto a = Clock::now();
      const int node = policy->Choose(m, rng);
      decision.push_back(1e3 * ms(a, Clock::now()));
      m.Step(node);
    }
    mission.push_back(ms(t0, Clock::now()));
  }
  return {sim::Median(decision), sim::Median(begin), sim::Median(mission),
          static_cast<double>(decision.size()) / problems.size()};
}

}  // namespace mrta::cli::report
