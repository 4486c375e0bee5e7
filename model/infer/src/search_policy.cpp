// The search policy: a whole search at Begin(), then the best plan decision by decision.
// On a dynamic mission it plans on the known part of the mission (sim::RestrictToKnown)
// and plans again at every availability event or loss (docs/search.md#dynamic-missions).
#include <stdexcept>

#include "mrta/infer/policy.h"
#include "mrta/sim/restrict.h"

namespace mrta::infer {

namespace {

/// Robots lost by now: a loss changes what a plan can do, whether or not it frees a task.
int LostCount(const sim::Mission& m) {
  int lost = 0;
  for (int r = 0; r < m.NumRobots(); ++r) lost += m.Lost(r);
  return lost;
}

bool AnyKnown(const sim::Mission& m) {
  for (int k = 1; k <= m.problem().NumTasks(); ++k) {
    if (m.Known(k)) return true;
  }
  return false;
}

class SearchPolicy final : public sim::Policy {
 public:
  SearchPolicy(const Guide& guide, SearchOptions options, std::string name)
      : m_guide(guide.Clone()), m_options(options), m_name(std::move(name)) {}

  std::string Name() const override { return m_name; }
  void Begin(const sim::Mission& mission, sim::Rng& rng) override {
    m_step = 0;
    m_plan.clear();
    m_plans = 0;
    m_seed = rng.Bits();
    m_dynamic = mission.problem().Dynamic();
    if (m_dynamic) {
      Replan(mission);
      return;
    }
    Search search(mission.problemPtr(), *m_guide, m_options, m_seed);
    search.Run();
    m_plan = search.Best().decisions;
  }
  int Choose(const sim::Mission& mission, sim::Rng&) override {
    if (m_dynamic && (mission.KnownVersion() != m_knownVersion || LostCount(mission) != m_lost)) Replan(mission);
    if (m_step < m_plan.size()) {
      if (m_plan[m_step].robot != mission.Robot()) {
        throw std::logic_error(m_name + ": the mission diverged from the searched plan");
      }
      return m_plan[m_step++].node;
    }
    // A dynamic mission past its plan: the known part's mission is over (every known task
    // served or lost), so the robots fly home or wait there for the next event.
    if (m_dynamic && mission.IsFeasible(0)) return 0;
    throw std::logic_error(m_name + ": the mission went on past the searched plan");
  }
  std::unique_ptr<sim::Policy> Clone() const override {
    return std::make_unique<SearchPolicy>(*m_guide, m_options, m_name);
  }

 private:
  /// Searches the known part of `mission` from its state with the whole budget and keeps
  /// the best plan's decisions after now, in the real mission's node numbers.
  void Replan(const sim::Mission& mission) {
    m_knownVersion = mission.KnownVersion();
    m_lost = LostCount(mission);
    m_plan.clear();
    m_step = 0;
    if (!AnyKnown(mission)) return;  // only waiting is feasible: the first release plans
    const sim::KnownMission known = sim::RestrictToKnown(mission);
    // Plan i's rollouts: stream i of the mission's seed (the first plan is the seed's own).
    const uint64_t seed = m_plans == 0 ? m_seed : sim::Rng::ForStream(m_seed, static_cast<uint64_t>(m_plans)).Bits();
    ++m_plans;
    Search search(known.mission, *m_guide, m_options, seed);
    search.Run();
    const std::vector<sim::Decision>& best = search.Best().decisions;
    for (size_t i = known.mission.Decisions().size(); i < best.size(); ++i) {
      sim::Decision d = best[i];
      d.node = known.toOriginal[d.node];
      m_plan.push_back(d);
    }
  }

  std::unique_ptr<Guide> m_guide;
  SearchOptions m_options;
  std::string m_name;
  bool m_dynamic = false;
  uint64_t m_seed = 0;             // the mission's: every plan's rollouts derive from it
  int m_plans = 0;                 // plans searched in this mission (dynamic)
  int m_knownVersion = 0;          // Mission::KnownVersion the plan was made at
  int m_lost = 0;                  // robots lost when it was made
  std::vector<sim::Decision> m_plan;  // the decisions still to fly, real node numbers
  size_t m_step = 0;
};

}  // namespace

std::unique_ptr<sim::Policy> MakeSearchPolicy(const Guide& guide, SearchOptions options, std::string name) {
  return std::make_unique<SearchPolicy>(guide, options, std::move(name));
}

}  // namespace mrta::infer
