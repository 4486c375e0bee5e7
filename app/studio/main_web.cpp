// mrta-studio.js: the studio in a web page. The same studio, panels and loop steps as
// the desktop's main.cpp (input, frame, render, job slices), driven by the browser's
// animation frames through emscripten_set_main_loop instead of a while loop, and with
// jobs run inside the frame (live/job_frames.cpp) since the page has no threads. The page
// (web/site/) loads the policies and the font into the in-memory file system first, then
// talks to the studio through the exported mrta_* functions below.
//
// Options come as "name=value" arguments (the page passes its URL's query):
// scenario=PATH (in the in-memory file system: an exported demo's), index=I,
// generate=GEN:TASKS:UAVS:SEED, policy=SPEC, time=H, speed=S, panel=NAME, edit=1,
// compare=1 (run the policy comparison at start), and from the page itself share-base=URL
// (its own address without '#': what share links link to).
#include <emscripten.h>
#include <imgui.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "live/job.h"
#include "mrta/infer/policy.h"
#include "mrta/sim/generators.h"
#include "mrta/train/metrics.h"
#include "network_cache.h"
#include "platform/platform.h"
#include "studio.h"
#include "studio_json.h"

namespace {

namespace studio = mrta::studio;

/// The frame time the loop aims at (ms): jobs get what the UI leaves of it, at least
/// kMinJobBudgetMs, and overrun it by at most one slice (a few ms, plus one step of a
/// policy's Begin: an encoder block of rows, a weight file read). When the browser
/// draws slower than every kSlowIntervalMs (a software renderer, a busy machine), the
/// main thread waits between frames anyway: jobs may then fill a frame up to
/// kSlowFrameTargetMs, which leaves room for that overrun under the 50 ms that keeps the
/// page responsive.
constexpr double kFrameTargetMs = 14;
constexpr double kSlowIntervalMs = 40;
constexpr double kSlowFrameTargetMs = 25;
constexpr double kMinJobBudgetMs = 2;
/// Frame times kept for mrta_frame_stats().
constexpr size_t kFrameTimesKept = 4096;

struct Page {
  std::unique_ptr<studio::Platform> platform;
  std::unique_ptr<studio::Studio> studio;
  std::vector<double> frameMs;  // the main thread's time per frame, oldest first
  std::vector<double> jobsMs;   // of which in job slices (RunJobSlices), one per frame
  std::vector<double> sliceMs;  // the longest job slice of each frame
  std::string reply;            // what the last mrta_* call returned (valid until the next)
  bool planShown = false;       // a frame has shown the first plan
  double lastFrameStart = 0;    // emscripten_get_now() at the start of the last frame
};

/// The page's studio; lives until the page goes (the runtime never exits).
Page& ThePage() {
  static Page page;
  return page;
}

/// Reads "name=value" arguments into the studio's options.
studio::StudioOptions ParseOptions(int argc, char** argv, double* speed) {
  studio::StudioOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const size_t eq = arg.find('=');
    const std::string key = arg.substr(0, eq), value = eq == std::string::npos ? "1" : arg.substr(eq + 1);
    if (key == "scenario") options.scenario = value;
    else if (key == "index") options.index = std::atoi(value.c_str());
    else if (key == "generate") options.generate = value;
    else if (key == "policy") options.policy = value;
    else if (key == "time") options.timeH = std::atof(value.c_str());
    else if (key == "speed") *speed = std::atof(value.c_str());
    else if (key == "panel") options.panel = value;
    else if (key == "edit") options.edit = value != "0";
    else if (key == "compare") options.compare = value != "0";
    else if (key == "improve") options.improve = value != "0";
    else if (key == "share-base") options.shareBase = value;
    else std::fprintf(stderr, "mrta-studio: ignoring unknown option '%s'\n", arg.c_str());
  }
  return options;
}

