// The studio's side of share links, without a window: `--open LINK` loads the link's
// scenario, rules, seed, policy, time and view into the model, and "Copy share link" of
// what was opened gives the same link back.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "share/share_link.h"
#include "mrta/sim/generators.h"
#include "studio_model.h"

namespace mrta::studio {
namespace {

namespace fs = std::filesystem;

StudioOptions Options(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("mrta-test-share-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  StudioOptions o;
  o.settingsDir = dir.string();
  o.assetsDir = std::string(MRTA_SOURCE_DIR) + "/assets";
  return o;
}

uint32_t ShippedFingerprint(const std::string& role) {
  std::ifstream in(std::string(MRTA_SOURCE_DIR) + "/assets/policies/" + role + ".bin", std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  return share::WeightsFingerprint(bytes.str());
}

sim::Scenario Flood(int tasks, int index) {
  sim::GeneratorSpec spec;
  spec.generator = "flood";
  spec.tasks = tasks;
  spec.count = index + 1;
  return sim::Generate(spec)[index];
}

TEST(StudioShare, OpeningALinkShowsItsMissionAndCopyingGivesItBack) {
  share::SharedMission m;
  m.scenario = Flood(60, 2);
  m.scenario.tasks[4].deadlineH = 0.77;  // edited: quantized
  m.rules = sim::RuleSet::kAuthorsCode;
  m.seed = 5;
  m.policy = share::SharedPolicyFromSpec("cam:cam-pooled.bin,best=4");
  m.policy.weightsFingerprint = ShippedFingerprint("cam-pooled");
  m.timeH = 0.125;
  m.view = share::SharedView{0.3, 0.6, 2};
  const std::string link = "index.html" + share::EncodeShareLink(m);
  const share::SharedMission sent = share::DecodeShareLink(link);

  StudioOptions options = Options("open");
  options.open = link;
  StudioModel model(options);
  ASSERT_EQ(model.errorPopup, "");
  EXPECT_EQ(model.doc.scenario().name, m.scenario.name);
  EXPECT_EQ(model.doc.scenario().tasks[4].deadlineH, sent.scenario.tasks[4].deadlineH);
  EXPECT_EQ(model.rules, sim::RuleSet::kAuthorsCode);
  EXPECT_EQ(model.seed, 5u);
  EXPECT_NE(model.policies.Current().spec.find("/policies/cam-pooled.bin,best=4"), std::string::npos)
      << model.policies.Current().spec;
  EXPECT_EQ(model.policies.decode, Decode::kBestOf);
  EXPECT_FALSE(model.playback.playing);
  EXPECT_EQ(model.playback.timeH, *sent.timeH);
  ASSERT_TRUE(model.mapRequests.view.has_value());
  EXPECT_EQ(model.mapRequests.view->zoom, 2);

  // The map publishes the view it shows; with the link's, copying gives the link again.
  model.shownView = sent.view;
  std::string summary;
  EXPECT_EQ(model.ShareLink(&summary), link);
  EXPECT_NE(summary.find("Copied a share link"), std::string::npos) << summary;

  // A link made with other weights says so when opened.
  m.policy.weightsFingerprint ^= 1;
  model.OpenShareLink(share::EncodeShareLink(m));
  EXPECT_NE(model.message.find("made with other cam-pooled weights"), std::string::npos) << model.message;
}

TEST(StudioShare, ABadLinkIsAProblemAndAPolicyOfOnesOwnStaysHome) {
  StudioOptions options = Options("bad");
  options.open = "index.html#v1.AQID";
  StudioModel model(options);
  EXPECT_EQ(model.errorPopup.rfind("share link: ", 0), 0u) << model.errorPopup;

  // A weight file that is not shipped cannot travel: the link goes without a policy.
  model.policies.Select("cam:/somewhere/else/mine.bin");
  std::string summary;
  const std::string link = model.ShareLink(&summary);
  ASSERT_FALSE(link.empty()) << summary;
  EXPECT_NE(summary.find("without its policy"), std::string::npos) << summary;
  EXPECT_TRUE(share::DecodeShareLink(link).policy.name.empty());
}

}  // namespace
}  // namespace mrta::studio
