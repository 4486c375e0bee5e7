// Training instances (problems.h).
#include "problems.h"

#include <algorithm>
#include <cmath>

#include "mrta/sim/generators.h"
#include "mrta/sim/rng.h"

namespace mrta::train {

ProblemList MakeProblems(const TrainConfig& c, uint64_t stream, int count, FleetSide side) {
  sim::Rng rng = sim::Rng::ForStream(c.seed, stream);
  sim::GeneratorSpec spec;
  spec.generator = "paper";
  spec.tasks = c.tasksMin + static_cast<int>(rng.Below(static_cast<uint64_t>(c.tasksMax - c.tasksMin + 1)));
  if (side == FleetSide::kAny) {
    spec.fleet.robots = c.robotsMin + static_cast<int>(rng.Below(static_cast<uint64_t>(c.robotsMax - c.robotsMin + 1)));
  } else {
    std::vector<int> fleets;  // TrainConfig::Check(): the split leaves fleets on both sides
    for (int r = c.robotsMin; r <= c.robotsMax; ++r) {
      if (InSplit(c, r) == (side == FleetSide::kInside)) fleets.push_back(r);
    }
    spec.fleet.robots = fleets.at(rng.Below(fleets.size()));
  }
  spec.count = count;
  spec.seed = rng.Bits();
  // A dynamic batch (drawn only when the mixture has them, so that a static run's
  // instances are those of a run without the dynamic keys).
  const bool dynamic = c.dynamicShare > 0 && rng.Uniform() < c.dynamicShare;
  if (dynamic) {
    spec.generator = c.dynamicGenerator;
    spec.dynamic.knownShare = c.dynamicKnown;
    spec.dynamic.lossesPerMission = c.dynamicLosses;
  }
  ProblemList out;
  for (sim::Scenario& s : sim::Generate(spec)) {
    if (dynamic && c.dynamicWaves > 0) {
      // Reports reach the fleet at the next wave, unless that is later than the
      // generator's latest report (kReportLeadH before the deadline): then the one before.
      const double w = c.dynamicWaves;
      for (sim::Task& t : s.tasks) {
        const double next = std::ceil(t.releaseH * w) / w;
        t.releaseH = next <= t.deadlineH - sim::kReportLeadH ? next : std::floor(t.releaseH * w) / w;
      }
    }
    out.push_back(std::make_shared<const sim::Problem>(std::move(s), c.rules));
  }
  return out;
}

uint64_t BatchStream(int epoch, int batch) { return (uint64_t{1} << 40) + uint64_t(epoch) * 100000 + batch; }
uint64_t BaselineStream(int generation, int part) { return (uint64_t{2} << 40) + uint64_t(generation) * 100000 + part; }
uint64_t ValidationStream(int part) { return (uint64_t{3} << 40) + part; }

std::vector<ProblemList> MakeSet(const TrainConfig& c, int count, const std::function<uint64_t(int)>& stream) {
  std::vector<ProblemList> out;
  for (int part = 0; count > 0; ++part) {
    const int n = std::min(count, c.batch);
    out.push_back(MakeProblems(c, stream(part), n));
    count -= n;
  }
  return out;
}

GreedyResult FlyGreedy(const infer::Network& net, const std::vector<ProblemList>& set, int threads, Communicator* comm) {
  if (comm && comm->WorldSize() > 1) {
    // This rank's missions (global order over the parts), flown part by part; then every
    // rank's (cost, completed, tasks) in rank order, which is the set's order.
    int n = 0;
    for (const ProblemList& part : set) n += static_cast<int>(part.size());
    const Shard mine = ShardOf(n, comm->WorldSize(), comm->Rank());
    std::vector<double> local;
    RolloutOptions greedy;
    greedy.threads = threads;
    int first = 0;
    for (const ProblemList& part : set) {
      const int lo = std::max(first, mine.begin), hi = std::min(first + static_cast<int>(part.size()), mine.end);
      if (lo < hi) {
        const ProblemList slice(part.begin() + (lo - first), part.begin() + (hi - first));
        const RolloutBatch r = Rollout(net, slice, greedy);
        for (size_t i = 0; i < slice.size(); ++i) local.insert(local.end(), {r.cost[i], double(r.completed[i]), double(slice[i]->NumTasks())});
      }
      first += static_cast<int>(part.size());
    }
    std::vector<int> counts = ShardSizes(n, comm->WorldSize());
    for (int& c : counts) c *= 3;
    const std::vector<double> all = comm->AllGather(local, counts);
    GreedyResult out;
    double done = 0, total = 0;
    for (size_t i = 0; i + 2 < all.size(); i += 3) {
      out.costs.push_back(all[i]);
      done += static_cast<int>(all[i + 1]), total += static_cast<int>(all[i + 2]);
      out.completeMissions += all[i + 1] == all[i + 2];
    }
    out.completion = total > 0 ? 100.0 * done / total : 0.0;
    return out;
  }
  GreedyResult out;
  double done = 0, total = 0;
  RolloutOptions greedy;
  greedy.threads = threads;
  for (const ProblemList& part : set) {
    const RolloutBatch r = Rollout(net, part, greedy);
    out.costs.insert(out.costs.end(), r.cost.begin(), r.cost.end());
    for (size_t i = 0; i < part.size(); ++i) {
      done += r.completed[i], total += part[i]->NumTasks();
      out.completeMissions += r.completed[i] == part[i]->NumTasks();
    }
  }
  out.completion = total > 0 ? 100.0 * done / total : 0.0;
  return out;
}

std::vector<double> GatherAll(Communicator* comm, const std::vector<double>& local) {
  if (!comm || comm->WorldSize() == 1) return local;
  std::vector<int> one(comm->WorldSize(), 1), counts;
  for (double c : comm->AllGather({static_cast<double>(local.size())}, one)) counts.push_back(static_cast<int>(c));
  return comm->AllGather(local, counts);
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / v.size();
}

}  // namespace mrta::train
