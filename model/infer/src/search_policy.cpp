// The search policy: a whole search at Begin(), then the best plan decision by decision.
#include <stdexcept>

#include "mrta/infer/policy.h"

namespace mrta::infer {

namespace {

class SearchPolicy final : public sim::Policy {
 public:
  SearchPolicy(const Guide& guide, SearchOptions options, std::string name)
      : m_guide(guide.Clone()), m_options(options), m_name(std::move(name)) {}

  std::string Name() const override { return m_name; }
  void Begin(const sim::Mission& mission, sim::Rng& rng) override {
    m_step = 0;
    m_plan.clear();
    m_greedy = mission.problem().Dynamic();
    if (m_greedy) {
      // A search flies the future, releases included, which no policy may see: the
      // guide decides greedily instead (docs/search.md).
      m_guide->Prepare(mission.problem());
      return;
    }
    Search search(mission.problemPtr(), *m_guide, m_options, rng.Bits());
    search.Run();
    m_plan = search.Best().decisions;
  }
  int Choose(const sim::Mission& mission, sim::Rng&) override {
    if (m_greedy) {
      const std::vector<float>* score = nullptr;
      const sim::NodeSpan nodes = m_guide->Score(mission, &score);
      int best = nodes[0];
      for (int k : nodes) {
        if ((*score)[k] > (*score)[best]) best = k;
      }
      return best;
    }
    if (m_step >= m_plan.size() || m_plan[m_step].robot != mission.Robot()) {
      throw std::logic_error(m_name + ": the mission diverged from the searched plan");
    }
    return m_plan[m_step++].node;
  }
  std::unique_ptr<sim::Policy> Clone() const override {
    return std::make_unique<SearchPolicy>(*m_guide, m_options, m_name);
  }

 private:
  std::unique_ptr<Guide> m_guide;
  SearchOptions m_options;
  std::string m_name;
  bool m_greedy = false;
  std::vector<sim::Decision> m_plan;
  size_t m_step = 0;
};

}  // namespace

std::unique_ptr<sim::Policy> MakeSearchPolicy(const Guide& guide, SearchOptions options, std::string name) {
  return std::make_unique<SearchPolicy>(guide, options, std::move(name));
}

}  // namespace mrta::infer
