// Share links (app/share/share_link.h): generated scenarios travel exactly, edited ones
// on the grid and idempotently; the lengths the format promises; every kind of bad link
// gives its one-line message; the policy specs a link can and cannot carry.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>

#include "mrta/io/scenario_io.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/generators.h"
#include "share/share_bytes.h"
#include "share/share_link.h"
#include "../test_support.h"

namespace mrta::share {
namespace {

sim::Scenario Generated(const std::string& generator, int tasks, int robots, uint64_t seed, int index, int count = 0) {
  sim::GeneratorSpec spec;
  spec.generator = generator;
  spec.tasks = tasks;
  spec.fleet.robots = robots;
  spec.seed = seed;
  spec.count = count > 0 ? count : index + 1;
  return sim::Generate(spec)[index];
}

/// The scenario after an edit in the studio: one task moved a little.
sim::Scenario Edited(sim::Scenario s) {
  s.tasks[0].x = s.tasks[0].x * 0.999 + 0.0003;
  return s;
}

SharedMission Mission(const sim::Scenario& s) {
  SharedMission m;
  m.scenario = s;
  m.policy = SharedPolicyFromSpec("cam:assets/policies/cam-pooled.bin,best=16,t=0.5");
  m.policy.weightsFingerprint = 0x12345678;
  m.timeH = 0.25;
  m.view = SharedView{0.4, 0.6, 2.5};
  return m;
}

void ExpectSameScenario(const sim::Scenario& a, const sim::Scenario& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.widthKm, b.widthKm);
  EXPECT_EQ(a.heightKm, b.heightKm);
  EXPECT_EQ(a.depotX, b.depotX);
  EXPECT_EQ(a.depotY, b.depotY);
  EXPECT_EQ(a.fleet.robots, b.fleet.robots);
  EXPECT_EQ(a.fleet.capacity, b.fleet.capacity);
  EXPECT_EQ(a.fleet.rangeKm, b.fleet.rangeKm);
  EXPECT_EQ(a.fleet.speedKmh, b.fleet.speedKmh);
  ASSERT_EQ(a.NumTasks(), b.NumTasks());
  for (int i = 0; i < a.NumTasks(); ++i) {
    EXPECT_EQ(a.tasks[i].x, b.tasks[i].x) << i;
    EXPECT_EQ(a.tasks[i].y, b.tasks[i].y) << i;
    EXPECT_EQ(a.tasks[i].deadlineH, b.tasks[i].deadlineH) << i;
    EXPECT_EQ(a.tasks[i].releaseH, b.tasks[i].releaseH) << i;
  }
  ASSERT_EQ(a.losses.size(), b.losses.size());
  for (size_t l = 0; l < a.losses.size(); ++l) {
    EXPECT_EQ(a.losses[l].robot, b.losses[l].robot) << l;
    EXPECT_EQ(a.losses[l].timeH, b.losses[l].timeH) << l;
  }
}

std::vector<std::pair<int, int>> Decisions(const sim::Scenario& s, const std::string& policy) {
  sim::Mission mission(std::make_shared<const sim::Problem>(s, sim::RuleSet::kPaper));
  auto p = sim::MakeClassicalPolicy(policy);
  sim::Rng rng = sim::Rng::ForStream(1, 0);
  sim::FlyMission(mission, *p, rng);
  std::vector<std::pair<int, int>> out;
  for (const sim::Decision& d : mission.Decisions()) out.emplace_back(d.robot, d.node);
  return out;
}

/// The message DecodeShareLink throws for `link` ("" if it decodes).
std::string DecodeError(const std::string& link) {
  try {
    DecodeShareLink(link);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

/// A link whose record is `body` (after the flags byte's record header) with a valid checksum.
std::string LinkOfBody(const std::string& body) {
  bytes::Writer w;
  w.U8(1);
  w.Varint(body.size());
  w.Bytes(body);
  w.U32(bytes::Crc32(w.data()));
  return "#v1." + bytes::Base64UrlEncode(w.data());
}

TEST(ShareLink, GeneratedScenariosTravelExactlyAsAReference) {
  for (const std::string g : {"paper", "flood", "authors"}) {
    const sim::Scenario s = Generated(g, 200, 20, 7, 3, g == "authors" ? 10 : 0);
    SharedMission m = Mission(s);
    m.datasetSize = g == "authors" ? 10 : 0;
    EXPECT_EQ(FormOf(m), ScenarioForm::kGenerated) << g;
    const std::string link = EncodeShareLink(m);
    std::printf("[ share ] index.html + %s-200 generated, with policy, time and view: %zu characters\n", g.c_str(),
                10 + link.size());
    EXPECT_LT(link.size(), 100u) << link;
    const SharedMission back = DecodeShareLink("https://example.org/mrta/index.html" + link);
    ExpectSameScenario(back.scenario, s);
    EXPECT_EQ(Decisions(back.scenario, "slack"), Decisions(s, "slack")) << g;
    EXPECT_EQ(back.datasetSize, g == "authors" ? 10 : 0);
    EXPECT_EQ(EncodeShareLink(back), link);
  }
}

TEST(ShareLink, AnAuthorsScenarioNeedsItsSetsSize) {
  // Scenario 3 of a 10-scenario authors set differs from scenario 3 of a 100-scenario one.
  const sim::Scenario s = Generated("authors", 50, 10, 1234, 3, 10);
  SharedMission m;
  m.scenario = s;
  EXPECT_EQ(FormOf(m), ScenarioForm::kQuantized);
  m.datasetSize = 10;
  EXPECT_EQ(FormOf(m), ScenarioForm::kGenerated);
  // The authors' test sets hold 100: found without the hint.
  m.scenario = Generated("authors", 50, 10, 1234, 3, 100);
  m.datasetSize = 0;
  EXPECT_EQ(FormOf(m), ScenarioForm::kGenerated);
}

TEST(ShareLink, EditedScenariosAreQuantizedAndEncodingIsIdempotent) {
  for (const std::string g : {"paper", "flood"}) {
    const sim::Scenario s = Edited(Generated(g, 200, 20, 5, 0));
    SharedMission m = Mission(s);
    m.rules = sim::RuleSet::kAuthorsCode;
    m.seed = 99;
    EXPECT_EQ(FormOf(m), ScenarioForm::kQuantized);
    const std::string link = EncodeShareLink(m);
    const SharedMission back = DecodeShareLink(link);
    EXPECT_EQ(back.scenario.name, s.name);
    EXPECT_EQ(back.rules, sim::RuleSet::kAuthorsCode);
    EXPECT_EQ(back.seed, 99u);
    EXPECT_EQ(back.scenario.fleet.rangeKm, s.fleet.rangeKm);
    const Grid grid;
    EXPECT_NEAR(back.scenario.depotX, s.depotX, 0.5 / grid.Steps() + 1e-15);
    for (int i = 0; i < s.NumTasks(); ++i) {
      EXPECT_NEAR(back.scenario.tasks[i].x, s.tasks[i].x, 0.5 * s.widthKm / grid.Steps() + 1e-15);
      EXPECT_NEAR(back.scenario.tasks[i].y, s.tasks[i].y, 0.5 * s.heightKm / grid.Steps() + 1e-15);
      EXPECT_NEAR(back.scenario.tasks[i].deadlineH, s.tasks[i].deadlineH, 0.5 * grid.DeadlineStepH());
    }
    // The decoded scenario is the link's: encoding it again gives the same link.
    EXPECT_EQ(EncodeShareLink(back), link);
    ExpectSameScenario(DecodeShareLink(EncodeShareLink(back)).scenario, back.scenario);
    EXPECT_EQ(*back.timeH, 0.25);
    EXPECT_NEAR(back.view->centerXKm, 0.4, 1e-4);
    EXPECT_NEAR(back.view->zoom, 2.5, 2.5 * 0.006);
    EXPECT_EQ(back.policy.name, "cam-pooled");
    EXPECT_EQ(back.policy.decode, SharedPolicy::Decode::kBestOf);
    EXPECT_EQ(back.policy.samples, 16);
    EXPECT_EQ(back.policy.temperature, 0.5);
    EXPECT_EQ(back.policy.weightsFingerprint, 0x12345678u);
  }
}

TEST(ShareLink, TwoHundredTasksFitInTwoThousandCharacters) {
  const SharedMission twenty = Mission(Generated("paper", 20, 4, 7, 0));
  std::printf("[ share ] index.html + paper-20, with policy, time and view: %zu characters generated, %zu quantized\n",
              10 + EncodeShareLink(twenty).size(), 10 + EncodeShareLink(Mission(Edited(twenty.scenario))).size());
  for (const std::string g : {"paper", "flood"}) {
    for (uint64_t seed = 1; seed <= 5; ++seed) {
      const SharedMission m = Mission(Edited(Generated(g, 200, 20, seed, 0)));
      const std::string link = "index.html" + EncodeShareLink(m);
      if (seed == 1) std::printf("[ share ] index.html + %s-200 quantized, with policy, time and view: %zu characters\n", g.c_str(), link.size());
      EXPECT_LE(link.size(), 2000u) << g << " seed " << seed;
    }
  }
}

TEST(ShareLink, TheAuthorsTestSetTravelsAsAReference) {
  MRTA_REQUIRE_SHARED(path, "data/authors/tasks200.jsonl");
  const io::ScenarioFile file = io::LoadScenarios(path);
  SharedMission m = Mission(file.scenarios[7]);
  m.datasetSize = static_cast<int>(file.scenarios.size());
  const std::string link = EncodeShareLink(m);
  ExpectSameScenario(DecodeShareLink(link).scenario, file.scenarios[7]);
  m.datasetSize = 0;  // 100, the test sets' size, is tried anyway
  EXPECT_EQ(EncodeShareLink(m), link);
  m.scenario.name = "renamed";
  const std::string quantized = "index.html" + EncodeShareLink(m);
  std::printf("[ share ] index.html + authors tasks200 #7: %zu characters as a reference, %zu quantized\n",
              10 + link.size(), quantized.size());
  EXPECT_LE(quantized.size(), 2000u);
}

TEST(ShareLink, AThousandTasksAndFiftyUavsStillWork) {
  const sim::Scenario s = Edited(Generated("flood", 1000, 50, 1, 0));
  const SharedMission m = Mission(s);
  const std::string link = EncodeShareLink(m);
  std::printf("[ share ] index.html + flood-1000 (50 UAVs): %zu characters quantized, %zu as a reference\n",
              10 + link.size(), 10 + EncodeShareLink(Mission(Generated("flood", 1000, 50, 1, 0))).size());
  const SharedMission back = DecodeShareLink(link);
  EXPECT_EQ(back.scenario.NumTasks(), 1000);
  EXPECT_EQ(back.scenario.fleet.robots, 50);
  EXPECT_EQ(EncodeShareLink(back), link);
  EXPECT_FALSE(Decisions(back.scenario, "slack").empty());
}

TEST(ShareLink, AFinerGridIsLongerAndAsIdempotent) {
  SharedMission m = Mission(Edited(Generated("paper", 200, 20, 3, 0)));
  const size_t coarse = EncodeShareLink(m).size();
  m.grid.bits = 20;
  const std::string link = EncodeShareLink(m);
  const SharedMission back = DecodeShareLink(link);
  EXPECT_EQ(back.grid.bits, 20);
  EXPECT_EQ(EncodeShareLink(back), link);
  EXPECT_NEAR(back.scenario.tasks[5].x, m.scenario.tasks[5].x, 0.5 / back.grid.Steps() + 1e-15);
  // 200 tasks x (4 + 4 + 4) bits more
  EXPECT_NEAR(static_cast<double>(link.size()), coarse + 200 * 12 / 6.0, 4);
  m.grid.bits = 27;
  EXPECT_THROW(EncodeShareLink(m), std::invalid_argument);
}

TEST(ShareLink, ExactValuesStayExact) {
  // Area, fleet and deadlines already on their grids come back bit for bit.
  sim::Scenario s;
  s.name = "hand-made";
  s.widthKm = 2.5, s.heightKm = 1.0 / 3.0;
  s.fleet = {3, 0.1 + 0.2, 7, 12.345};
  s.depotX = 0, s.depotY = s.heightKm;
  const double step = Grid{}.DeadlineStepH();
  s.tasks = {{2.5, 0, 1.0}, {1.25, s.heightKm / 65535 * 100, 40.5}, {0, 0, step}};
  SharedMission m;
  m.scenario = s;
  const SharedMission back = DecodeShareLink(EncodeShareLink(m));
  EXPECT_EQ(back.scenario.heightKm, s.heightKm);
  EXPECT_EQ(back.scenario.fleet.rangeKm, s.fleet.rangeKm);
  EXPECT_EQ(back.scenario.fleet.speedKmh, 12.345);
  EXPECT_EQ(back.scenario.depotY, s.heightKm);
  EXPECT_EQ(back.scenario.tasks[0].x, 2.5);
  EXPECT_EQ(back.scenario.tasks[1].deadlineH, 40.5);
  EXPECT_EQ(back.scenario.tasks[2].deadlineH, step);
  EXPECT_FALSE(back.timeH.has_value());
  EXPECT_FALSE(back.view.has_value());
  EXPECT_TRUE(back.policy.name.empty());
}

TEST(ShareLink, BadLinksSayWhatIsWrong) {
  const std::string link = EncodeShareLink(Mission(Edited(Generated("paper", 20, 4, 1, 0))));
  EXPECT_EQ(DecodeError(""), "share link: empty (expected a link such as index.html#v1.…)");
  EXPECT_EQ(DecodeError(" \n"), DecodeError(""));
  EXPECT_EQ(DecodeError("#v3.AAAA"), "share link: made by a newer MRTA Studio (format v3; this one reads v1)");
  EXPECT_EQ(DecodeError("index.html#v12.xyz"), "share link: made by a newer MRTA Studio (format v12; this one reads v1)");
  EXPECT_NE(DecodeError("#v0.AAAA").find("unknown format v0"), std::string::npos);
  for (const std::string garbage : {"hello world", "https://example.org/", "index.html#", "#v1", "#vx.AAAA"}) {
    EXPECT_NE(DecodeError(garbage).find("share link: not an MRTA Studio share link"), std::string::npos) << garbage;
  }
  EXPECT_EQ(DecodeError("#v1."), "share link: truncated (0 bytes; was the link cut short?)");
  EXPECT_NE(DecodeError("#v1.SGVsbG8gd29ybGQ").find("share link: corrupted"), std::string::npos);
  EXPECT_NE(DecodeError(link.substr(0, 40) + "%2F" + link.substr(43)).find("'%' at position 36 is not a base64url"),
            std::string::npos);
  // Cut short anywhere after the prefix: truncated.
  for (size_t keep = 4; keep < link.size(); ++keep) {
    const std::string e = DecodeError(link.substr(0, keep));
    EXPECT_EQ(e.rfind("share link: truncated (", 0), 0u) << keep << ": " << e;
  }
  EXPECT_NE(DecodeError(link.substr(0, link.size() - 12)).find(" bytes; was the link cut short?)"), std::string::npos);
  EXPECT_NE(DecodeError(link + "A").find("share link: corrupted"), std::string::npos);
  // One character changed, anywhere after the prefix: never decoded.
  const std::string alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";
  for (size_t i = 4; i < link.size(); ++i) {
    std::string bad = link;
    bad[i] = alphabet[(alphabet.find(bad[i]) + 1 + i % 50) % 64];
    const std::string e = DecodeError(bad);
    EXPECT_EQ(e.rfind("share link: ", 0), 0u) << i << ": " << bad;
  }
  std::string bad = link;
  bad[link.size() / 2] = bad[link.size() / 2] == 'A' ? 'B' : 'A';
  EXPECT_EQ(DecodeError(bad), "share link: corrupted (checksum mismatch; was the link altered?)");
}

TEST(ShareLink, AValidChecksumDoesNotMakeABadRecordGood) {
  // Records an honest encoder never writes, each with a correct checksum.
  bytes::Writer tooMany;  // a quantized scenario claiming 100000 tasks in a few bytes
  tooMany.U8(0), tooMany.Number(1), tooMany.Number(1), tooMany.Varint(2), tooMany.Varint(10);
  tooMany.Number(4), tooMany.Number(10), tooMany.U8(16), tooMany.Varint(100000), tooMany.U8(20);
  EXPECT_NE(DecodeError(LinkOfBody(tooMany.data())).find("the task list goes past the end"), std::string::npos);
  bytes::Writer huge;  // a generator reference asking for 10^8 tasks
  huge.U8(1), huge.U8(0), huge.Varint(100000), huge.Varint(1), huge.Varint(999);
  huge.Number(1), huge.Number(1), huge.Varint(2), huge.Varint(10), huge.Number(4), huge.Number(10), huge.Varint(1);
  EXPECT_NE(DecodeError(LinkOfBody(huge.data())).find("asks for 100000000 tasks"), std::string::npos);
  bytes::Writer file;  // a policy that is not on the list (a path, say)
  file.U8(1 | 2), file.U8(0), file.Varint(5), file.Varint(1), file.Varint(0);
  file.Number(1), file.Number(1), file.Varint(2), file.Varint(10), file.Number(4), file.Number(10), file.Varint(1);
  file.String("https://evil.example/x.bin"), file.U8(0);
  EXPECT_NE(DecodeError(LinkOfBody(file.data())).find("unknown policy 'https://evil.example/x.bin'"), std::string::npos);
  bytes::Writer invalid;  // deadlines of zero
  invalid.U8(0), invalid.Number(1), invalid.Number(1), invalid.Varint(2), invalid.Varint(10);
  invalid.Number(4), invalid.Number(10), invalid.U8(16), invalid.Varint(1), invalid.U8(1);
  invalid.Bytes(std::string(9, '\0')), invalid.Varint(1);  // the depot's 2 x 16 bits, the task's 16 + 16 + 1
  EXPECT_NE(DecodeError(LinkOfBody(invalid.data())).find("its scenario is invalid: tasks[0].deadline"), std::string::npos);
}

TEST(ShareLink, RandomDamageNeverCrashes) {
  const std::string link = EncodeShareLink(Mission(Edited(Generated("flood", 60, 6, 2, 0))));
  std::mt19937 rng(7);
  for (int round = 0; round < 2000; ++round) {
    std::string bad = link;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) bad[4 + rng() % (bad.size() - 4)] = static_cast<char>(rng() % 256);
    if (rng() % 3 == 0) bad.resize(4 + rng() % (bad.size() - 4));
    const std::string message = DecodeError(bad);
    if (bad != link) {
      EXPECT_EQ(message.rfind("share link: ", 0), 0u) << bad;
    }
  }
}

// Dynamic missions: a generated dynamic variant travels as its generator reference, an
// edited one (a victim reported during playback) with its releases and losses on the grid,
// idempotently; the decoded mission flies decision for decision as the link's scenario.
TEST(ShareLink, ReleasesAndLossesTravel) {
  sim::GeneratorSpec spec;
  spec.generator = "flood";
  spec.tasks = 200;
  spec.fleet.robots = 10;
  spec.seed = 5;
  spec.count = 3;
  spec.dynamic.knownShare = 0.5;
  spec.dynamic.lossesPerMission = 1.5;
  const sim::Scenario dynamic = sim::Generate(spec)[2];
  ASSERT_TRUE(dynamic.Dynamic());
  const std::string link = EncodeShareLink(Mission(dynamic));
  EXPECT_EQ(FormOf(Mission(dynamic)), ScenarioForm::kGenerated);
  EXPECT_LT(link.size(), 120u) << link;
  ExpectSameScenario(DecodeShareLink(link).scenario, dynamic);

  sim::Scenario edited = dynamic;
  edited.tasks.push_back({0.3, 0.4, 0.8, 0.35});  // reported at 0.35 h
  edited.losses.push_back({9, 0.6});
  edited.losses.erase(std::remove_if(edited.losses.begin(), edited.losses.end() - 1,
                                     [](const sim::Loss& l) { return l.robot == 9; }),
                      edited.losses.end() - 1);
  const std::string quantized = EncodeShareLink(Mission(edited));
  std::printf("dynamic 201-task link: %zu characters (generated: %zu)\n", quantized.size(), link.size());
  EXPECT_LT(quantized.size(), 2400u);
  const sim::Scenario back = DecodeShareLink(quantized).scenario;
  ASSERT_EQ(back.NumTasks(), 201);
  EXPECT_NEAR(back.tasks[200].releaseH, 0.35, Grid{}.DeadlineStepH());
  for (int k = 0; k < back.NumTasks(); ++k) EXPECT_LT(back.tasks[k].releaseH, back.tasks[k].deadlineH) << k;
  EXPECT_EQ(back.losses.size(), edited.losses.size());
  EXPECT_EQ(EncodeShareLink(Mission(back)), quantized) << "encoding a decoded dynamic link is exact";
  EXPECT_EQ(Decisions(back, "slack"), Decisions(DecodeShareLink(quantized).scenario, "slack"));
}

TEST(SharePolicy, SpecsThatCanAndCannotTravel) {
  SharedPolicy p = SharedPolicyFromSpec("slack");
  EXPECT_EQ(p.name, "slack");
  EXPECT_FALSE(p.IsNetwork());
  p = SharedPolicyFromSpec("am:/opt/mrta/assets/policies/am-pooled.bin,sample,t=1.5,threads=4,actions=timely");
  EXPECT_EQ(p.name, "am-pooled");
  EXPECT_EQ(p.decode, SharedPolicy::Decode::kSample);
  EXPECT_EQ(p.temperature, 1.5);
  EXPECT_EQ(p.actions, SharedPolicy::Actions::kTimely);
  EXPECT_EQ(PolicySpec(p, "assets/policies"), "am:assets/policies/am-pooled.bin,actions=timely,sample,t=1.5");
  p = SharedPolicyFromSpec("cam:cam.bin,best=8,t=0.1");
  EXPECT_EQ(PolicySpec(p, "p/"), "cam:p/cam.bin,t=0.1,best=8");
  EXPECT_EQ(SharedPolicyFromSpec(PolicySpec(p, "p")).samples, 8);
  EXPECT_EQ(PolicySpec(SharedPolicyFromSpec("cam:x/cam.bin"), "d"), "cam:d/cam.bin");
  EXPECT_EQ(PolicySpec(SharedPolicy{}, "d"), "");
  auto error = [](const std::string& spec) {
    try {
      SharedPolicyFromSpec(spec);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("cam:runs/mine/best.bin").find("only the shipped networks"), std::string::npos);
  EXPECT_NE(error("am:assets/policies/cam.bin").find("cam.bin is a cam network, not am"), std::string::npos);
  EXPECT_NE(error("cam:cam.bin,greed").find("unknown option 'greed'"), std::string::npos);
  EXPECT_NE(error("cam:cam.bin,best=0").find("best=K needs"), std::string::npos);
  EXPECT_NE(error("greedy-ish").find("not a policy a link can name"), std::string::npos);
  EXPECT_NE(WeightsFingerprint("abc"), WeightsFingerprint("abd"));
}

}  // namespace
}  // namespace mrta::share
