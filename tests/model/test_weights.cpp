// The weight-file format: round trip, and a clear WeightError (never a crash) for
// truncated, corrupted, wrong-version and wrong-architecture files. Plus the Eigen
// network's basic contract on weights made here without LibTorch.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "mrta/infer/features.h"
#include "mrta/infer/network.h"
#include "mrta/infer/policy.h"
#include "mrta/eval/evaluate.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/generators.h"
#include "mrta/sim/policy.h"
#include "weights_support.h"

namespace mrta::infer {
namespace {

TEST(Weights, RoundTripThroughAFile) {
  const WeightFile w = RandomWeights(ModelKind::kAm, ContextKind::kPooled);
  ASSERT_EQ(w.Validate(), "");
  const std::string path = ::testing::TempDir() + "/mrta_w.bin";
  w.Write(path);
  const WeightFile back = WeightFile::Read(path);
  EXPECT_EQ(back.config.ToText(), w.config.ToText());
  ASSERT_EQ(back.tensors.size(), w.tensors.size());
  for (const auto& [name, t] : w.tensors) {
    EXPECT_EQ(back.tensors.at(name).shape, t.shape);
    EXPECT_EQ(back.tensors.at(name).data, t.data);
  }
  EXPECT_EQ(back.Serialize(), w.Serialize());
}

TEST(Weights, EveryTruncationAndByteFlipIsACleanError) {
  const std::string good = RandomWeights(ModelKind::kCam, ContextKind::kPaper).Serialize();
  ASSERT_EQ(ErrorOf(good), "");
  for (size_t cut = 0; cut < good.size(); ++cut) {
    const std::string msg = ErrorOf(good.substr(0, cut));
    ASSERT_FALSE(msg.empty()) << "truncated at " << cut << " parsed";
    ASSERT_EQ(msg.rfind("w.bin: ", 0), 0u) << msg;
  }
  sim::Rng rng(5);
  for (int i = 0; i < 3000; ++i) {
    std::string bad = good;
    bad[rng.Below(bad.size())] ^= static_cast<char>(1 + rng.Below(255));
    ASSERT_FALSE(ErrorOf(bad).empty()) << "a flipped byte went unnoticed";
  }
}

TEST(Weights, NamesTheProblem) {
  WeightFile w = RandomWeights(ModelKind::kCam, ContextKind::kPaper);
  std::string bytes = w.Serialize();
  EXPECT_NE(ErrorOf("hello world, not weights").find("not an MRTA weight file"), std::string::npos);
  std::string v2 = bytes;
  v2[8] = 2;  // version field, then fix the checksum
  v2.resize(v2.size() - 4);
  const uint32_t crc = Crc32(v2.data(), v2.size());
  for (int i = 0; i < 4; ++i) v2 += static_cast<char>((crc >> (8 * i)) & 0xFF);
  EXPECT_NE(ErrorOf(v2).find("version 2, this build reads version 1"), std::string::npos);
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x40;
  EXPECT_NE(ErrorOf(flipped).find("corrupted (checksum mismatch)"), std::string::npos);

  WeightFile missing = w;
  missing.tensors.erase("enc.f.weight");
  EXPECT_NE(ErrorOf(missing.Serialize()).find("tensor 'enc.f.weight' of the cam/paper architecture is missing"),
            std::string::npos);
  WeightFile shape = w;
  shape.tensors["dec.ctx.weight"].shape = {16, 5};
  shape.tensors["dec.ctx.weight"].data.resize(80);
  EXPECT_NE(ErrorOf(shape.Serialize()).find("'dec.ctx.weight' has shape [16, 5]"), std::string::npos);
  WeightFile extra = w;
  extra.tensors["enc.layers.0.wq.weight"] = w.tensors.at("enc.f.weight");
  EXPECT_NE(ErrorOf(extra.Serialize()).find("is not part of the cam/paper architecture"), std::string::npos);
  WeightFile nan = w;
  nan.tensors["dec.out.weight"].data[3] = std::nanf("");
  EXPECT_NE(ErrorOf(nan.Serialize()).find("non-finite"), std::string::npos);
  EXPECT_THROW(WeightFile::Read(::testing::TempDir() + "/no-such-file.bin"), WeightError);
}

TEST(Weights, ParameterCountsOfThePapersCam) {
  WeightFile w;  // default config: the paper's CAM, 20 robots
  int64_t encoder = 0;
  for (const TensorSpec& s : ArchitectureTensors(w.config)) {
    int64_t n = 1;
    for (int64_t d : s.shape) n *= d;
    if (s.block == "encoder" && s.name.rfind("enc.depot", 0) != 0) encoder += n;
  }
  EXPECT_EQ(encoder, 17536);  // the paper's "~17,400": 3*128+128 + 3*128+128 + 128*128+128
}

TEST(Network, LogProbsAreADistributionOverFeasibleNodes) {
  for (ModelKind kind : {ModelKind::kCam, ModelKind::kAm}) {
    for (ContextKind context : {ContextKind::kPaper, ContextKind::kPooled}) {
      const Network net(RandomWeights(kind, context));
      const auto problem = SmallProblem(40, 3);
      sim::Mission m(problem);
      Encoding enc;
      net.Encode(*problem, &enc);
      std::vector<float> logp;
      while (!m.Done()) {
        net.LogProbs(m, &enc, &logp);
        double total = 0;
        for (int k = 0; k < problem->NumNodes(); ++k) {
          if (m.IsFeasible(k)) {
            total += std::exp(logp[k]);
          } else {
            ASSERT_TRUE(std::isinf(logp[k]));
          }
        }
        ASSERT_NEAR(total, 1.0, 1e-5);
        m.Step(m.FeasibleNodes()[0]);
      }
    }
  }
}

// Flies `problem` taking the feasible nodes in turn and checks that `a` and `b` give every
// node the same log-probability at every decision (1e-5).
void ExpectSameDecisions(const Network& a, const Network& b, const std::shared_ptr<const sim::Problem>& problem) {
  sim::Mission m(problem);
  Encoding ea, eb;
  a.Encode(*problem, &ea);
  b.Encode(*problem, &eb);
  std::vector<float> la, lb;
  int steps = 0;
  while (!m.Done()) {
    a.LogProbs(m, &ea, &la);
    b.LogProbs(m, &eb, &lb);
    for (int k = 0; k < problem->NumNodes(); ++k) {
      if (std::isfinite(la[k])) ASSERT_NEAR(la[k], lb[k], 1e-5) << "node " << k << " decision " << steps;
      else ASSERT_EQ(la[k], lb[k]);
    }
    m.Step(m.FeasibleNodes()[static_cast<size_t>(steps++) % m.FeasibleNodes().size()]);
  }
  EXPECT_GT(steps, 10);
}

// WidenDynamic keeps every decision; Interpolate is (1 - t) a + t b tensor by tensor and
// refuses other architectures, narrowing and t outside [0, 1].
TEST(Weights, WideningAndInterpolation) {
  const WeightFile rivals = RandomWeights(ModelKind::kCam, ContextKind::kPooled, 16, 2, 3, DynamicKind::kRivals);
  const WeightFile wide = WidenDynamic(rivals, DynamicKind::kLast);
  ASSERT_EQ(wide.Validate(), "");
  EXPECT_EQ(wide.config.dynamic, DynamicKind::kLast);
  EXPECT_EQ(wide.Get("dec.dyn_logit.weight").shape, (std::vector<int64_t>{16, 4}));
  const Network a(rivals), b(wide);
  const auto problem = SmallProblem(30, 3);
  ExpectSameDecisions(a, b, problem);
  Encoding eb;
  std::vector<float> la, lb;
  EXPECT_THROW(WidenDynamic(wide, DynamicKind::kSlack), WeightError);
  // last -> cover: the fifth column (cover fractions) is 0, every decision the same.
  const WeightFile covered = WidenDynamic(wide, DynamicKind::kCover);
  ASSERT_EQ(covered.Validate(), "");
  EXPECT_EQ(covered.Get("dec.dyn_glimpse.weight").shape, (std::vector<int64_t>{16, 5}));
  {
    const Network c(covered);
    sim::Mission mc(problem);
    Encoding ec;
    c.Encode(*problem, &ec);
    b.Encode(*problem, &eb);
    int decisions = 0;
    while (!mc.Done()) {
      b.LogProbs(mc, &eb, &lb);
      c.LogProbs(mc, &ec, &la);
      ASSERT_NE(ec.Cover(), nullptr);
      for (int k = 0; k < problem->NumNodes(); ++k) {
        if (std::isfinite(lb[k])) {
          ASSERT_NEAR(lb[k], la[k], 1e-5) << "node " << k << " decision " << decisions;
        }
      }
      mc.Step(mc.FeasibleNodes()[static_cast<size_t>(decisions++) % mc.FeasibleNodes().size()]);
    }
    EXPECT_EQ(eb.Cover(), nullptr);
  }
  // From no dynamic maps at all: they are created, all zero.
  const WeightFile plain = RandomWeights(ModelKind::kCam, ContextKind::kPooled, 16, 2, 3);
  const WeightFile gained = WidenDynamic(plain, DynamicKind::kRivals);
  ASSERT_EQ(gained.Validate(), "");
  for (float v : gained.Get("dec.dyn_glimpse.weight").data) ASSERT_EQ(v, 0.0f);
  EXPECT_EQ(gained.Get("enc.f.weight").data, plain.Get("enc.f.weight").data);

  const WeightFile other = RandomWeights(ModelKind::kCam, ContextKind::kPooled, 16, 2, 4, DynamicKind::kLast);
  const WeightFile mid = Interpolate(rivals, other, 0.25);
  ASSERT_EQ(mid.config.ToText(), other.config.ToText());
  for (const auto& [name, t] : mid.tensors) {
    const std::vector<float>& x = wide.Get(name).data;
    const std::vector<float>& y = other.Get(name).data;
    for (size_t i = 0; i < t.data.size(); ++i) ASSERT_NEAR(t.data[i], 0.75f * x[i] + 0.25f * y[i], 1e-6) << name;
  }
  EXPECT_EQ(Interpolate(rivals, other, 0.0).Serialize(), wide.Serialize());
  EXPECT_EQ(Interpolate(rivals, other, 1.0).Serialize(), other.Serialize());
  EXPECT_THROW(Interpolate(rivals, other, 1.5), WeightError);
  EXPECT_THROW(Interpolate(rivals, RandomWeights(ModelKind::kCam, ContextKind::kPooled, 32, 2), 0.5), WeightError);
  EXPECT_THROW(Interpolate(rivals, RandomWeights(ModelKind::kAm, ContextKind::kPooled), 0.5), WeightError);
  // `actions` has no tensors: a fine-tuning may change it, and the result takes B's.
  WeightFile timely = other;
  timely.config.actions = ActionKind::kTimely;
  EXPECT_EQ(Interpolate(rivals, timely, 0.5).config.actions, ActionKind::kTimely);
}

// Gaining the hat fleet code adds dec.fleet at zero: every decision as before, with 3 and
// with 12 UAVs (other hats). Interpolate gains it on the side without one, so a fine-tuned
// file with a fleet code can be mixed with its origin; a code is never lost, and a paper
// context cannot have one.
TEST(Weights, GainingTheFleetCodeKeepsEveryDecisionAndMixes) {
  const WeightFile plain = RandomWeights(ModelKind::kCam, ContextKind::kPooled, 16, 2, 5, DynamicKind::kLast);
  const WeightFile hat = WidenDynamic(plain, DynamicKind::kCover, FleetCode::kHat);
  ASSERT_EQ(hat.Validate(), "");
  EXPECT_EQ(hat.config.fleet, FleetCode::kHat);
  EXPECT_EQ(hat.config.dynamic, DynamicKind::kCover);
  for (float v : hat.Get("dec.fleet.weight").data) ASSERT_EQ(v, 0.0f);
  EXPECT_EQ(hat.Get("enc.f.weight").data, plain.Get("enc.f.weight").data);
  const Network a(plain), b(hat);
  for (int robots : {3, 12}) {
    SCOPED_TRACE(std::to_string(robots) + " UAVs");
    ExpectSameDecisions(a, b, SmallProblem(40, robots));
  }
  // The fine-tuned side has the code and its map learned; the mix holds t of it.
  const WeightFile tuned = RandomWeights(ModelKind::kCam, ContextKind::kPooled, 16, 2, 6, DynamicKind::kCover, FleetCode::kHat);
  for (const WeightFile* first : {&plain, &tuned}) {
    const WeightFile* second = first == &plain ? &tuned : &plain;
    const double t = first == &plain ? 0.25 : 0.75;
    const WeightFile mid = Interpolate(*first, *second, t);
    ASSERT_EQ(mid.Validate(), "");
    EXPECT_EQ(mid.config.fleet, FleetCode::kHat);
    const std::vector<float>& f = mid.Get("dec.fleet.weight").data;
    const std::vector<float>& y = tuned.Get("dec.fleet.weight").data;
    for (size_t i = 0; i < f.size(); ++i) ASSERT_NEAR(f[i], 0.25f * y[i], 1e-6);
  }
  EXPECT_THROW(WidenDynamic(hat, DynamicKind::kCover, FleetCode::kNone), WeightError);
  EXPECT_EQ(WidenDynamic(hat, DynamicKind::kCover).config.fleet, FleetCode::kHat);  // kept
  EXPECT_THROW(WidenDynamic(RandomWeights(ModelKind::kCam, ContextKind::kPaper), DynamicKind::kNone, FleetCode::kHat),
               WeightError);
}

TEST(Config, ActionsRoundTripAndDefaultToRules) {
  ModelConfig c;
  EXPECT_EQ(c.ToText().find("actions"), std::string::npos);  // rules: files stay as they were
  c.actions = ActionKind::kTimely;
  ModelConfig back;
  ASSERT_EQ(back.FromText(c.ToText()), "");
  EXPECT_EQ(back.actions, ActionKind::kTimely);
  ModelConfig old;
  ASSERT_EQ(old.FromText(ModelConfig().ToText()), "");
  EXPECT_EQ(old.actions, ActionKind::kRules);
  EXPECT_EQ(ModelConfig().FromText(ModelConfig().ToText() + "actions=soon\n"), "config actions=soon is not rules or timely");

  WeightFile w = RandomWeights(ModelKind::kCam, ContextKind::kPooled);
  w.config.actions = ActionKind::kTimely;
  const std::string path = ::testing::TempDir() + "/mrta_timely.bin";
  w.Write(path);
  EXPECT_EQ(WeightFile::Read(path).config.actions, ActionKind::kTimely);
}

// A mission of few UAVs on many tasks, flown by always taking the highest-numbered
// feasible node (so that robots often stand where some active tasks are out of reach in time).
TEST(Actions, TimelyKeepsTheTasksReachedBeforeTheirDeadlineAndTheDepot) {
  const auto problem = SmallProblem(80, 2);
  sim::Mission m(problem);
  ActionSet rules, timely;
  int lateDropped = 0, fallbacks = 0;
  while (!m.Done()) {
    rules.Compute(m, ActionKind::kRules);
    timely.Compute(m, ActionKind::kTimely);
    ASSERT_EQ(rules.Mask(), m.Mask());
    ASSERT_EQ(rules.size(), m.FeasibleNodes().size());
    bool anyTimely = false;
    for (int k = 1; k < problem->NumNodes(); ++k) anyTimely |= sim::ReachableInTime(m, k);
    if (!anyTimely && !m.IsFeasible(0)) {
      ++fallbacks;  // at the depot with only late tasks: the rules' set
      ASSERT_EQ(timely.size(), m.FeasibleNodes().size());
    } else {
      size_t count = 0;
      for (int k = 0; k < problem->NumNodes(); ++k) {
        const bool want = k == 0 ? m.IsFeasible(0) : sim::ReachableInTime(m, k);
        ASSERT_EQ(timely.Mask()[k] != 0, want) << "node " << k;
        count += want;
        lateDropped += m.IsFeasible(k) && !want;
      }
      ASSERT_EQ(timely.size(), count);
      for (size_t i = 1; i < timely.size(); ++i) ASSERT_LT(timely.Nodes()[i - 1], timely.Nodes()[i]);
    }
    const sim::NodeSpan f = m.FeasibleNodes();
    m.Step(f[f.size() - 1]);
  }
  EXPECT_GT(lateDropped, 0);  // the mission did put late tasks in reach
  (void)fallbacks;
}

TEST(Actions, ATimelyPolicyNeverFliesLateWhenItHasAChoice) {
  WeightFile w = RandomWeights(ModelKind::kCam, ContextKind::kPooled);
  w.config.actions = ActionKind::kTimely;
  const Network net(w);
  const Network rulesNet(RandomWeights(ModelKind::kCam, ContextKind::kPooled));
  for (const Network* n : {&net, &rulesNet}) {
    const auto problem = SmallProblem(80, 2);
    sim::Mission m(problem);
    Encoding enc;
    n->Encode(*problem, &enc);
    std::vector<float> logp;
    int late = 0;
    while (!m.Done()) {
      n->LogProbs(m, &enc, &logp);
      const ActionSet& a = enc.Actions();
      double total = 0;
      for (int k = 0; k < problem->NumNodes(); ++k) {
        if (a.Mask()[k]) {
          ASSERT_TRUE(m.IsFeasible(k));
          total += std::exp(logp[k]);
        } else {
          ASSERT_TRUE(std::isinf(logp[k]));
        }
      }
      ASSERT_NEAR(total, 1.0, 1e-5);
      int best = a.Nodes()[0];
      for (int k : a.Nodes()) best = logp[k] > logp[best] ? k : best;
      const bool choice = m.IsFeasible(0) || a.size() < m.FeasibleNodes().size();
      if (best > 0 && !sim::ReachableInTime(m, best) && choice) ++late;
      m.Step(best);
    }
    if (n == &net) { EXPECT_EQ(late, 0); }
  }
}

TEST(Features, DecisionFeaturesByHand) {
  // Depot (0, 0) in a 2 x 2 km area (s = 2 km, tau = 10 * 2 / 10 = 2 h); range 8, payload 4.
  sim::Scenario s;
  s.widthKm = s.heightKm = 2.0;
  s.depotX = s.depotY = 0.0;
  s.fleet = sim::Fleet{3, 8.0, 4, 10.0};
  s.tasks = {{1.0, 0.0, 1.0}, {0.0, 2.0, 1.5}, {2.0, 2.0, 1.8}};
  const auto problem = std::make_shared<const sim::Problem>(s, sim::RuleSet::kPaper);
  const std::vector<float> nodes = NodeFeatures(*problem);
  EXPECT_FLOAT_EQ(nodes[3 + 0], 0.5f);   // task 1 x / s
  EXPECT_FLOAT_EQ(nodes[3 + 2], 0.5f);   // deadline 1 h / tau
  EXPECT_FLOAT_EQ(nodes[6 + 1], 1.0f);
  sim::Mission m(problem);
  m.Step(1);  // robot 0 -> task 1 (1 km, arrives 0.1 h)
  m.Step(2);  // robot 1 -> task 2 (2 km, arrives 0.2 h)
  ASSERT_EQ(m.Robot(), 2);
  ModelConfig paper;
  paper.robots = 3;
  DecisionFeatures f;
  ComputeDecisionFeatures(m, paper, &f);
  EXPECT_EQ(f.current, 0);
  EXPECT_FLOAT_EQ(f.own[0], 0.0f);  // t = 0: robot 2 decides at the start
  EXPECT_FLOAT_EQ(f.own[1], 1.0f);
  EXPECT_FLOAT_EQ(f.own[2], 1.0f);
  ASSERT_EQ(f.robots.size(), 12u);  // (x, y, range, payload) per robot, index order
  EXPECT_FLOAT_EQ(f.robots[0], 0.5f);             // robot 0's destination x / s
  EXPECT_FLOAT_EQ(f.robots[2], 7.0f / 8.0f);       // range after its leg
  EXPECT_FLOAT_EQ(f.robots[3], 3.0f / 4.0f);       // one kit used (arrives in time)
  EXPECT_FLOAT_EQ(f.robots[4 + 1], 1.0f);          // robot 1's destination y / s
  m.Step(3);  // robot 2 -> task 3; robot 0 decides next at 0.1 h
  ModelConfig pooled;
  pooled.context = ContextKind::kPooled;
  pooled.robots = 0;
  ComputeDecisionFeatures(m, pooled, &f);
  ASSERT_EQ(m.Robot(), 0);
  EXPECT_EQ(f.current, 1);
  EXPECT_NEAR(f.own[0], 0.1f / 2.0f, 1e-7);        // now / tau
  ASSERT_EQ(f.others.size(), 2u * kOtherFeatures);  // robots 1 and 2, index order
  EXPECT_FLOAT_EQ(f.others[1], 1.0f);               // robot 1 -> (0, 2): y / s
  EXPECT_NEAR(f.others[4], (0.2f - 0.1f) / 2.0f, 1e-7);  // its arrival - now, / tau
  EXPECT_FLOAT_EQ(f.robots[0], 2.0f / 20.0f);       // two others / 20
}

TEST(Features, RivalFlagsByHand) {
  // Depot (0, 0), 2 x 2 km, 10 km/h. Robots 0, 1, 2 fly to A, B, C; robot 0 then decides
  // at A at 0.1 h while robot 1 arrives at B at 0.18 h and robot 2 at C at 0.172 h.
  sim::Scenario s;
  s.widthKm = s.heightKm = 2.0;
  s.depotX = s.depotY = 0.0;
  s.fleet = sim::Fleet{3, 8.0, 4, 10.0};
  s.tasks = {{1.0, 0.0, 1.0}, {0.0, 1.8, 1.5}, {1.4, 1.0, 1.8},
             {0.0, 1.9, 1.0},     // D: robot 1 gets there at 0.19 h, robot 0 at 0.31 h, robot 2 at 0.34 h
             {1.1, 0.1, 1.0},     // E: robot 0 is nearest
             {0.0, 1.9, 0.185}};  // F: as D, but robot 1 would be late too
  // Flags for the mission's feasible nodes, or (`every`) for every node: the robots flying
  // to B and C are then rivals for them.
  auto flags = [](const sim::Scenario& scenario, bool every) {
    const auto problem = std::make_shared<const sim::Problem>(scenario, sim::RuleSet::kPaper);
    sim::Mission m(problem);
    m.Step(1), m.Step(2), m.Step(3);
    EXPECT_EQ(m.Robot(), 0);
    EXPECT_NEAR(m.NowH(), 0.1, 1e-9);
    std::vector<float> out(problem->NumNodes(), -1.0f);
    const std::vector<uint8_t> all(problem->NumNodes(), 1);
    RivalFeatures(m, every ? all.data() : m.Mask(), out.data());
    return out;
  };
  using Flags = std::vector<float>;
  EXPECT_EQ(flags(s, false), (Flags{0, 0, 0, 0, 1, 0, 0}));  // feasible: depot, D, E, F
  EXPECT_EQ(flags(s, true), (Flags{0, 0, 1, 1, 1, 0, 0}));
  sim::Scenario oneKit = s;  // robots 1 and 2 have no kit left after B and C: no rivals
  oneKit.fleet.capacity = 1;
  EXPECT_EQ(flags(oneKit, true), (Flags{0, 0, 0, 0, 0, 0, 0}));
  sim::Scenario shortRange = s;  // range 3.7: robot 1 (1.9 left) cannot serve D and fly home
  shortRange.fleet.rangeKm = 3.7;
  EXPECT_EQ(flags(shortRange, true), (Flags{0, 0, 1, 1, 0, 0, 0}));
  // Unmasked nodes are 0.
  const auto problem = std::make_shared<const sim::Problem>(s, sim::RuleSet::kPaper);
  sim::Mission m(problem);
  m.Step(1), m.Step(2), m.Step(3);
  std::vector<float> out(problem->NumNodes(), -1.0f);
  const std::vector<uint8_t> none(problem->NumNodes(), 0);
  RivalFeatures(m, none.data(), out.data());
  EXPECT_EQ(out, Flags(problem->NumNodes(), 0.0f));
}

TEST(Features, LastChanceFlagsByHand) {
  // Depot (0, 0), 2 x 2 km, 10 km/h, two UAVs. Robot 0 flies to A, robot 1 to B; robot 0
  // then decides at A at 0.05 h (range 1.4 left) while robot 1 arrives at B at 0.09 h (range - 0.9 left).
  sim::Scenario s;
  s.widthKm = s.heightKm = 2.0;
  s.depotX = s.depotY = 0.0;
  s.fleet = sim::Fleet{2, 1.9, 4, 10.0};
  s.tasks = {{0.5, 0.0, 1.0}, {0.0, 0.9, 1.0},
             {0.6, 0.0, 0.07},   // G: robot 0 there at 0.06 h; robot 1 at 0.24 h at the earliest
             {0.4, 0.3, 0.2}};   // H: robot 0 at 0.082 h; robot 1 only through the depot, at 0.23 h
  auto flags = [](const sim::Scenario& scenario, bool none = false) {
    const auto problem = std::make_shared<const sim::Problem>(scenario, sim::RuleSet::kPaper);
    sim::Mission m(problem);
    m.Step(1), m.Step(2);
    EXPECT_EQ(m.Robot(), 0);
    EXPECT_NEAR(m.NowH(), 0.05, 1e-9);
    std::vector<float> out(problem->NumNodes(), -1.0f);
    const std::vector<uint8_t> zero(problem->NumNodes(), 0);
    LastChanceFeatures(m, none ? zero.data() : m.Mask(), out.data());
    return out;
  };
  using Flags = std::vector<float>;
  EXPECT_EQ(flags(s), (Flags{0, 0, 0, 1, 1}));
  sim::Scenario later = s;  // H due at 0.25 h: robot 1 makes it through the depot (refilled)
  later.tasks[3].deadlineH = 0.25;
  EXPECT_EQ(flags(later), (Flags{0, 0, 0, 1, 0}));
  sim::Scenario longRange = s;  // range 3: robot 1 flies straight from B to H, there at 0.162 h
  longRange.fleet.rangeKm = 3.0;
  EXPECT_EQ(flags(longRange), (Flags{0, 0, 0, 1, 0}));
  sim::Scenario tooLate = s;  // G due at 0.055 h: robot 0 itself is late, so not its chance
  tooLate.tasks[2].deadlineH = 0.055;
  EXPECT_EQ(flags(tooLate), (Flags{0, 0, 0, 0, 1}));
  EXPECT_EQ(flags(s, true), Flags(5, 0.0f));  // unmasked nodes are 0
}

// The cover fraction 1 / (1 + other robots in time), by hand on the last-chance
// scenarios (last chance: 1; one other robot in time: 1/2), and at a first take-off,
// where every robot stands at the depot: 1 / R for each task the deciding robot reaches in time.
TEST(Features, CoverFractionsByHand) {
  sim::Scenario s;
  s.widthKm = s.heightKm = 2.0;
  s.depotX = s.depotY = 0.0;
  s.fleet = sim::Fleet{2, 1.9, 4, 10.0};
  s.tasks = {{0.5, 0.0, 1.0}, {0.0, 0.9, 1.0}, {0.6, 0.0, 0.07}, {0.4, 0.3, 0.2}};  // as LastChanceFlagsByHand
  auto cover = [](const sim::Scenario& scenario) {
    const auto problem = std::make_shared<const sim::Problem>(scenario, sim::RuleSet::kPaper);
    sim::Mission m(problem);
    m.Step(1), m.Step(2);
    std::vector<float> out(problem->NumNodes(), -1.0f);
    CoverFeatures(m, m.Mask(), out.data());
    return out;
  };
  using Fractions = std::vector<float>;
  EXPECT_EQ(cover(s), (Fractions{0, 0, 0, 1, 1}));
  sim::Scenario later = s;  // H: robot 1 makes it through the depot
  later.tasks[3].deadlineH = 0.25;
  EXPECT_EQ(cover(later), (Fractions{0, 0, 0, 1, 0.5f}));
  sim::Scenario tooLate = s;  // G: robot 0 itself is late
  tooLate.tasks[2].deadlineH = 0.055;
  EXPECT_EQ(cover(tooLate), (Fractions{0, 0, 0, 0, 1}));
  EXPECT_EQ(CoverCode(0.0f), 0);
  for (int c = 0; c < 300; ++c) {
    ASSERT_EQ(CoverCode(CoverFraction(std::min(c, 254))), std::min(c, 254) + 1);
    ASSERT_EQ(1.0f / static_cast<float>(CoverCode(CoverFraction(std::min(c, 254)))), CoverFraction(std::min(c, 254)));
  }

  for (int robots : {1, 5, 10}) {
    const auto problem = SmallProblem(40, robots);
    sim::Mission m(problem);
    std::vector<float> out(problem->NumNodes(), -1.0f), last(problem->NumNodes());
    CoverFeatures(m, m.Mask(), out.data());
    LastChanceFeatures(m, m.Mask(), last.data());
    int inTime = 0;
    for (int j = 1; j < problem->NumNodes(); ++j) {
      const bool reachable = m.Mask()[j] && sim::ReachableInTime(m, j);
      inTime += reachable;
      ASSERT_EQ(out[j], reachable ? 1.0f / robots : 0.0f) << robots << " robots, task " << j;
      ASSERT_EQ(last[j] == 1.0f, out[j] == 1.0f) << robots << " robots, task " << j;
    }
    EXPECT_GT(inTime, 0);
    EXPECT_EQ(out[0], 0.0f);
  }
}

// The hat fleet code: piecewise-linear weights of the anchors 5, 10, ..., 30 robots,
// clamped outside, summing to 1; and it moves the query (a fleet-size behaviour).
TEST(Features, FleetHatsByHand) {
  using Hats = std::vector<float>;
  auto hats = [](int robots) {
    Hats h(kFleetCodes, -1.0f);
    FleetHats(robots, h.data());
    return h;
  };
  EXPECT_EQ(hats(10), (Hats{0, 1, 0, 0, 0, 0}));
  EXPECT_EQ(hats(3), (Hats{1, 0, 0, 0, 0, 0}));
  EXPECT_EQ(hats(40), (Hats{0, 0, 0, 0, 0, 1}));
  const Hats h12 = hats(12);
  EXPECT_NEAR(h12[1], 0.6f, 1e-6);
  EXPECT_NEAR(h12[2], 0.4f, 1e-6);
  for (int r = 1; r <= 40; ++r) {
    const Hats h = hats(r);
    float sum = 0.0f;
    for (float x : h) {
      EXPECT_GE(x, 0.0f);
      sum += x;
    }
    EXPECT_NEAR(sum, 1.0f, 1e-6) << r;
  }
  ModelConfig c;
  c.context = ContextKind::kPaper;
  c.fleet = FleetCode::kHat;
  EXPECT_NE(c.Check(), "");  // pooled only
  c.context = ContextKind::kPooled;
  c.robots = 0;
  EXPECT_EQ(c.Check(), "");
  ModelConfig back;
  EXPECT_EQ(back.FromText(c.ToText()), "");
  EXPECT_EQ(back.fleet, FleetCode::kHat);
  EXPECT_NE(back.FromText("model=cam\ncontext=pooled\nembed=16\nheads=2\nneighbours=3\nlayers=1\nfeed_forward=8\nrobots=0\n"
                          "tanh_clip=10\nfleet=bands\n").find("fleet=bands is not none or hat"),
            std::string::npos);
}

TEST(Network, PaperContextRefusesAnotherFleetSize) {
  const Network net(RandomWeights(ModelKind::kCam, ContextKind::kPaper));  // 3 robots
  const auto problem = SmallProblem(10, 4);
  sim::Mission m(problem);
  Encoding enc;
  net.Encode(*problem, &enc);
  std::vector<float> logp;
  EXPECT_THROW(net.LogProbs(m, &enc, &logp), std::invalid_argument);
  // Best-of-K reports the same error from its worker threads instead of terminating.
  auto best = MakeNetworkPolicy(std::make_shared<const Network>(RandomWeights(ModelKind::kCam, ContextKind::kPaper)),
                                DecodeOptions{DecodeOptions::Mode::kBestOf, 1.0, 4, 2, {}}, "best");
  sim::Rng rng(1);
  EXPECT_THROW(best->Begin(m, rng), std::invalid_argument);
  // An encoding of another problem is refused, not read out of bounds.
  Encoding other;
  net.Encode(*SmallProblem(5, 4), &other);
  EXPECT_THROW(net.LogProbs(m, &other, &logp), std::logic_error);
}

TEST(Policy, SpecsDecodingModesAndErrors) {
  const std::string path = ::testing::TempDir() + "/mrta_pooled.bin";
  RandomWeights(ModelKind::kCam, ContextKind::kPooled).Write(path);
  EXPECT_EQ(MakeNetworkPolicyFromSpec("edf"), nullptr);
  EXPECT_THROW(MakeNetworkPolicyFromSpec("am:" + path), WeightError);  // a CAM file
  EXPECT_THROW(MakeNetworkPolicyFromSpec("cam:" + path + ",fast"), std::invalid_argument);
  EXPECT_THROW(MakeNetworkPolicyFromSpec("cam:" + path + ",t=0"), std::invalid_argument);
  EXPECT_THROW(MakeNetworkPolicyFromSpec("cam:/no/such.bin"), WeightError);
  EXPECT_THROW(MakeNetworkPolicyFromSpec("cam:" + path + ",actions=soon"), std::invalid_argument);

  sim::GeneratorSpec spec;
  spec.tasks = 50;
  spec.count = 6;
  spec.fleet.robots = 4;
  std::vector<std::shared_ptr<const sim::Problem>> problems;
  for (const sim::Scenario& s : sim::Generate(spec)) problems.push_back(std::make_shared<const sim::Problem>(s, sim::RuleSet::kPaper));
  auto greedy = MakeNetworkPolicyFromSpec("cam:" + path);
  auto sample = MakeNetworkPolicyFromSpec("cam:" + path + ",sample,t=1.5");
  auto best = MakeNetworkPolicyFromSpec("cam:" + path + ",best=8,threads=2");
  auto bestOne = MakeNetworkPolicyFromSpec("cam:" + path + ",best=8,threads=1");
  EXPECT_THROW(MakeNetworkPolicyFromSpec("cam:" + path + ",threads=1e20"), std::invalid_argument);
  const auto g1 = eval::EvaluatePolicy(problems, *greedy, 1, 1), g2 = eval::EvaluatePolicy(problems, *greedy, 2, 2);
  const auto s1 = eval::EvaluatePolicy(problems, *sample, 1, 1), s2 = eval::EvaluatePolicy(problems, *sample, 1, 2);
  const auto b1 = eval::EvaluatePolicy(problems, *best, 1, 1), b2 = eval::EvaluatePolicy(problems, *best, 1, 2);
  const auto bo = eval::EvaluatePolicy(problems, *bestOne, 1, 1);
  // The actions override changes what the same weights fly: no late visits with timely.
  auto timely = MakeNetworkPolicyFromSpec("cam:" + path + ",actions=timely");
  spec.tasks = 80;
  spec.fleet.robots = 2;
  const auto hard = std::make_shared<const sim::Problem>(sim::Generate(spec)[0], sim::RuleSet::kPaper);
  auto lateVisits = [&](sim::Policy& policy) {
    sim::Mission m(hard);
    sim::Rng rng(1);
    sim::FlyMission(m, policy, rng);
    int late = 0;
    for (const sim::Decision& d : m.Decisions()) late += d.node > 0 && d.arrivalH >= hard->DeadlineH(d.node);
    return late;
  };
  EXPECT_GT(lateVisits(*greedy), lateVisits(*timely));
  for (size_t i = 0; i < problems.size(); ++i) {
    EXPECT_EQ(g1[i].outcome.distanceKm, g2[i].outcome.distanceKm);  // greedy ignores the seed
    EXPECT_EQ(s1[i].outcome.distanceKm, s2[i].outcome.distanceKm);  // sampling is reproducible
    EXPECT_EQ(b1[i].outcome.distanceKm, b2[i].outcome.distanceKm);
    EXPECT_EQ(b1[i].outcome.distanceKm, bo[i].outcome.distanceKm);  // whatever the policy's own threads
  }
  double sampleMean = 0, bestMean = 0;
  for (size_t i = 0; i < problems.size(); ++i) sampleMean += s1[i].outcome.cost, bestMean += b1[i].outcome.cost;
  EXPECT_LT(bestMean, sampleMean);  // the best of 8 beats one sample on average
}

}  // namespace
}  // namespace mrta::infer
