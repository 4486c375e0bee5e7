#include "mrta/infer/timing.h"

#include <chrono>

#include "mrta/sim/evaluate.h"

namespace mrta::infer {

namespace {
using Clock = std::chrono::steady_clock;
double Us(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::micro>(b - a).count(); }
}  // namespace

InferTiming TimeInference(const Network& network, const std::vector<std::shared_ptr<const sim::Problem>>& problems,
                          int repeats) {
  std::vector<double> encode, decision, mission;
  Encoding enc;
  std::vector<float> logp;
  double decisions = 0;
  for (int rep = 0; rep < repeats; ++rep) {
    double encodeSum = 0, decideSum = 0, missionSum = 0;
    long decided = 0;
    for (const auto& p : problems) {
      sim::Mission m(p);
      const auto t0 = Clock::now();
      network.Encode(*p, &enc);
      const auto t1 = Clock::now();
      encodeSum += Us(t0, t1);
      while (!m.Done()) {
        const auto a = Clock::now();
        network.LogProbs(m, &enc, &logp);
        const sim::NodeSpan allowed = enc.Actions().Nodes();
        int best = allowed[0];
        for (int k : allowed) {
          if (logp[k] > logp[best]) best = k;
        }
        decideSum += Us(a, Clock::now());
        m.Step(best);
        ++decided;
      }
      missionSum += Us(t0, Clock::now());
    }
    encode.push_back(encodeSum / problems.size());
    decision.push_back(decideSum / decided);
    mission.push_back(missionSum / problems.size());
    decisions = static_cast<double>(decided) / problems.size();
  }
  return {sim::Median(encode), sim::Median(decision), sim::Median(mission), decisions};
}

}  // namespace mrta::infer
