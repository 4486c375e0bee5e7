// The search engine of search.h: frames (symmetries of the square), greedy rollouts,
// multiple starts, simulation-guided beam search and branching from the best plan.
#include "mrta/infer/search.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <deque>
#include <limits>
#include <optional>
#include <stdexcept>

#include "mrta/sim/policy.h"
#include "mrta/sim/rng.h"
#include "mrta/sim/symmetry.h"

namespace mrta::infer {

double ThreadSeconds() {
#if defined(CLOCK_THREAD_CPUTIME_ID)
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) == 0) return static_cast<double>(ts.tv_sec) + 1e-9 * ts.tv_nsec;
#endif
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

bool BetterOutcome(const sim::Outcome& a, const sim::Outcome& b) {
  if (a.cost != b.cost) return a.cost < b.cost;
  return a.distanceKm < b.distanceKm;
}

namespace {

/// A plan's nodes per robot, handed out in order as each robot decides.
class PlanCursor {
 public:
  /// The decisions of `plan` from index `from` on (those before are the root's prefix).
  PlanCursor(const std::vector<sim::Decision>& plan, int robots, size_t from = 0) : m_queues(static_cast<size_t>(robots)) {
    for (size_t i = from; i < plan.size(); ++i) {
      const sim::Decision& d = plan[i];
      if (d.robot >= 0 && d.robot < robots) m_queues[d.robot].push_back(d.node);
    }
  }
  /// The robot's next planned node the rules allow now (skipping refused ones), else
  /// the depot if allowed, else the first feasible node.
  int Next(const sim::Mission& m) {
    std::deque<int>& q = m_queues[m.Robot()];
    while (!q.empty()) {
      const int node = q.front();
      q.pop_front();
      if (m.IsFeasible(node)) return node;
    }
    return m.IsFeasible(0) ? 0 : m.FeasibleNodes()[0];
  }

 private:
  std::vector<std::deque<int>> m_queues;
};

int Greedy(sim::NodeSpan nodes, const std::vector<float>& score) {
  int best = nodes[0];
  for (int k : nodes) {
    if (score[k] > score[best]) best = k;
  }
  return best;
}

/// A draw from softmax(score / T) over `nodes`, leaving out `excluded` (-1: none);
/// -1 if nothing is left.
int Sample(sim::NodeSpan nodes, const std::vector<float>& score, double temperature, int excluded, sim::Rng& rng) {
  const double invT = 1.0 / temperature;
  double top = -std::numeric_limits<double>::infinity();
  for (int k : nodes) {
    if (k != excluded) top = std::max(top, score[k] * invT);
  }
  if (!std::isfinite(top)) return -1;
  double total = 0.0;
  for (int k : nodes) {
    if (k != excluded) total += std::exp(score[k] * invT - top);
  }
  double u = rng.Uniform() * total;
  int last = -1;
  for (int k : nodes) {
    if (k == excluded) continue;
    last = k;
    u -= std::exp(score[k] * invT - top);
    if (u < 0) return k;
  }
  return last;
}

class NetworkGuide final : public Guide {
 public:
  NetworkGuide(std::shared_ptr<const Network> network, std::string name)
      : m_network(std::move(network)), m_name(std::move(name)) {}
  std::string Name() const override { return m_name; }
  bool SeesCoordinates() const override { return true; }
  void Prepare(const sim::Problem& problem) override { m_network->Encode(problem, &m_encoding); }
  bool PrepareStep(const sim::Problem& problem) override {
    // As Encode (BeginEncode, then EncodeStep until done), a step per call.
    if (m_preparing != &problem) {
      m_network->BeginEncode(problem, &m_encoding);
      m_preparing = &problem;
    }
    if (!m_network->EncodeStep(&m_encoding)) return false;
    m_preparing = nullptr;
    return true;
  }
  sim::NodeSpan Score(const sim::Mission& mission, const std::vector<float>** scores) override {
    m_network->LogProbs(mission, &m_encoding, &m_logp);
    *scores = &m_logp;
    return m_encoding.Actions().Nodes();
  }
  std::unique_ptr<Guide> Clone() const override { return std::make_unique<NetworkGuide>(m_network, m_name); }

