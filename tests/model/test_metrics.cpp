// The metrics record: lines written and read back, and the shipped policies' logs.
#include <gtest/gtest.h>

#include <filesystem>

#include "../test_support.h"
#include "mrta/train/metrics.h"

namespace mrta::train {
namespace {

TEST(Metrics, StepLinesRoundTrip) {
  StepMetrics s;
  s.epoch = 3;
  s.step = 123456789012;
  s.batch = 7;
  s.tasks = 200;
  s.robots = 20;
  s.cost = -0.123456789012;
  s.loss = 1.5;
  s.gradNorm = 2.25;
  s.gradNormClipped = 1;
  s.learningRate = 1e-4;
  const Metric m = MakeMetric(s);
  EXPECT_EQ(m.json.rfind("{\"type\":\"step\",\"epoch\":3,\"step\":123456789012,\"batch\":7,\"tasks\":200,", 0), 0u) << m.json;
  EXPECT_NE(m.json.find("\"baseline_cost\":null"), std::string::npos);
  EXPECT_NE(m.json.find("\"cost\":-0.123456789,"), std::string::npos);  // 10 significant digits
  Metric back;
  ASSERT_TRUE(ParseMetric(m.json, &back));
  EXPECT_TRUE(back.IsStep());
  EXPECT_EQ(back.step.step, s.step);
  EXPECT_TRUE(std::isnan(back.step.baselineCost));
  EXPECT_EQ(MakeMetric(back.step).json, m.json);
}

TEST(Metrics, EpochLinesWithSelectionRoundTrip) {
  EpochMetrics e;
  e.epoch = 2;
  e.step = 300;
  e.candidateCost = -0.5;
  e.baselineReplaced = true;
  e.policyBest = true;
  e.timeSamplingS = 1.5;
  e.timeBaselineS = 2.5;
  e.selectionWin = true;
  e.selectionMinWin = 0.75;
  e.bestSelection = 0.8;
  e.hasReference = true;
  e.beatsReference = true;
  for (int i = 0; i < 3; ++i) e.selection.push_back({-0.9 + i, 90 + i, -0.8 + i, 80 + i, 0.5 + 0.1 * i});
  const Metric m = MakeMetric(e);
  for (const char* key : {"\"selection_min_win\":0.75", "\"best_selection_min_win\":0.8", "\"selection_missions_2\":92",
                          "\"reference_missions_1\":81", "\"selection_win_2\":0.7", "\"policy_best\":1"}) {
    EXPECT_NE(m.json.find(key), std::string::npos) << key << " in " << m.json;
  }
  Metric back;
  ASSERT_TRUE(ParseMetric(m.json, &back));
  ASSERT_TRUE(back.IsEpoch());
  ASSERT_EQ(back.epoch.selection.size(), 3u);
  EXPECT_EQ(back.epoch.selection[1].referenceMissions, 81);
  EXPECT_DOUBLE_EQ(back.epoch.Seconds(), 4.0);
  EXPECT_EQ(MakeMetric(back.epoch).json, m.json);
}

TEST(Metrics, OtherLinesAreNotMetrics) {
  Metric m;
  for (const char* line : {"", "{", "{\"type\":\"epoch\"", "[1,2]", "{\"type\":\"note\"}", "{\"epoch\":1}"}) {
    EXPECT_FALSE(ParseMetric(line, &m)) << line;
  }
}

// Every line of the shipped policies' training logs is a metric.
TEST(Metrics, ReadsTheShippedLogs) {
  const std::string dir = std::string(MRTA_SOURCE_DIR) + "/assets/policies";
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string path = entry.path().string();
    if (path.size() < 14 || path.compare(path.size() - 14, 14, ".metrics.jsonl") != 0) continue;
    ++files;
    const std::vector<std::string> lines = test::Lines(path);
    const std::vector<Metric> metrics = ReadMetricsFile(path);
    EXPECT_EQ(metrics.size(), lines.size()) << path;
    int epochs = 0;
    for (const Metric& m : metrics) epochs += m.IsEpoch();
    EXPECT_GT(epochs, 0) << path;
  }
  EXPECT_GE(files, 4);
}

}  // namespace
}  // namespace mrta::train