/// One turn of the loop: input, the studio's frame, render, then jobs in what is left.
void Frame() {
  Page& page = ThePage();
  const double t0 = emscripten_get_now();
  page.platform->PollEvents();
  page.platform->NewFrame();
  page.studio->BuildFrame();
  page.platform->Render(ImGui::GetDrawData());
  const double target = t0 - page.lastFrameStart > kSlowIntervalMs ? kSlowFrameTargetMs : kFrameTargetMs;
  page.lastFrameStart = t0;
  const double jobsStart = emscripten_get_now();
  const double longestSlice = studio::RunJobSlices(std::max(kMinJobBudgetMs, target - (jobsStart - t0)));
  const double end = emscripten_get_now();
  if (page.frameMs.size() == kFrameTimesKept) {
    page.frameMs.erase(page.frameMs.begin());
    page.jobsMs.erase(page.jobsMs.begin());
    page.sliceMs.erase(page.sliceMs.begin());
  }
  page.frameMs.push_back(end - t0);
  page.jobsMs.push_back(end - jobsStart);
  page.sliceMs.push_back(longestSlice);
  // The page notes when the first frame, and the first frame with the mission planned,
  // were drawn (the time-to-first-frame figure).
  if (!page.planShown) {
    const studio::StudioModel& model = page.studio->model();
    page.planShown = model.ShownPlan() && model.ShownPlan()->request == model.requestId;
    EM_ASM({ if (Module.mrtaPage) Module.mrtaPage.frameDrawn($0); }, page.planShown ? 1 : 0);
  }
}

/// What a file dropped on the page (or opened with the page's own button) is for.
studio::FilePurpose GuessPurpose(const std::string& path) {
  const size_t dot = path.rfind('.');
  const std::string ext = dot == std::string::npos ? "" : path.substr(dot);
  if (ext == ".bin") return studio::FilePurpose::kWeights;
  // A run's metrics.jsonl is JSON Lines too: told apart by its first line.
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line) && line.find_first_not_of(" \t\r") == std::string::npos) {
  }
  mrta::train::Metric metric;
  if (mrta::train::ParseMetric(line, &metric)) return studio::FilePurpose::kMetrics;
  return studio::FilePurpose::kOpen;
}

/// Flies a small mission (30 tasks, 20 UAVs: the paper-context networks' fleet) with
/// each network of `policies`, behind the page's loading cover. The browser compiles a
/// wasm function when it is first called: the first encoding and the first decisions of
/// a page otherwise pay for that inside a job slice (on flood 1,000 / 50, the pooled CAM's
/// precomputation 36.7 ms and first decision 33 ms, against 2 and 8 ms afterwards).
void WarmUp(const studio::PolicyList& policies) {
  mrta::sim::GeneratorSpec spec;
  spec.tasks = 30;
  spec.count = 1;
  spec.fleet.robots = 20;
  const mrta::sim::Scenario scenario = mrta::sim::GeneratePaper(spec)[0];
  for (const studio::PolicyList::Entry& entry : policies.entries) {
    if (!entry.network) continue;
    studio::PolicyChoice choice;
    choice.spec = entry.spec;
    studio::FlyPlan(scenario, mrta::sim::RuleSet::kPaper, choice, 1);  // a failure is the plan's
  }
}

const char* Reply(std::string text) {
  ThePage().reply = std::move(text);
  return ThePage().reply.c_str();
}

}  // namespace

