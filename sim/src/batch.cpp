#include "mrta/sim/batch.h"

namespace mrta::sim {

MissionBatch::MissionBatch(const std::vector<std::shared_ptr<const Problem>>& problems) {
  m_missions.reserve(problems.size());
  for (const auto& p : problems) m_missions.emplace_back(p);
  Reset();
}

void MissionBatch::Reset() {
  m_active = 0;
  for (Mission& m : m_missions) {
    m.Reset();
    m_active += !m.Done();
  }
}

void MissionBatch::Step(const int* actions) {
  const size_t size = m_missions.size();
  for (size_t b = 0; b < size; ++b) {
    Mission& m = m_missions[b];
    if (m.Done()) continue;
    m.Step(actions[b]);
    m_active -= m.Done();
  }
}

}  // namespace mrta::sim