 private:
  std::shared_ptr<const Network> m_network;
  std::string m_name;
  Encoding m_encoding;
  const sim::Problem* m_preparing = nullptr;  // PrepareStep: the problem being encoded
  std::vector<float> m_logp;
};

class SlackGuide final : public Guide {
 public:
  std::string Name() const override { return "slack"; }
  bool SeesCoordinates() const override { return false; }
  void Prepare(const sim::Problem& problem) override {
    m_score.assign(static_cast<size_t>(problem.NumNodes()), 0.0f);
    m_nodes.reserve(static_cast<size_t>(problem.NumNodes()));
  }
  sim::NodeSpan Score(const sim::Mission& m, const std::vector<float>** scores) override {
    // The choices of sim's ChooseByScore: the tasks reached in time, else the depot,
    // else every feasible task.
    const sim::Problem& p = m.problem();
    const double speed = p.scenario().fleet.speedKmh;
    const int from = m.robot(m.Robot()).node;
    m_nodes.clear();
    for (int k : m.FeasibleNodes()) {
      if (k == 0) continue;
      const double travelH = p.Dist(from, k) / speed;
      if (m.NowH() + travelH < p.DeadlineH(k)) {
        m_nodes.push_back(k);
        m_score[k] = static_cast<float>(-kScale * sim::SlackScoreH(m, k, travelH));
      }
    }
    if (m_nodes.empty() && m.IsFeasible(0)) {
      m_nodes.push_back(0);
      m_score[0] = 0.0f;
    }
    if (m_nodes.empty()) {
      for (int k : m.FeasibleNodes()) {
        m_nodes.push_back(k);
        m_score[k] = static_cast<float>(-kScale * sim::SlackScoreH(m, k, p.Dist(from, k) / speed));
      }
    }
    *scores = &m_score;
    return sim::NodeSpan{m_nodes.data(), m_nodes.size()};
  }
  std::unique_ptr<Guide> Clone() const override { return std::make_unique<SlackGuide>(); }

 private:
  static constexpr double kScale = 20.0;  // 0.05 h of score is one e-fold at t = 1
  std::vector<float> m_score;
  std::vector<int> m_nodes;
};

}  // namespace

std::unique_ptr<Guide> MakeNetworkGuide(std::shared_ptr<const Network> network, std::string name) {
  return std::make_unique<NetworkGuide>(std::move(network), std::move(name));
}

std::unique_ptr<Guide> MakeSlackGuide() { return std::make_unique<SlackGuide>(); }

sim::Outcome FlyPlan(sim::Mission& mission, const std::vector<sim::Decision>& plan) {
  mission.Reset();
  return FlyPlanFrom(mission, plan, 0);
}

sim::Outcome FlyPlanFrom(sim::Mission& mission, const std::vector<sim::Decision>& plan, size_t from) {
  PlanCursor cursor(plan, mission.NumRobots(), from);
  while (!mission.Done()) mission.Step(cursor.Next(mission));
  return mission.Result();
}

// ---------------------------------------------------------------------------------------

struct Search::Impl {
  /// One symmetry of the square: its problem, its guide, and the best plan flown on it.
  struct Frame {
    int symmetry = 0;
    std::shared_ptr<const sim::Problem> problem;
    std::unique_ptr<Guide> guide;
    bool prepared = false;            // guide->Prepare (or PrepareStep) is done
    std::optional<sim::Mission> root; // the search's root state in this frame
    int replayed = -1;                // Improvements() of the plan in `states`
    std::vector<sim::Mission> states; // the state before each of its decisions
    std::vector<int> nodes;           // the node chosen at each
    /// Repairs of that plan: per task it leaves unserved, the decisions where the
    /// deciding robot could still reach it in time (none listed: no such decision).
    std::vector<std::vector<size_t>> repairs;
    std::vector<int> unserved;        // the task of each entry of `repairs`
  };
  /// A child of simulation-guided beam search: its state and its greedy rollout's outcome.
  struct Child {
    sim::Mission state;
    sim::Outcome outcome;
  };
  /// The rollout of the Step under way (every Step flies one): flown at once, or a
  /// decision a piece (StepPiece).
  struct Flying {
    int frame = 0;
    sim::Mission state;  // where it is
    bool sample = false;
    sim::Rng rng;        // its draws (the Step's stream, as the Step left it)
    std::optional<sim::Mission> child;  // a beam child: the state its depth keeps (BeamDone)
  };

