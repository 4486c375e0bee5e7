// The studio's model, without a window: the edited document (refusal, undo, redo,
// saving), mission plans and the UAV states drawn from them, the planner thread, the
// training metrics history and the settings file.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "document.h"
#include "mrta/io/scenario_io.h"
#include "mrta/eval/evaluate.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/files.h"
#include "mrta/sim/generators.h"
#include "improver.h"
#include "planner.h"
#include "settings.h"
#include "studio_model.h"
#include "panels/training.h"
#include "mrta/train/config.h"

namespace mrta::studio {
namespace {

namespace fs = std::filesystem;

sim::Scenario Paper(int tasks, int robots, uint64_t seed) {
  sim::GeneratorSpec spec;
  spec.tasks = tasks;
  spec.fleet.robots = robots;
  spec.count = 1;
  spec.seed = seed;
  return sim::GeneratePaper(spec)[0];
}

std::string TempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("mrta-test-studio-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

TEST(Document, RefusesInvalidEditsAndNamesTheField) {
  Document doc;
  doc.Load({Paper(10, 3, 1)}, 0, "");
  const uint64_t rev = doc.revision();
  sim::Scenario s = doc.scenario();
  s.tasks[3].deadlineH = -0.5;
  const std::string problem = doc.Apply(s, "deadline");
  EXPECT_NE(problem.find("tasks[3].deadline"), std::string::npos) << problem;
  EXPECT_EQ(doc.revision(), rev);
  EXPECT_FALSE(doc.CanUndo());
  s = doc.scenario();
  s.tasks[0].x = 1.5;  // outside the 1 km area
  EXPECT_NE(doc.Apply(s, "move").find("tasks[0]"), std::string::npos);
  s = doc.scenario();
  s.tasks.clear();
  EXPECT_FALSE(doc.Apply(s, "delete all").empty());
  EXPECT_EQ(doc.scenario().NumTasks(), 10);
}

TEST(Document, UndoRedoAndDragsMergeIntoOneStep) {
  Document doc;
  const sim::Scenario original = Paper(10, 3, 2);
  doc.Load({original}, 0, "");
  sim::Scenario s = doc.scenario();
  s.tasks.push_back({0.5, 0.5, 0.4});
  ASSERT_EQ(doc.Apply(s, "add"), "");
  for (int i = 0; i < 5; ++i) {
    s = doc.scenario();
    s.tasks[0].x += 0.01;
    ASSERT_EQ(doc.Apply(s, "move", "drag"), "");
  }
  doc.EndMerge();
  EXPECT_EQ(doc.UndoLabel(), "move");
  const double moved = doc.scenario().tasks[0].x;
  EXPECT_NEAR(moved, original.tasks[0].x + 0.05, 1e-12);
  doc.Undo();  // the whole drag at once
  EXPECT_EQ(doc.scenario().tasks[0].x, original.tasks[0].x);
  EXPECT_EQ(doc.scenario().NumTasks(), 11);
  doc.Undo();
  EXPECT_EQ(doc.scenario().NumTasks(), 10);
  EXPECT_FALSE(doc.CanUndo());
  doc.Redo();
  doc.Redo();
  EXPECT_EQ(doc.scenario().tasks[0].x, moved);
  EXPECT_FALSE(doc.CanRedo());
  // A new edit clears the redo stack.
  doc.Undo();
  s = doc.scenario();
  s.depotX = 0.1;
  ASSERT_EQ(doc.Apply(s, "depot"), "");
  EXPECT_FALSE(doc.CanRedo());
}

TEST(Document, SavesJsonAndDatasetsAndKeepsEditsAcrossScenarios) {
  const std::string dir = TempDir("doc");
  Document doc;
  doc.Load({Paper(5, 2, 1), Paper(6, 2, 2), Paper(7, 2, 3)}, 1, "");
  sim::Scenario s = doc.scenario();
  s.tasks[0].deadlineH = 0.77;
  ASSERT_EQ(doc.Apply(s, "deadline"), "");
  EXPECT_TRUE(doc.dirty());
  doc.SelectScenario(2);
  EXPECT_EQ(doc.scenario().NumTasks(), 7);
  doc.Save(dir + "/set.jsonl");
  EXPECT_FALSE(doc.dirty());
  const io::ScenarioFile file = io::LoadScenarios(dir + "/set.jsonl");
  ASSERT_EQ(file.scenarios.size(), 3u);
  EXPECT_EQ(file.scenarios[1].tasks[0].deadlineH, 0.77);  // the edit of scenario 1 was kept
  // A .json file holds one scenario: saving three there is refused, not truncated.
  EXPECT_THROW(doc.Save(dir + "/three.json"), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir + "/three.json"));
  Document single;
  single.Load({Paper(7, 2, 3)}, 0, "");
  single.Save(dir + "/one.json");
  const io::ScenarioFile one = io::LoadScenarios(dir + "/one.json");
  ASSERT_EQ(one.scenarios.size(), 1u);
  EXPECT_EQ(one.scenarios[0].NumTasks(), 7);
  EXPECT_THROW(doc.Save(dir + "/no/such/dir/x.json"), std::exception);
  fs::remove_all(dir);
}

TEST(Plan, AgreesWithTheSimulatorAndTheTimeline) {
  const sim::Scenario sc = Paper(60, 5, 3);
  PolicyChoice choice;
  choice.spec = "edf";
  const auto plan = FlyPlan(sc, sim::RuleSet::kPaper, choice, 1);
  ASSERT_TRUE(plan->error.empty()) << plan->error;
  auto problem = std::make_shared<const sim::Problem>(sc, sim::RuleSet::kPaper);
  const auto edf = sim::MakeClassicalPolicy("edf");
  const auto records = eval::EvaluatePolicy({problem}, *edf, 1, 1, eval::DecisionRecord::kDrop);
  EXPECT_EQ(plan->outcome.completed, records[0].outcome.completed);
  EXPECT_DOUBLE_EQ(plan->outcome.cost, records[0].outcome.cost);

  // At t = 0 every UAV is at the depot with a full range and payload.
  for (int r = 0; r < 5; ++r) {
    const UavState u = UavStateAt(*plan, r, 0.0);
    EXPECT_DOUBLE_EQ(u.x, sc.depotX);
    EXPECT_DOUBLE_EQ(u.rangeLeftKm, sc.fleet.rangeKm);
    EXPECT_EQ(u.payloadLeft, sc.fleet.capacity);
  }
  // At the end the distances add up to the outcome's and the counts match.
  const double end = plan->timeline->EndH() + 1;
  double distance = 0;
  int delivered = 0;
  for (int r = 0; r < 5; ++r) {
    const UavState u = UavStateAt(*plan, r, end);
    distance += u.distanceKm;
    delivered += u.delivered;
    EXPECT_FALSE(u.flying);
    EXPECT_NEAR(u.x, sc.depotX, 1e-12);  // paper rules: everyone flies home
  }
  EXPECT_NEAR(distance, plan->outcome.distanceKm, 1e-9);
  EXPECT_EQ(delivered, plan->outcome.completed);
  const MissionStateAt m = MissionAt(*plan, end);
  EXPECT_EQ(m.completed, plan->outcome.completed);
  EXPECT_EQ(m.completed + m.missed, 60);
  EXPECT_EQ(static_cast<int>(MissedTasks(*plan).size()), 60 - plan->outcome.completed);
  // Range never goes below zero and payload never below zero at any time.
  for (double t = 0; t < end; t += 0.01) {
    for (int r = 0; r < 5; ++r) {
      const UavState u = UavStateAt(*plan, r, t);
      EXPECT_GE(u.rangeLeftKm, 0.0);
      EXPECT_GE(u.payloadLeft, 0);
      EXPECT_LE(u.rangeLeftKm, sc.fleet.rangeKm + 1e-12);
    }
  }
}

TEST(Plan, ABadPolicyGivesAMessageNotACrash) {
  PolicyChoice choice;
  choice.spec = "no-such-policy";
  const auto plan = FlyPlan(Paper(10, 2, 1), sim::RuleSet::kPaper, choice, 1);
  EXPECT_NE(plan->error.find("no-such-policy"), std::string::npos);
  choice.spec = "cam:/nonexistent/weights.bin";
  const auto plan2 = FlyPlan(Paper(10, 2, 1), sim::RuleSet::kPaper, choice, 1);
  EXPECT_NE(plan2->error.find("/nonexistent/weights.bin"), std::string::npos) << plan2->error;
}

TEST(Flight, InTinySlicesFliesWhatTheInferPoliciesFly) {
  // The web page flies missions a slice at a time; best-of-K flies its samples itself.
  // Whatever the slicing, the mission is the one infer's policies fly in one go.
  const std::string weights = std::string(MRTA_SOURCE_DIR) + "/assets/policies/cam-pooled.bin";
  ASSERT_TRUE(fs::exists(weights)) << weights;
  const sim::Scenario sc = Paper(40, 4, 11);
  auto problem = std::make_shared<const sim::Problem>(sc, sim::RuleSet::kPaper);
  for (const std::string& spec : std::vector<std::string>{"slack", "cam:" + weights, "cam:" + weights + ",best=6"}) {
    PolicyChoice choice;
    choice.spec = spec;
    Flight flight(sc, sim::RuleSet::kPaper, choice, 1);
    int slices = 1;
    while (!flight.Advance(1e-6)) ++slices;  // at least one decision per slice
    const auto plan = flight.Result();
    ASSERT_TRUE(plan && plan->error.empty()) << spec << ": " << (plan ? plan->error : "");
    EXPECT_GT(slices, 40) << spec;
    std::unique_ptr<sim::Policy> policy = MakePolicy(choice);
    sim::Mission mission(problem);
    sim::Rng rng = sim::Rng::ForStream(1, 0);
    const sim::Outcome expected = sim::FlyMission(mission, *policy, rng);
    EXPECT_EQ(plan->outcome.completed, expected.completed) << spec;
    EXPECT_EQ(plan->outcome.cost, expected.cost) << spec;
    const auto& got = plan->timeline->Decisions();
    ASSERT_EQ(got.size(), mission.Decisions().size()) << spec;
    for (size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].robot, mission.Decisions()[i].robot) << spec << " decision " << i;
      EXPECT_EQ(got[i].node, mission.Decisions()[i].node) << spec << " decision " << i;
    }
  }
}

