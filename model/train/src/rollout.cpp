// Rollouts for training (rollout.h).
#include "rollout.h"

#include <algorithm>
#include <atomic>

#include "mrta/eval/parallel.h"
#include "mrta/infer/features.h"
#include "mrta/infer/policy.h"

namespace mrta::train {

namespace {

/// One mission's record before padding.
struct Record {
  std::vector<int64_t> current, actions;
  std::vector<float> own, robots, others;
  std::vector<int> otherCount;
  std::vector<uint8_t> feasible, rivals, last, cover;
  // Dynamic missions: each recorded decision's known set, and each set's known nodes.
  std::vector<int> knownSet;
  std::vector<uint8_t> known;
  int sets = 0, lastVersion = -1;
};

}  // namespace

EncoderInputs MakeEncoderInputs(const infer::ModelConfig& cfg, const ProblemList& problems) {
  EncoderInputs in;
  const int n = problems[0]->NumNodes();
  in.neighbours = cfg.kind == infer::ModelKind::kCam ? infer::EffectiveNeighbours(cfg.neighbours, n - 1) : 0;
  in.nodeFeatures.reserve(problems.size() * n * 3);
  in.neighbourIds.reserve(problems.size() * (n - 1) * in.neighbours);
  for (const auto& p : problems) {
    const std::vector<float> nf = infer::NodeFeatures(*p);
    in.nodeFeatures.insert(in.nodeFeatures.end(), nf.begin(), nf.end());
    if (in.neighbours > 0) {
      const std::vector<int> nb = infer::Neighbours(*p, cfg.neighbours);
      in.neighbourIds.insert(in.neighbourIds.end(), nb.begin(), nb.end());
    }
  }
  return in;
}

RolloutBatch Rollout(const infer::Network& network, const ProblemList& problems, const RolloutOptions& options) {
  const infer::ModelConfig& cfg = network.config();
  const int b = static_cast<int>(problems.size());
  RolloutBatch out;
  out.missions = b;
  out.nodes = problems[0]->NumNodes();
  out.cost.resize(b);
  out.completed.resize(b);
  out.decisions.resize(b);
  const bool record = options.record != RolloutOptions::Record::kNothing;
  const bool skipForced = options.record == RolloutOptions::Record::kChoices;
  const Teacher* teacher = options.teacher;
  std::vector<Record> records(record ? b : 0);

  const infer::DynamicFeatureSet named = infer::FeaturesOf(cfg.dynamic);
  const bool rivals = named.rival, last = named.lastChance, cover = named.cover;
  std::atomic<int64_t> taught{0}, agreed{0};
  std::atomic<int> labelledMissions{0};
  std::atomic<int64_t> unlabelledDecisions{0};
  eval::ParallelWorkers(b, options.threads, [&](int, const eval::NextIndex& next) {
    const std::unique_ptr<sim::Policy> labeller = teacher ? teacher->NewLabeller() : nullptr;
    const bool teacherFlies = teacher && teacher->TeacherFlies();
    int64_t myTaught = 0, myAgreed = 0;
    infer::DecodeOptions decode;
    decode.mode = options.decode == RolloutOptions::Decode::kSample ? infer::DecodeOptions::Mode::kSample
                                                                     : infer::DecodeOptions::Mode::kGreedy;
    infer::Encoding encoding;
    std::vector<float> logp;
    infer::DecisionFeatures f;
    const size_t perMission = static_cast<size_t>(problems[0]->NumNodes()) * cfg.embed;
    for (int i = next(); i >= 0; i = next()) {
      auto encode = [&]() {
        if (options.embeddings && !problems[i]->Dynamic()) {
          network.EncodeFrom(*problems[i], options.embeddings + perMission * i, &encoding);
        } else {
          network.Encode(*problems[i], &encoding);
        }
      };
      // A scripted teacher's lesson, or the mission it leaves unlabelled.
      Lesson lesson;
      if (teacher && teacher->Scripted()) {
        encode();
        Unlabelled left;
        std::optional<Lesson> planned = teacher->Plan(network, problems[i], &encoding, &left);
        if (!planned) {
          out.cost[i] = left.outcome.cost;
          out.completed[i] = left.outcome.completed;
          out.decisions[i] = left.decisions;
          unlabelledDecisions += left.decisions;
          continue;
        }
        lesson = std::move(*planned);
      }
      const std::vector<sim::Decision>& script = lesson.script;
      sim::Mission m(problems[i]);
      sim::Rng rng = sim::Rng::ForStream(options.seed, options.firstStream + static_cast<uint64_t>(i));
      encode();
      Record* r = record ? &records[i] : nullptr;
      sim::Rng teacherRng = sim::Rng::ForStream(options.seed ^ 0x7eac4e7ULL, options.firstStream + static_cast<uint64_t>(i));
      if (labeller) labeller->Begin(m, teacherRng);
      int decisions = 0;
      while (!m.Done()) {
        ++decisions;
        network.LogProbs(m, &encoding, &logp);
        const infer::ActionSet& actions = encoding.Actions();
        const bool labelled = labeller || !script.empty();
        const int label = labeller ? labeller->Choose(m, teacherRng) : labelled ? script.at(decisions - 1).node : -1;
        // A forced decision (one allowed node) has log-probability 0 and no gradient.
        const bool recorded = r && (!skipForced || actions.size() > 1) && (!labelled || actions.Mask()[label]) &&
                              (lesson.onlyDecision < 0 || decisions - 1 == lesson.onlyDecision);
        if (recorded) {
          infer::ComputeDecisionFeatures(m, cfg, &f);
          if (m.problem().Dynamic()) {
            // The known set this decision is encoded on (LogProbs re-encodes when it changes).
            if (r->sets == 0 || m.KnownVersion() != r->lastVersion) {
              for (int k = 0; k < m.problem().NumNodes(); ++k) r->known.push_back(m.Known(k) ? 1 : 0);
              r->lastVersion = m.KnownVersion();
              ++r->sets;
            }
            r->knownSet.push_back(r->sets - 1);
          }
          r->current.push_back(f.current);
          r->own.insert(r->own.end(), f.own, f.own + infer::kOwnFeatures);
          r->robots.insert(r->robots.end(), f.robots.begin(), f.robots.end());
          // Pooled: the others not lost, then zero rows up to the fleet's R - 1.
          r->others.insert(r->others.end(), f.others.begin(), f.others.end());
          if (cfg.context == infer::ContextKind::kPooled) {
            r->others.resize(r->others.size() + (m.NumRobots() - 1) * infer::kOtherFeatures - f.others.size(), 0.0f);
            r->otherCount.push_back(static_cast<int>(f.others.size() / infer::kOtherFeatures));
          }
          r->feasible.insert(r->feasible.end(), actions.Mask(), actions.Mask() + m.problem().NumNodes());
          auto keep = [&](const float* flags, std::vector<uint8_t>* to) {
            for (int j = 0; j < m.problem().NumNodes(); ++j) to->push_back(flags[j] != 0.0f);
          };
          if (rivals) keep(encoding.Rivals(), &r->rivals);
          if (last) keep(encoding.LastChance(), &r->last);
          if (cover) {
            const float* fractions = encoding.Cover();
            for (int j = 0; j < m.problem().NumNodes(); ++j) r->cover.push_back(infer::CoverCode(fractions[j]));
          }
        }
        if (labelled && recorded) {
          int best = actions.Nodes()[0];  // greedy's choice: the most probable, ties to the lower index
          for (int j : actions.Nodes()) best = logp[j] > logp[best] ? j : best;
          ++myTaught;
          myAgreed += best == label;
        }
        const int node = labelled && (teacherFlies || !script.empty())
                             ? label
                             : infer::SelectNode(logp, actions.Nodes(), decode, rng);
        if (recorded) r->actions.push_back(labelled ? label : node);
        m.Step(node);
      }
      out.decisions[i] = decisions;
      out.cost[i] = m.Result().cost;
      out.completed[i] = m.Result().completed;
      if (labeller || !script.empty()) ++labelledMissions;
      if (lesson.onlyDecision >= 0) unlabelledDecisions += decisions - 1;  // only the deviation is recorded
    }
    taught += myTaught;
    agreed += myAgreed;
  });
  out.taught = taught;
  out.labelledMissions = labelledMissions;
  out.unlabelledDecisions = unlabelledDecisions;
  out.agreed = agreed;
  if (!record) return out;

  // Pad to the longest mission.
  const int n = out.nodes;
  const int robots = problems[0]->NumRobots();
  out.robotsWidth = cfg.context == infer::ContextKind::kPaper ? 4 * robots : 1;
  out.others = cfg.context == infer::ContextKind::kPooled ? robots - 1 : 0;
  for (const Record& r : records) out.steps = std::max(out.steps, static_cast<int>(r.actions.size()));
  for (const Record& r : records) out.knownSets = std::max(out.knownSets, r.sets);
  const size_t bt = static_cast<size_t>(b) * out.steps;
  out.current.assign(bt, 0);
  out.actions.assign(bt, 0);
  out.valid.assign(bt, 0);
  out.own.assign(bt * infer::kOwnFeatures, 0.0f);
  out.robots.assign(bt * out.robotsWidth, 0.0f);
  out.otherFeatures.assign(bt * out.others * infer::kOtherFeatures, 0.0f);
  out.otherCount.assign(bt, 0);
  out.feasible.assign(bt * n, 0);
  if (rivals) out.rivals.assign(bt * n, 0);
  if (last) out.last.assign(bt * n, 0);
  if (cover) out.cover.assign(bt * n, 0);
  if (out.knownSets > 0) {
    out.knownSet.assign(bt, 0);
    out.known.assign(static_cast<size_t>(b) * out.knownSets * n, 1);
  }
  for (int i = 0; i < b; ++i) {
    const Record& r = records[i];
    const size_t steps = r.actions.size();
    const size_t base = static_cast<size_t>(i) * out.steps;
    std::copy(r.current.begin(), r.current.end(), out.current.begin() + base);
    std::copy(r.actions.begin(), r.actions.end(), out.actions.begin() + base);
    std::fill(out.valid.begin() + base, out.valid.begin() + base + steps, 1);
    std::copy(r.own.begin(), r.own.end(), out.own.begin() + base * infer::kOwnFeatures);
    std::copy(r.robots.begin(), r.robots.end(), out.robots.begin() + base * out.robotsWidth);
    std::copy(r.others.begin(), r.others.end(), out.otherFeatures.begin() + base * out.others * infer::kOtherFeatures);
    std::copy(r.otherCount.begin(), r.otherCount.end(), out.otherCount.begin() + base);
    std::copy(r.feasible.begin(), r.feasible.end(), out.feasible.begin() + base * n);
    if (rivals) std::copy(r.rivals.begin(), r.rivals.end(), out.rivals.begin() + base * n);
    if (last) std::copy(r.last.begin(), r.last.end(), out.last.begin() + base * n);
    if (cover) std::copy(r.cover.begin(), r.cover.end(), out.cover.begin() + base * n);
    if (out.knownSets > 0) {
      std::copy(r.knownSet.begin(), r.knownSet.end(), out.knownSet.begin() + base);
      std::copy(r.known.begin(), r.known.end(), out.known.begin() + static_cast<size_t>(i) * out.knownSets * n);
    }
    for (size_t t = steps; t < static_cast<size_t>(out.steps); ++t) out.feasible[(base + t) * n] = 1;  // padding: depot
  }
  return out;
}

}  // namespace mrta::train