  std::shared_ptr<const sim::Problem> problem;
  sim::Mission root;   // where every rollout starts (Reset for a whole mission)
  size_t prefix = 0;   // root's decisions: the plan's decisions before it are fixed
  SearchOptions options;
  uint64_t seed = 0;
  std::unique_ptr<Guide> prototype;
  std::vector<Frame> frames;
  SearchBest best;
  int improvements = 0;
  int rollouts = 0;
  double seconds = 0.0;
  // Schedule: greedy per frame, then starts, then the beam, then branching.
  int startsDone = 0;
  bool beamDone = false;
  std::vector<sim::Mission> beam;
  std::vector<std::pair<int, int>> pending;  // (beam state, node) still to roll out at this depth
  std::vector<Child> children;
  // The Step under way: its random stream, the frames it prepares first when in pieces
  // (FramesNeeded), its rollout once set up.
  bool midStep = false;
  sim::Rng stepRng{0};
  std::vector<int> needed;
  int replayFirst = -1;  // in pieces, a branch's frame: its Replay too, before the setup
  std::optional<Flying> flying;
  /// A Replay under way (ReplayPiece): the best plan flown again, its cursor.
  struct Replaying {
    sim::Mission mission;
    PlanCursor cursor;
  };
  std::optional<Replaying> replaying;
  /// Decisions a piece of a Replay flies (each keeps a copy of the state).
  static constexpr size_t kReplayDecisions = 16;

  Impl(sim::Mission start, const Guide& guide, SearchOptions o, uint64_t s)
      : problem(start.problemPtr()), root(std::move(start)), prefix(root.Decisions().size()), options(o), seed(s),
        prototype(guide.Clone()) {
    if (root.Done()) throw std::invalid_argument("search: the mission is over");
    const int count = guide.SeesCoordinates() ? std::clamp(options.symmetries, 1, sim::kSquareSymmetries) : 1;
    for (int f = 0; f < count; ++f) {
      Frame frame;
      frame.symmetry = f;
      // From a state: a symmetry is a frame only if the root's decisions replay there
      // exactly (the same robot decides each, each is feasible, the same robot decides
      // next); rounding of the transformed coordinates could change them.
      if (prefix > 0 && f > 0 && !ReplayRoot(&frame)) continue;
      frames.push_back(std::move(frame));
    }
    if (options.improve != SearchOptions::Improve::kBeam) beamDone = true;
    // On a dynamic problem (the known part of a mission) distance saved there is measured
    // without the victims still to come: only more tasks served counts (docs/search.md).
    if (options.objective == SearchOptions::Objective::kAuto) {
      options.objective = problem->Dynamic() ? SearchOptions::Objective::kServed : SearchOptions::Objective::kCost;
    }
  }

  /// The problem under a symmetry (the same rules and horizon).
  std::shared_ptr<const sim::Problem> Transformed(int symmetry) const {
    return std::make_shared<const sim::Problem>(sim::TransformScenario(problem->scenario(), symmetry), problem->rules(),
                                                sim::OpenHorizon{problem->OpenUntilH()});
  }

  /// Builds frame's problem and root by replaying the root's decisions; false if they do
  /// not replay exactly.
  bool ReplayRoot(Frame* frame) const {
    frame->problem = Transformed(frame->symmetry);
    sim::Mission m(frame->problem);
    for (const sim::Decision& d : root.Decisions()) {
      if (m.Done() || m.Robot() != d.robot || !m.IsFeasible(d.node)) return false;
      m.Step(d.node);
    }
    if (m.Done() || m.Robot() != root.Robot()) return false;
    frame->root.emplace(std::move(m));
    return true;
  }

  /// Frame `f` with its problem, root and guide (not prepared yet the first time).
  Frame& Built(int f) {
    Frame& frame = frames[f];
    if (!frame.guide) {
      if (frame.symmetry == 0) {
        frame.problem = problem;
        frame.root.emplace(root);
      } else if (!frame.root) {
        frame.problem = Transformed(frame.symmetry);
        frame.root.emplace(frame.problem);
      }
      frame.guide = prototype->Clone();
    }
    return frame;
  }

  /// Frame `f`, its guide prepared (whole, unless StepPiece did it in pieces).
  Frame& Ready(int f) {
    Frame& frame = Built(f);
    if (!frame.prepared) {
      frame.guide->Prepare(*frame.problem);
      frame.prepared = true;
    }
    return frame;
  }

  /// A fresh copy of frame's root (a whole mission: a new one, whose buffers are sized
  /// for the mission, where a copy's would grow while stepping).
  sim::Mission Start(const Frame& frame) const { return prefix == 0 ? sim::Mission(frame.problem) : *frame.root; }