TEST(Planner, PublishesTheNewestRequest) {
  Planner planner;
  PolicyChoice choice;
  choice.spec = "slack";
  uint64_t last = 0;
  for (int i = 0; i < 5; ++i) last = planner.Request(Paper(80, 4, i + 1), sim::RuleSet::kPaper, choice);
  const auto t0 = std::chrono::steady_clock::now();
  while ((!planner.Latest() || planner.Latest()->request != last) &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(planner.Latest());
  EXPECT_EQ(planner.Latest()->request, last);
  EXPECT_EQ(planner.Latest()->problem->scenario().name, Paper(80, 4, 5).name);
  EXPECT_FALSE(planner.Busy());
}

TEST(TrainingHistory, ReadsTheTrainersMetricLines) {
  TrainingHistory h;
  EXPECT_TRUE(h.Add(R"({"type":"step","epoch":0,"step":0,"cost":0.5,"baseline_cost":0.6,"loss":1,"grad_norm":2,)"
                    R"("grad_norm_clipped":1,"lr":0.0001,"entropy":3,"instances_per_s":40})"));
  EXPECT_TRUE(h.Add(R"({"type":"step","epoch":0,"step":1,"cost":0.4,"baseline_cost":0.6,"loss":1,"grad_norm":2,)"
                    R"("grad_norm_clipped":1,"lr":0.0001,"entropy":3,"instances_per_s":42})"));
  EXPECT_TRUE(h.Add(R"({"type":"epoch","epoch":0,"step":2,"baseline_replaced":1,"validation_cost":-0.3,)"
                    R"("validation_completion":97.5,"best_validation_cost":-0.3})"));
  EXPECT_FALSE(h.Add("not json"));
  EXPECT_FALSE(h.Add(R"({"type":"other"})"));
  EXPECT_EQ(h.cost.y.size(), 2u);
  EXPECT_EQ(h.cost.y[1], 0.4);
  EXPECT_EQ(h.valCompletion.y[0], 97.5);
  ASSERT_EQ(h.replacements.size(), 1u);
  EXPECT_EQ(h.replacements[0], 2);
  EXPECT_EQ(h.lastStep, 1);
  EXPECT_EQ(h.lastRate, 42);
  EXPECT_EQ(h.epochs, 1);
  EXPECT_EQ(h.entropy.y[1], 3);
  EXPECT_TRUE(h.imitation.y.empty());  // REINFORCE steps carry no accuracy
  EXPECT_TRUE(h.Add(R"({"type":"step","epoch":1,"step":3,"cost":0.4,"entropy":2.5,"imitation_accuracy":0.8})"));
  EXPECT_TRUE(h.Add(R"({"type":"step","epoch":1,"step":4,"cost":0.4,"entropy":2.5,"imitation_accuracy":null})"));
  ASSERT_EQ(h.imitation.y.size(), 1u);
  EXPECT_EQ(h.imitation.x[0], 3);
  EXPECT_EQ(h.imitation.y[0], 0.8);
}

TEST(TrainingPanel, ResumeAsChangesOnlyWhatTheRunTrainsWith) {
  using ResumeAs = TrainingPanel::ResumeAs;
  EXPECT_EQ(TrainingPanel::ResumeOverrides(ResumeAs::kAsItWas), "");
  EXPECT_EQ(TrainingPanel::ResumeOverrides(ResumeAs::kReinforce), "imitate=\n");
  EXPECT_EQ(TrainingPanel::ResumeOverrides(ResumeAs::kDaggerSlack), "imitate=slack\nimitate_fly=policy\n");
  EXPECT_EQ(TrainingPanel::ResumeOverrides(ResumeAs::kDaggerNearest), "imitate=nearest\nimitate_fly=policy\n");
  EXPECT_EQ(TrainingPanel::ResumeOverrides(ResumeAs::kRepairs), "imitate=deviate\nimitate_samples=32\n");
  EXPECT_EQ(TrainingPanel::ResumeOverrides(static_cast<ResumeAs>(9)), "");
}

TEST(TrainingPanel, DefaultFieldsMakeAValidConfig) {
  const TrainingPanel panel;
  const std::string text = panel.ConfigText();
  train::TrainConfig c;
  EXPECT_EQ(c.Apply(text), "") << text;
  EXPECT_EQ(c.Check(), "") << text;
  EXPECT_EQ(c.model.kind, infer::ModelKind::kCam);
  EXPECT_EQ(c.model.dynamic, infer::DynamicKind::kNone);
  EXPECT_TRUE(c.imitate.empty());
  EXPECT_EQ(c.samples, 1);
  EXPECT_TRUE(c.selection.empty());
  EXPECT_EQ(text.find("imitate"), std::string::npos);  // REINFORCE unless chosen
}

TEST(Settings, RoundTripAndIgnoreBadValues) {
  const std::string dir = TempDir("settings");
  Settings s;
  s.theme = "light";
  s.policy = "cam:x.bin,best=8";
  s.policyPicked = true;
  s.speed = 12.5;
  for (int i = 0; i < 12; ++i) s.AddRecent(dir + "/f" + std::to_string(i % 11) + ".json");
  EXPECT_EQ(s.recent.size(), 10u);
  EXPECT_EQ(s.recent.front(), dir + "/f0.json");  // re-added: moved to the front, no duplicate
  ASSERT_EQ(SaveSettings(dir, s), "");
  const Settings r = LoadSettings(dir);
  EXPECT_EQ(r.theme, "light");
  EXPECT_EQ(r.policy, s.policy);
  EXPECT_TRUE(r.policyPicked);
  EXPECT_EQ(r.speed, 12.5);
  EXPECT_EQ(r.recent, s.recent);
  sim::WriteFileAtomic(dir + "/settings.ini", "theme=purple\nspeed=-3\nfont_size=x\ngarbage\n");
  const Settings d = LoadSettings(dir);
  EXPECT_EQ(d.theme, "dark");
  EXPECT_EQ(d.speed, 1.0);
  EXPECT_FALSE(d.policyPicked);
  fs::remove_all(dir);
}

// The command line's values are read as mrta's are: one parser of policy specs (a bad
// option refused, as eval refuses it), whole numbers in --generate naming the field.
TEST(StudioModel, RefusesBadOptionsNamingTheField) {
  EXPECT_EQ(PolicySpecProblem("slack"), "");
  EXPECT_EQ(PolicySpecProblem("/some/where.bin"), "");
  EXPECT_EQ(PolicySpecProblem("cam:F,best=16"), "");
  EXPECT_EQ(PolicySpecProblem("cam:F,best=0"), "policy 'cam:F,best=0': option best=K: 0 is out of range 1..100000");
  EXPECT_NE(PolicySpecProblem("nope").find("unknown policy 'nope'"), std::string::npos);
  StudioOptions o;
  o.settingsDir = TempDir("options");
  o.assetsDir = std::string(MRTA_SOURCE_DIR) + "/assets";
  const std::pair<const char*, const char*> cases[] = {
      {"flood:10:abc:1", "--generate flood:10:abc:1: UAVS: 'abc' is not a whole number (decimal digits)"},
      {"flood:1e3:5:1", "--generate flood:1e3:5:1: TASKS: '1e3' is not a whole number (decimal digits)"},
      {"flood:10:0:1", "--generate flood:10:0:1: robots: must be >= 1, got 0"},
      {"paper:10:5:-1", "--generate paper:10:5:-1: SEED: -1 is negative; expected a whole number in 0..18446744073709551615"},
      {"flood:10:5:1:2", "--generate flood:10:5:1:2: expected GENERATOR:TASKS:UAVS:SEED"},
  };
  for (const auto& [generate, problem] : cases) {
    o.generate = generate;
    EXPECT_EQ(StudioModel(o).errorPopup, problem);
  }
  o.generate.clear();
  o.policy = "cam:F,best=0";
  const StudioModel m(o);
  EXPECT_EQ(m.errorPopup, "--policy: policy 'cam:F,best=0': option best=K: 0 is out of range 1..100000");
  EXPECT_EQ(m.policies.decode, Decode::kGreedy);
}

// The default network follows the kind of scenario opened: the live CAM for a live one,
// the pooled CAM for a static one; a policy asked for or picked stays, and an undo (of a
// what-if report, say) never changes it.
TEST(StudioModel, TheDefaultPolicyFollowsTheKindOfScenarioOpened) {
  const std::string dir = TempDir("follow");
  fs::create_directories(dir + "/assets/policies");
  const std::string shipped = std::string(MRTA_SOURCE_DIR) + "/assets/policies/cam-pooled.bin";
  fs::copy_file(shipped, dir + "/assets/policies/cam-pooled.bin");
  fs::copy_file(shipped, dir + "/assets/policies/cam-live.bin");
  sim::GeneratorSpec spec;
  spec.generator = "flood";
  spec.tasks = 30;
  spec.count = 1;
  spec.fleet.robots = 4;
  Document files;
  files.Load(sim::Generate(spec), 0, "");
  files.Save(dir + "/static.json");
  spec.dynamic.knownShare = 0.5;
  files.Load(sim::Generate(spec), 0, "");
  ASSERT_TRUE(files.scenario().Dynamic());
  files.Save(dir + "/live.json");
  auto ends = [](const std::string& s, const std::string& tail) {
    return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
  };
  StudioOptions o;
  o.settingsDir = dir + "/settings";
  o.assetsDir = dir + "/assets";
  {
    StudioModel m(o);
    ASSERT_NE(m.policies.current(), nullptr);
    EXPECT_TRUE(ends(m.policies.current()->spec, "/cam-pooled.bin"));
    m.OpenFile(dir + "/live.json", 0);
    EXPECT_TRUE(ends(m.policies.current()->spec, "/cam-live.bin"));
    EXPECT_NE(m.message.find("flying"), std::string::npos) << m.message;
    m.policies.decode = Decode::kBestOf;  // the decoding is kept across a follow
    m.OpenFile(dir + "/static.json", 0);
    EXPECT_TRUE(ends(m.policies.current()->spec, "/cam-pooled.bin"));
    EXPECT_EQ(m.policies.decode, Decode::kBestOf);
    m.policies.decode = Decode::kGreedy;
    // A what-if report makes the static scenario live; undo and redo keep the policy.
    sim::Scenario reported = m.doc.scenario();
    reported.tasks[0].releaseH = 0.01;
    ASSERT_TRUE(reported.Dynamic());
    m.Edit(reported, "report");
    m.UndoRedo(History::kUndo);
    m.UndoRedo(History::kRedo);
    EXPECT_TRUE(ends(m.policies.current()->spec, "/cam-pooled.bin"));
    // A pick stays.
    m.policies.Select("slack");
    m.OpenFile(dir + "/live.json", 0);
    EXPECT_EQ(m.policies.current()->spec, "slack");
  }
  // A policy asked for stays, though it is one of the defaults.
  o.policy = dir + "/assets/policies/cam-pooled.bin";
  {
    StudioModel m(o);
    m.OpenFile(dir + "/live.json", 0);
    EXPECT_TRUE(ends(m.policies.current()->spec, "/cam-pooled.bin"));
  }
  // Opened at start, a live scenario flies the live CAM; the settings then remember no
  // policy, so the next start follows again.
  o.policy.clear();
  o.scenario = dir + "/live.json";
  o.settingsDir = dir + "/settings-2";
  {
    StudioModel atStart(o);
    EXPECT_TRUE(ends(atStart.policies.current()->spec, "/cam-live.bin")) << atStart.policies.current()->spec;
    atStart.SaveSettingsNow();
  }
  o.scenario.clear();
  {
    StudioModel next(o);  // the default flood scenario: static
    EXPECT_TRUE(ends(next.policies.current()->spec, "/cam-pooled.bin"));
    // A pick of a default network (as the list's combo makes it) is remembered as a pick.
    for (size_t i = 0; i < next.policies.entries.size(); ++i) {
      if (ends(next.policies.entries[i].spec, "/cam-live.bin")) next.policies.index = static_cast<int>(i);
    }
    next.policies.followsScenario = false;
    next.SaveSettingsNow();
  }
  {
    StudioModel picked(o);
    EXPECT_TRUE(ends(picked.policies.current()->spec, "/cam-live.bin"));
    EXPECT_FALSE(picked.policies.followsScenario);
    // A refused spec changes nothing.
    EXPECT_THROW(picked.policies.Select("cam:F,best=0"), std::exception);
    EXPECT_FALSE(picked.policies.followsScenario);
  }
  // A settings file from before policy_picked remembers a default network: it follows.
  o.settingsDir = dir + "/settings-old";
  fs::create_directories(o.settingsDir);
  sim::WriteFileAtomic(o.settingsDir + "/settings.ini",
                       "policy=cam:" + fs::absolute(dir + "/assets/policies/cam-live.bin").lexically_normal().string() + "\n");
  {
    StudioModel old(o);  // the default flood scenario: static
    EXPECT_TRUE(ends(old.policies.current()->spec, "/cam-pooled.bin")) << old.policies.current()->spec;
    EXPECT_TRUE(old.policies.followsScenario);
  }
  // A share link opened later follows when it names no policy installed here.
  o.settingsDir = dir + "/settings-3";
  {
    StudioModel m(o);
    share::SharedMission link;
    link.scenario = io::LoadScenarios(dir + "/live.json").scenarios[0];
    link.policy.name = "am-pooled";  // not in this assets folder
    ASSERT_TRUE(m.OpenShareLink(share::EncodeShareLink(link)));
    EXPECT_TRUE(ends(m.policies.current()->spec, "/cam-live.bin")) << m.policies.current()->spec;
    EXPECT_NE(m.message.find("flying cam-live.bin"), std::string::npos) << m.message;
    EXPECT_TRUE(m.policies.followsScenario);
    link.policy.name = "edf";  // one that is: it is the link's
    ASSERT_TRUE(m.OpenShareLink(share::EncodeShareLink(link)));
    EXPECT_EQ(m.policies.current()->spec, "edf");
  }
  fs::remove_all(dir);
}

// Improve plan: a search in the background hands over better and better plans, stops on
// request, and refuses policies that cannot guide it.
TEST(Improver, HandsOverBetterPlansAndStops) {
  const sim::Scenario tight = Paper(60, 2, 3);  // two UAVs miss many of 60 tasks
  PolicyChoice choice;
  choice.spec = "cam:" + std::string(MRTA_SOURCE_DIR) + "/assets/policies/cam-pooled.bin,best=4";
  std::string why;
  EXPECT_EQ(ImproveSpec(choice, &why).find(",best"), std::string::npos);
  Improver improver;
  ASSERT_EQ(improver.Start(tight, sim::RuleSet::kPaper, choice, 1, 42), "");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  const ImprovedPlan* latest = nullptr;
  while (std::chrono::steady_clock::now() < deadline) {
    latest = improver.Latest();
    if (latest && latest->plan->outcome.cost < latest->progress.startCost) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_NE(latest, nullptr);
  EXPECT_TRUE(improver.Running());
  EXPECT_LT(latest->plan->outcome.cost, latest->progress.startCost) << "no cheaper plan within 30 s";
  EXPECT_GE(latest->progress.improvements, 2);
  EXPECT_EQ(latest->plan->revision, 42u);
  EXPECT_EQ(latest->plan->timeline->NumRobots(), 2);
  improver.Stop();
  EXPECT_FALSE(improver.Running());
  for (int i = 0; i < 500 && improver.Busy(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_FALSE(improver.Busy());
  const int rollouts = improver.Latest()->progress.rollouts;
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(improver.Latest()->progress.rollouts, rollouts) << "still searching after Stop";

  PolicyChoice edf;
  edf.spec = "edf";
  EXPECT_NE(improver.Start(tight, sim::RuleSet::kPaper, edf, 1, 1), "");
  EXPECT_FALSE(improver.Running());
}

}  // namespace
}  // namespace mrta::studio
