// The studio's live what-if edits at the playback time: a victim reported now and a UAV
// lost now. Nothing before that time changes (the rules guarantee it: a policy sees a task
// only from its release, a robot's loss only when it happens), so the plan flown on the
// edited scenario keeps every decision taken before it, and playback goes on from there.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "mrta/sim/generators.h"
#include "planner.h"
#include "studio_model.h"

namespace mrta::studio {
namespace {

namespace fs = std::filesystem;

StudioOptions Options(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("mrta-test-whatif-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  StudioOptions o;
  o.settingsDir = dir.string();
  o.assetsDir = std::string(MRTA_SOURCE_DIR) + "/assets";
  o.generate = "flood:80:6:3";
  return o;
}

PolicyChoice Choice(const std::string& spec) {
  PolicyChoice c;
  c.spec = spec;
  return c;
}

/// The decisions taken strictly before `tH`: (robot, node, time).
std::vector<sim::Decision> Before(const Plan& plan, double tH) {
  std::vector<sim::Decision> out;
  for (const sim::Decision& d : plan.timeline->Decisions()) {
    if (d.timeH < tH) out.push_back(d);
  }
  return out;
}

void ExpectSameDecisions(const std::vector<sim::Decision>& a, const std::vector<sim::Decision>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].robot, b[i].robot) << i;
    EXPECT_EQ(a[i].node, b[i].node) << i;
    EXPECT_EQ(a[i].timeH, b[i].timeH) << i;
  }
}

const std::string kPooled = "cam:" + std::string(MRTA_SOURCE_DIR) + "/assets/policies/cam-pooled.bin";

class WhatIf : public ::testing::TestWithParam<std::string> {};

TEST_P(WhatIf, AVictimReportedNowKeepsThePastAndIsServed) {
  StudioModel model(Options("report"));
  ASSERT_EQ(model.errorPopup, "");
  const PolicyChoice policy = Choice(GetParam());
  const auto before = FlyPlan(model.doc.scenario(), model.rules, policy, model.seed);
  ASSERT_EQ(before->error, "");
  const double t = 0.3 * before->timeline->EndH();
  model.playback.timeH = t;
  model.newTaskDeadlineH = 0.6f;
  // Near the depot, where a UAV passes: some UAV flies to it.
  const sim::Scenario& sc = model.doc.scenario();
  model.ReportVictimNow(sc.depotX + 0.02 * sc.widthKm, sc.depotY + 0.02 * sc.heightKm);
  ASSERT_EQ(model.doc.scenario().NumTasks(), 81) << model.message;
  const sim::Task& added = model.doc.scenario().tasks.back();
  EXPECT_EQ(added.releaseH, t);
  EXPECT_DOUBLE_EQ(added.deadlineH, t + 0.6f);
  EXPECT_EQ(model.playback.timeH, t) << "playback goes on from t";
  const auto after = FlyPlan(model.doc.scenario(), model.rules, policy, model.seed);
  ASSERT_EQ(after->error, "");
  ExpectSameDecisions(Before(*before, t), Before(*after, t));
  EXPECT_GE(after->timeline->TaskRobot(81), 0) << "a UAV flies to the reported victim";
  EXPECT_FALSE(after->timeline->KnownAt(81, t - 1e-9));
  EXPECT_TRUE(after->timeline->KnownAt(81, t));
  // One undo takes it back.
  model.UndoRedo(History::kUndo);
  EXPECT_EQ(model.doc.scenario().NumTasks(), 80);
}

TEST_P(WhatIf, AUavLostNowKeepsThePastAndStaysWhereItFell) {
  StudioModel model(Options("lose"));
  const PolicyChoice policy = Choice(GetParam());
  const auto before = FlyPlan(model.doc.scenario(), model.rules, policy, model.seed);
  const double t = 0.25 * before->timeline->EndH();
  model.playback.timeH = t;
  model.LoseUavNow(2);
  ASSERT_EQ(model.doc.scenario().losses.size(), 1u) << model.message;
  model.LoseUavNow(2);
  EXPECT_TRUE(model.messageIsError);
  EXPECT_NE(model.message.find("lost at"), std::string::npos) << model.message;
  const auto after = FlyPlan(model.doc.scenario(), model.rules, policy, model.seed);
  ASSERT_EQ(after->error, "");
  ExpectSameDecisions(Before(*before, t), Before(*after, t));
  EXPECT_EQ(after->timeline->LostAtH(2), t);
  for (const sim::Decision& d : after->timeline->Decisions()) {
    if (d.robot == 2) {
      EXPECT_LT(d.timeH, t) << "no decision for a lost UAV";
    }
  }
  const UavState fell = UavStateAt(*after, 2, t), later = UavStateAt(*after, 2, t + 0.5);
  EXPECT_TRUE(later.lost);
  EXPECT_EQ(later.x, fell.x);
  EXPECT_EQ(later.y, fell.y);
  EXPECT_FALSE(UavStateAt(*after, 2, 0.5 * t).lost);
}

INSTANTIATE_TEST_SUITE_P(Policies, WhatIf, ::testing::Values("slack", "edf", kPooled),
                         [](const auto& info) { return info.index == 2 ? std::string("cam_pooled") : info.param; });

}  // namespace
}  // namespace mrta::studio