  /// The outcome of a finished mission of frame `f` on the original scenario; offers it.
  sim::Outcome Offer(const Frame& frame, const sim::Mission& done) {
    ++rollouts;
    sim::Outcome outcome;
    const std::vector<sim::Decision>* decisions = &done.Decisions();
    std::optional<sim::Mission> original;
    if (frame.symmetry == 0) {
      outcome = done.Result();
    } else {
      original.emplace(prefix == 0 ? sim::Mission(problem) : root);
      outcome = FlyPlanFrom(*original, done.Decisions(), prefix);
      decisions = &original->Decisions();
    }
    const bool better = options.objective == SearchOptions::Objective::kServed
                            ? outcome.completed > best.outcome.completed
                            : BetterOutcome(outcome, best.outcome);
    if (best.outcome.tasks == 0 || better) {
      best.decisions = *decisions;
      best.outcome = outcome;
      best.rollout = rollouts;
      best.symmetry = frame.symmetry;
      ++improvements;
    }
    return outcome;
  }

  /// The Step's rollout: from `state`, greedily (or sampling at the options' temperature,
  /// drawing from `rng` as the Step left it) to the end, then offered; Fly flies it.
  /// `child`: a beam child's state, which joins its depth with the outcome (BeamDone).
  void Rollout(Frame& frame, sim::Mission state, bool sample, const sim::Rng& rng,
               std::optional<sim::Mission> child = std::nullopt) {
    flying.emplace(Flying{static_cast<int>(&frame - frames.data()), std::move(state), sample, rng, std::move(child)});
  }

  /// Flies the rollout a decision (`whole`: to the end); true once it has ended and been
  /// offered (and a beam child has joined its depth).
  bool Fly(bool whole) {
    Flying& r = *flying;
    Frame& frame = frames[static_cast<size_t>(r.frame)];
    const std::vector<float>* score = nullptr;
    while (!r.state.Done()) {
      const sim::NodeSpan nodes = frame.guide->Score(r.state, &score);
      const int node = r.sample ? Sample(nodes, *score, options.temperature, -1, r.rng) : Greedy(nodes, *score);
      r.state.Step(node);
      if (!whole) return false;
    }
    const sim::Outcome outcome = Offer(frame, r.state);
    std::optional<sim::Mission> child = std::move(r.child);
    flying.reset();
    if (child) BeamDone(std::move(*child), outcome);
    return true;
  }

  /// The best plan flown on frame `f`, with the state before every decision.
  void Replay(Frame& frame) {
    while (!ReplayPiece(frame, std::numeric_limits<size_t>::max())) {
    }
  }

  /// Replay in pieces of at most `decisions` decisions (then the repairs' list in one);
  /// true once frame's replay is of the best plan.
  bool ReplayPiece(Frame& frame, size_t decisions) {
    if (frame.replayed == improvements) return true;
    if (!replaying) {
      frame.states.clear();
      frame.nodes.clear();
      sim::Mission m = Start(frame);
      const int robots = m.NumRobots();
      replaying.emplace(Replaying{std::move(m), PlanCursor(best.decisions, robots, prefix)});
    }
    sim::Mission& m = replaying->mission;
    for (size_t i = 0; i < decisions && !m.Done(); ++i) {
      frame.states.push_back(m);
      const int node = replaying->cursor.Next(m);
      frame.nodes.push_back(node);
      m.Step(node);
    }
    if (!m.Done()) return false;
    frame.replayed = improvements;
    ListRepairs(frame, m);
    replaying.reset();
    return true;
  }

  /// For every task the replayed plan `done` leaves unserved, the decisions of the plan
  /// where it is feasible and the deciding robot would arrive before its deadline.
  static void ListRepairs(Frame& frame, const sim::Mission& done) {
    frame.repairs.clear();
    frame.unserved.clear();
    const sim::Problem& p = *frame.problem;
    for (int k = 1; k <= p.NumTasks(); ++k) {
      if (done.TaskOutcome(k) == sim::TaskState::kCompleted || !done.Known(k)) continue;
      std::vector<size_t> at;
      for (size_t i = 0; i < frame.states.size(); ++i) {
        const sim::Mission& s = frame.states[i];
        if (sim::ReachableInTime(s, k)) at.push_back(i);
      }
      if (at.empty()) continue;
      frame.repairs.push_back(std::move(at));
      frame.unserved.push_back(k);
    }
  }

  /// A repair of the best plan in `frame`: one of its unserved tasks that some robot
  /// could still reach, forced at one such decision, then greedily to the end.
  void Repair(Frame& frame, sim::Rng& rng) {
    const size_t task = rng.Below(frame.repairs.size());
    const std::vector<size_t>& at = frame.repairs[task];
    sim::Mission state = frame.states[at[rng.Below(at.size())]];
    state.Step(frame.unserved[task]);
    Rollout(frame, std::move(state), false, rng);
  }