extern "C" {

/// window.mrta.state(): what is on screen (studio_json.h).
EMSCRIPTEN_KEEPALIVE const char* mrta_state() { return Reply(studio::StateJson(*ThePage().studio)); }

/// window.mrta.view(): what the last frame drew where (the desktop's screenshot sidecar).
EMSCRIPTEN_KEEPALIVE const char* mrta_view() { return Reply(studio::SidecarJson(*ThePage().studio)); }

/// Opens a file the page wrote into the in-memory file system (dropped or picked with the
/// page's button): a scenario (.json, .jsonl), a weight file (.bin) or a run's metrics.
EMSCRIPTEN_KEEPALIVE void mrta_open_file(const char* path) {
  ThePage().studio->UseChosenFile({GuessPurpose(path), path});
}

/// Chooses a policy by spec ("slack", "cam:/assets/policies/cam.bin", ...) and re-plans.
EMSCRIPTEN_KEEPALIVE void mrta_set_policy(const char* spec) { ThePage().studio->SelectPolicy(spec); }

/// Opens the page's location.hash (on load and on every hashchange): "" once opened, else
/// the message of a bad link (also in the problem popup; the scenario stays).
EMSCRIPTEN_KEEPALIVE const char* mrta_open_link(const char* hash) {
  studio::Studio& s = *ThePage().studio;
  return Reply(s.OpenShareLink(hash) ? "" : s.model().errorPopup);
}

/// A link to what is on screen, as JSON {"link", "summary"}: the link ("" if the scenario
/// cannot travel in one) and what it holds or leaves out, or why there is none.
EMSCRIPTEN_KEEPALIVE const char* mrta_share_link() {
  std::string summary;
  const std::string link = ThePage().studio->model().ShareLink(&summary);
  return Reply(nlohmann::json{{"link", link}, {"summary", summary}}.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}

/// The main thread's time per frame so far, measured inside the frame (JSON: frames,
/// median, p90, max ms, of the longest frame the ms in job slices, `max_jobs_ms`, and the
/// longest single job slice of any frame, `max_slice_ms`); `reset` != 0 starts anew.
EMSCRIPTEN_KEEPALIVE const char* mrta_frame_stats(int reset) {
  Page& page = ThePage();
  std::vector<double> ms = page.frameMs;
  const auto longest = std::max_element(page.frameMs.begin(), page.frameMs.end());
  const double longestJobs = longest == page.frameMs.end() ? 0.0 : page.jobsMs[longest - page.frameMs.begin()];
  const double longestSlice = page.sliceMs.empty() ? 0.0 : *std::max_element(page.sliceMs.begin(), page.sliceMs.end());
  if (reset) page.frameMs.clear(), page.jobsMs.clear(), page.sliceMs.clear();
  std::sort(ms.begin(), ms.end());
  auto at = [&](double q) { return ms.empty() ? 0.0 : ms[static_cast<size_t>(q * (ms.size() - 1))]; };
  char buf[240];
  std::snprintf(buf, sizeof buf,
                "{\"frames\":%zu,\"median_ms\":%.3f,\"p90_ms\":%.3f,\"max_ms\":%.3f,\"max_jobs_ms\":%.3f,"
                "\"max_slice_ms\":%.3f}",
                ms.size(), at(0.5), at(0.9), ms.empty() ? 0.0 : ms.back(), longestJobs, longestSlice);
  return Reply(buf);
}

/// A benchmark's probe, not a user's (bench_web.mjs): flies the map's scenario with
/// `spec` `repeats` times in one call, outside the frames (nothing is drawn meanwhile),
/// and returns the median wall time of one plan in ms, as text ("" if it fails).
EMSCRIPTEN_KEEPALIVE const char* mrta_time_plan(const char* spec, int repeats) {
  const studio::StudioModel& model = ThePage().studio->model();
  studio::PolicyChoice choice;
  choice.spec = spec;
  std::vector<double> ms;
  try {
    for (int i = 0; i < std::max(1, repeats); ++i) {
      const double t0 = emscripten_get_now();
      studio::FlyPlan(model.doc.scenario(), model.rules, choice, model.seed);
      ms.push_back(emscripten_get_now() - t0);
    }
  } catch (const std::exception&) {
    return Reply("");
  }
  std::sort(ms.begin(), ms.end());
  return Reply(std::to_string(ms[(ms.size() - 1) / 2]));
}

}  // extern "C"

int main(int argc, char** argv) {
  double speed = 0;
  studio::StudioOptions options = ParseOptions(argc, argv, &speed);
  options.assetsDir = "/assets";       // the page's loader puts the shipped policies here
  options.settingsDir = "/settings";   // in memory: the page starts afresh each time
  options.recordMarkers = true;        // window.mrta.view() lists them
  std::string error;
  Page& page = ThePage();
  page.platform = studio::Platform::Open(studio::WindowOptions{}, &error);
  if (!page.platform) {
    std::fprintf(stderr, "mrta-studio: error: %s\n", error.c_str());
    EM_ASM({ if (Module.mrtaPage) Module.mrtaPage.fatal(UTF8ToString($0)); }, error.c_str());
    return 1;
  }
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  page.studio = std::make_unique<studio::Studio>(options);
  // The shipped networks are read now, behind the page's loading cover: reading a weight
  // file (checksum, parse, checks: each a single pass of code running for the first time,
  // not yet optimised by the browser) takes up to about 60 ms for an AM, more than a
  // frame may; after this the jobs find them in the cache.
  for (const studio::PolicyList::Entry& entry : page.studio->model().policies.entries) {
    try {
      if (const std::optional<mrta::infer::NetworkSpec> spec = mrta::infer::ParseNetworkSpec(entry.spec)) {
        studio::CachedNetwork(*spec);
      }
    } catch (const std::exception&) {
      // A file that cannot be read says so when it is chosen.
    }
  }
  WarmUp(page.studio->model().policies);
  page.platform->LoadFont(page.studio->model().settings.fontSize);
  page.platform->InitImGui();
  if (speed > 0) page.studio->Play(speed);
  EM_ASM({ if (Module.mrtaPage) Module.mrtaPage.started(); });
  // The browser calls Frame() before each repaint; main returns, the page lives on.
  emscripten_set_main_loop(Frame, 0, false);
  return 0;
}
