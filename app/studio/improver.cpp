#include "improver.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "mrta/infer/policy.h"
#include "mrta/infer/search.h"
#include "mrta/sim/timeline.h"
#include "network_cache.h"

namespace mrta::studio {

namespace {

/// Improve plan searches until stopped (an hour of CPU at most).
constexpr const char* kSearchOption = ",search=3600s";
/// Progress without an improvement is handed over at most this often.
constexpr double kProgressEveryS = 0.25;

/// The job's own state: everything the search needs, copied from the UI's at Start().
struct ImproveWork {
  std::shared_ptr<const sim::Problem> problem;
  std::unique_ptr<infer::Search> search;
  uint64_t revision = 0;
  std::string label;
  int published = 0;  // Improvements() last handed over
  std::shared_ptr<const Plan> plan;
  double startCost = 0.0;
  std::chrono::steady_clock::time_point lastProgress;
};

std::shared_ptr<const Plan> PlanOf(const ImproveWork& w) {
  auto plan = std::make_shared<Plan>();
  plan->policy = w.label;
  plan->revision = w.revision;
  plan->problem = w.problem;
  sim::Mission mission(w.problem);
  plan->outcome = infer::FlyPlan(mission, w.search->Best().decisions);
  plan->timeline = std::make_shared<const sim::Timeline>(mission);
  plan->planMs = 1000.0 * w.search->Best().seconds;
  plan->msPerDecision = plan->planMs / std::max(1, plan->outcome.decisions);
  return plan;
}

}  // namespace

std::string ImproveSpec(const PolicyChoice& choice, std::string* why) {
  if (choice.network) {
    *why = "Improve plan searches with a weight file or slack, not the training snapshot";
    return "";
  }
  const std::string& spec = choice.spec;
  if (spec.rfind("cam:", 0) == 0 || spec.rfind("am:", 0) == 0) {
    return spec.substr(0, spec.find(',')) + kSearchOption;  // the network; its decoding is the search's
  }
  if (spec == "slack") return spec + kSearchOption;
  *why = "Improve plan needs a network policy or slack to guide it (" + spec + " cannot)";
  return "";
}

std::string Improver::Start(const sim::Scenario& scenario, sim::RuleSet rules, const PolicyChoice& choice,
                            uint64_t seed, uint64_t revision) {
  std::string why;
  const std::string spec = ImproveSpec(choice, &why);
  if (spec.empty()) return why;
  auto work = std::make_shared<ImproveWork>();
  try {
    // One anytime search of a whole mission would fly the future; a dynamic mission needs
    // a search at each event (the search policy's re-plans, docs/search.md), not this job.
    if (scenario.Dynamic()) {
      throw std::invalid_argument("Improve plan searches static missions only; a dynamic one re-plans at each "
                                  "report or loss: choose the policy '" + spec.substr(0, spec.find(',')) +
                                  ",search=1s' to fly it so");
    }
    // As infer::ParseSearchSpec, with a network from the studio's cache.
    infer::SearchSpec parsed;
    if (const std::optional<infer::NetworkSpec> network = infer::ParseNetworkSpec(spec)) {
      parsed.guide = infer::MakeNetworkGuide(CachedNetwork(*network), spec);
      parsed.options = network->decode.search;
    } else {
      parsed = infer::ParseSearchSpec(spec);
    }
    work->problem = std::make_shared<const sim::Problem>(scenario, rules);
    work->search = std::make_unique<infer::Search>(work->problem, *parsed.guide, parsed.options,
                                                   sim::Rng::ForStream(seed, 0).Bits());
  } catch (const std::exception& e) {
    return e.what();
  }
  work->revision = revision;
  work->label = choice.Label() + ", improved";
  m_running = true;
  m_job.Submit([work](JobOutbox<ImprovedPlan>& out) {
    // A slice: pieces of the search's steps (a decision of a rollout, an encoder step of a
    // frame, Search::StepPiece) for kSliceMs of wall time (at least one), then a snapshot
    // if better. Whole steps would be whole rollouts: seconds on 1,000 tasks in the page.
    infer::Search& search = *work->search;
    const auto t0 = std::chrono::steady_clock::now();
    bool stepped = false;
    while (std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() < kSliceMs) {
      if (!search.StepPiece()) break;
      stepped = true;
    }
    const auto now = std::chrono::steady_clock::now();
    const bool better = search.Improvements() != work->published;
    if (better) {
      if (work->published == 0) work->startCost = search.Best().outcome.cost;
      work->published = search.Improvements();
      work->plan = PlanOf(*work);
    }
    if (work->plan && (better || std::chrono::duration<double>(now - work->lastProgress).count() > kProgressEveryS)) {
      work->lastProgress = now;
      out.Publish({work->plan, {search.Rollouts(), search.Improvements(), search.Seconds(), work->startCost}});
    }
    return stepped ? Slice::kMore : Slice::kDone;
  });
  return "";
}

void Improver::Stop() {
  m_running = false;
  m_job.Cancel();
}

const ImprovedPlan* Improver::Latest() {
  if (std::optional<ImprovedPlan> p = m_job.Poll()) m_latest = std::move(*p);
  if (!m_job.Busy()) m_running = false;
  return m_latest ? &*m_latest : nullptr;
}

}  // namespace mrta::studio