  void Branch(sim::Rng& rng) {
    Frame& frame = Ready(static_cast<int>(rng.Below(frames.size())));
    Replay(frame);
    const bool sample = options.improve == SearchOptions::Improve::kSample;
    if (!sample && options.repair > 0 && !frame.repairs.empty() && rng.Uniform() < options.repair) {
      Repair(frame, rng);
      return;
    }
    const std::vector<float>* score = nullptr;
    // A decision with an alternative to the plan's node (a few tries; decisions with one
    // choice have none).
    for (int attempt = 0; attempt < 16 && !frame.nodes.empty(); ++attempt) {
      const size_t at = rng.Below(frame.nodes.size());
      sim::Mission state = frame.states[at];
      const sim::NodeSpan nodes = frame.guide->Score(state, &score);
      const int node = Sample(nodes, *score, options.temperature, sample ? -1 : frame.nodes[at], rng);
      if (node < 0) continue;
      state.Step(node);
      Rollout(frame, std::move(state), sample, rng);
      return;
    }
    Rollout(frame, Start(frame), true, rng);  // nothing to branch from: a sample
  }

  /// One child rollout of simulation-guided beam search (frame 0); a new depth when the
  /// last child of one is done.
  void BeamStep() {
    Frame& frame = Ready(0);
    if (beam.empty() && pending.empty()) beam.push_back(Start(frame));
    if (pending.empty()) {
      // Expand every beam state into its beamExpand most probable children.
      const std::vector<float>* score = nullptr;
      for (size_t b = 0; b < beam.size(); ++b) {
        const sim::NodeSpan nodes = frame.guide->Score(beam[b], &score);
        std::vector<int> ranked(nodes.begin(), nodes.end());
        const size_t keep = std::min(ranked.size(), static_cast<size_t>(std::max(1, options.beamExpand)));
        std::partial_sort(ranked.begin(), ranked.begin() + static_cast<std::ptrdiff_t>(keep), ranked.end(),
                          [&](int a, int c) { return (*score)[a] > (*score)[c] || ((*score)[a] == (*score)[c] && a < c); });
        for (size_t i = 0; i < keep; ++i) pending.emplace_back(static_cast<int>(b), ranked[i]);
      }
      std::reverse(pending.begin(), pending.end());  // popped from the back, in order
      children.clear();
    }
    const auto [b, node] = pending.back();
    pending.pop_back();
    sim::Mission child = beam[b];
    child.Step(node);
    const sim::Rng unused(0);
    Rollout(frame, child, false, unused, child);
  }

  /// A beam child's rollout has ended with `outcome`: the child joins its depth; a new
  /// depth once the last child of one is done.
  void BeamDone(sim::Mission child, const sim::Outcome& outcome) {
    if (!child.Done()) children.push_back({std::move(child), outcome});
    if (!pending.empty()) return;
    // The depth is done: keep the beamWidth children with the best rollouts.
    std::stable_sort(children.begin(), children.end(),
                     [](const Child& a, const Child& c) { return BetterOutcome(a.outcome, c.outcome); });
    beam.clear();
    for (size_t i = 0; i < children.size() && i < static_cast<size_t>(std::max(1, options.beamWidth)); ++i) {
      beam.push_back(std::move(children[i].state));
    }
    children.clear();
    if (beam.empty()) beamDone = true;
  }

  bool Spent() const {
    if (options.improve == SearchOptions::Improve::kNone &&
        rollouts >= static_cast<int>(frames.size()) && startsDone >= options.starts) {
      return true;  // nothing more to try
    }
    if (options.budget.kind == SearchBudget::Kind::kRollouts) return rollouts >= options.budget.rollouts;
    return rollouts > 0 && seconds >= options.budget.seconds;
  }

  /// Begins a Step: its stream (the rollouts' count picks it) and, in pieces, the
  /// frames it will Ready.
  void BeginStep(bool pieces) {
    stepRng = sim::Rng::ForStream(seed, static_cast<uint64_t>(rollouts));
    needed = pieces ? FramesNeeded() : std::vector<int>{};
    // A branch replays the best plan in its frame first (a start that turns into a branch,
    // rarely, does it whole).
    const bool branch = rollouts >= static_cast<int>(frames.size()) && startsDone >= options.starts && beamDone;
    replayFirst = pieces && branch ? needed[0] : -1;
    midStep = true;
  }

