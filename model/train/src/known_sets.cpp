// Known sets of dynamic missions in the teacher-forced pass (known_sets.h).
#include "known_sets.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "mrta/infer/features.h"

namespace mrta::train {

EncoderInputs KnownSetInputs(const infer::ModelConfig& cfg, const ProblemList& problems, const RolloutBatch& r) {
  const int b = r.missions, sets = r.knownSets, n = r.nodes;
  EncoderInputs in;
  in.neighbours = cfg.kind == infer::ModelKind::kCam ? infer::EffectiveNeighbours(cfg.neighbours, n - 1) : 0;
  in.nodeFeatures.reserve(static_cast<size_t>(b) * sets * n * 3);
  in.neighbourIds.reserve(static_cast<size_t>(b) * sets * (n - 1) * in.neighbours);
  for (int i = 0; i < b; ++i) {
    const sim::Problem& p = *problems[i];
    const std::vector<float> features = infer::NodeFeatures(p);
    for (int g = 0; g < sets; ++g) {
      in.nodeFeatures.insert(in.nodeFeatures.end(), features.begin(), features.end());
      if (in.neighbours == 0) continue;
      const uint8_t* known = r.known.data() + (static_cast<size_t>(i) * sets + g) * n;
      // The scenario of the known tasks, as the Eigen encoder sees it.
      std::vector<int> rows;
      sim::Scenario sub = infer::KnownScenario(p, known, &rows);
      const int kept = static_cast<int>(rows.size());
      if (infer::EffectiveNeighbours(cfg.neighbours, kept) != in.neighbours) {
        throw std::invalid_argument("train: a dynamic mission decided with " + std::to_string(kept) +
                                    " known tasks, too few for CAM's " + std::to_string(in.neighbours) +
                                    " neighbours; raise dynamic_known or tasks_min");
      }
      std::vector<int64_t> ids(static_cast<size_t>(n - 1) * in.neighbours, 0);
      if (kept > 0) {
        const std::vector<int> nb = infer::Neighbours(sim::Problem(std::move(sub), p.rules()), cfg.neighbours);
        for (int s = 0; s < kept; ++s) {
          for (int j = 0; j < in.neighbours; ++j) {
            ids[static_cast<size_t>(rows[s] - 1) * in.neighbours + j] = rows[nb[static_cast<size_t>(s) * in.neighbours + j] - 1];
          }
        }
      }
      in.neighbourIds.insert(in.neighbourIds.end(), ids.begin(), ids.end());
    }
  }
  return in;
}

RolloutBatch KnownSetDecisions(const RolloutBatch& r, int set) {
  const int b = r.missions, n = r.nodes;
  RolloutBatch out;
  out.missions = b;
  out.nodes = n;
  out.robotsWidth = r.robotsWidth;
  out.others = r.others;
  out.cost = r.cost;
  out.completed = r.completed;
  out.decisions = r.decisions;
  std::vector<std::vector<int>> steps(b);  // each mission's steps on `set`
  for (int i = 0; i < b; ++i) {
    for (int t = 0; t < r.steps; ++t) {
      const size_t at = static_cast<size_t>(i) * r.steps + t;
      if (r.valid[at] && r.knownSet[at] == set) steps[i].push_back(t);
    }
    out.steps = std::max(out.steps, static_cast<int>(steps[i].size()));
  }
  const size_t bt = static_cast<size_t>(b) * out.steps;
  const int own = infer::kOwnFeatures, others = r.others * infer::kOtherFeatures;
  out.current.assign(bt, 0);
  out.actions.assign(bt, 0);
  out.valid.assign(bt, 0);
  out.own.assign(bt * own, 0.0f);
  out.robots.assign(bt * r.robotsWidth, 0.0f);
  out.otherFeatures.assign(bt * others, 0.0f);
  out.otherCount.assign(bt, 0);
  out.feasible.assign(bt * n, 0);
  if (!r.rivals.empty()) out.rivals.assign(bt * n, 0);
  if (!r.last.empty()) out.last.assign(bt * n, 0);
  if (!r.cover.empty()) out.cover.assign(bt * n, 0);
  // Copies `width` values of step `from` of r into step `to` of out.
  auto move = [](const auto& src, auto& dst, size_t from, size_t to, size_t width) {
    std::copy(src.begin() + from * width, src.begin() + (from + 1) * width, dst.begin() + to * width);
  };
  for (int i = 0; i < b; ++i) {
    for (size_t s = 0; s < static_cast<size_t>(out.steps); ++s) {
      const size_t to = static_cast<size_t>(i) * out.steps + s;
      if (s >= steps[i].size()) {
        out.feasible[to * n] = 1;  // padding: the depot
        continue;
      }
      const size_t from = static_cast<size_t>(i) * r.steps + steps[i][s];
      out.current[to] = r.current[from];
      out.actions[to] = r.actions[from];
      out.valid[to] = 1;
      out.otherCount[to] = r.otherCount[from];
      move(r.own, out.own, from, to, own);
      move(r.robots, out.robots, from, to, r.robotsWidth);
      move(r.otherFeatures, out.otherFeatures, from, to, others);
      move(r.feasible, out.feasible, from, to, n);
      if (!r.rivals.empty()) move(r.rivals, out.rivals, from, to, n);
      if (!r.last.empty()) move(r.last, out.last, from, to, n);
      if (!r.cover.empty()) move(r.cover, out.cover, from, to, n);
    }
  }
  return out;
}

}  // namespace mrta::train