  /// The frames the Step begun will Ready, as it will draw them: the next greedy
  /// rollout's, frame 0 for a start or the beam, for a branch its first draw (a start
  /// may turn into a branch: both). Preparing one early changes nothing of the search.
  std::vector<int> FramesNeeded() const {
    if (rollouts < static_cast<int>(frames.size())) return {rollouts};
    sim::Rng draw = stepRng;
    const int branch = static_cast<int>(draw.Below(frames.size()));
    if (startsDone < options.starts) return {0, branch};
    if (!beamDone) return {0};
    return {branch};
  }

  /// Search::Step (`whole`) or StepPiece: false once the budget is spent between steps.
  bool Advance(bool whole) {
    if (!midStep && Spent()) return false;
    const double t0 = ThreadSeconds();
    if (!midStep) BeginStep(!whole);
    const bool done = Piece(whole);
    seconds += ThreadSeconds() - t0;
    if (done && best.outcome.tasks > 0 && best.rollout == rollouts) best.seconds = seconds;
    return true;
  }
  /// A piece of the Step under way (`whole`: all the rest of it): a preparation step of
  /// a frame it needs, its setup (up to its rollout), or a decision of its rollout. True
  /// once the Step is done.
  bool Piece(bool whole) {
    for (const int f : needed) {
      Frame& frame = Built(f);
      while (!frame.prepared) {
        frame.prepared = frame.guide->PrepareStep(*frame.problem);
        if (!whole) return false;
      }
    }
    const size_t replay = whole ? std::numeric_limits<size_t>::max() : kReplayDecisions;
    if (replayFirst >= 0 && !ReplayPiece(frames[static_cast<size_t>(replayFirst)], replay)) return false;
    if (!flying) {
      SetUp(stepRng);
      if (!whole) return false;
    }
    if (!Fly(whole)) return false;
    midStep = false;
    return true;
  }

  /// What a Step does up to its rollout, with the Step's stream (its rollout draws on).
  void SetUp(sim::Rng& rng) {
    const int count = static_cast<int>(frames.size());
    if (rollouts < count) {
      Frame& frame = Ready(rollouts);
      Rollout(frame, Start(frame), false, rng);
    } else if (startsDone < options.starts) {
      // The first decision forced to the (startsDone + 2)-th ranked node, if there is one.
      ++startsDone;
      Frame& frame = Ready(0);
      sim::Mission state = Start(frame);
      const std::vector<float>* score = nullptr;
      const sim::NodeSpan nodes = frame.guide->Score(state, &score);
      std::vector<int> ranked(nodes.begin(), nodes.end());
      std::stable_sort(ranked.begin(), ranked.end(), [&](int a, int c) { return (*score)[a] > (*score)[c]; });
      if (static_cast<size_t>(startsDone) < ranked.size()) {
        state.Step(ranked[startsDone]);
        Rollout(frame, std::move(state), false, rng);
      } else {
        startsDone = options.starts;
        Branch(rng);
      }
    } else if (!beamDone) {
      BeamStep();
    } else {
      Branch(rng);
    }
  }
};

namespace {

sim::Mission StartOf(std::shared_ptr<const sim::Problem> problem) {
  if (!problem) throw std::invalid_argument("search: no problem");
  return sim::Mission(std::move(problem));
}

}  // namespace

Search::Search(std::shared_ptr<const sim::Problem> problem, const Guide& guide, SearchOptions options, uint64_t seed)
    : m_impl(std::make_unique<Impl>(StartOf(std::move(problem)), guide, options, seed)) {}
Search::Search(const sim::Mission& root, const Guide& guide, SearchOptions options, uint64_t seed)
    : m_impl(std::make_unique<Impl>(root, guide, options, seed)) {}
Search::~Search() = default;

bool Search::Step() { return m_impl->Advance(true); }
bool Search::StepPiece() { return m_impl->Advance(false); }

bool Search::MidStep() const { return m_impl->midStep; }

void Search::RunUntil(double seconds) {
  while (m_impl->seconds < seconds && Step()) {
  }
}

void Search::Run() {
  while (Step()) {
  }
}

const SearchBest& Search::Best() const { return m_impl->best; }
int Search::Improvements() const { return m_impl->improvements; }
int Search::Rollouts() const { return m_impl->rollouts; }
double Search::Seconds() const { return m_impl->seconds; }
bool Search::Spent() const { return m_impl->Spent(); }

}  // namespace mrta::infer
