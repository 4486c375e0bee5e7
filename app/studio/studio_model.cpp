// [SECTION] Policies, [SECTION] Playback, [SECTION] The model, [SECTION] Share links
#include "studio_model.h"

#include <algorithm>
#include <utility>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "mrta/infer/policy.h"
#include "file_dialog.h"
#include "mrta/infer/weights.h"
#include "mrta/io/scenario_io.h"
#include "mrta/sim/generators.h"
#include "mrta/sim/numbers.h"
#include "mrta/sim/policy.h"
#include "shipped_policies.h"

namespace mrta::studio {

namespace fs = std::filesystem;

namespace {

/// Playback at 1x: one mission minute per second.
constexpr double kHoursPerSecondAt1x = 1.0 / 60.0;

/// A newer training snapshot re-plans the map at most this often.
constexpr double kWatchIntervalS = 0.5;

/// --generate GENERATOR:TASKS:UAVS:SEED, scenario `index` of the set (and those before it).
/// Each number is read whole ("abc", "1e3", "-1" are refused, naming the field); the
/// ranges are sim::Generate's.
std::vector<sim::Scenario> GenerateFromOption(const std::string& option, int index) {
  std::vector<std::string> parts;
  std::stringstream in(option);
  for (std::string part; std::getline(in, part, ':');) parts.push_back(part);
  const std::string where = "--generate " + option + ": ";
  if (parts.empty() || parts.size() > 4) throw std::invalid_argument(where + "expected GENERATOR:TASKS:UAVS:SEED");
  auto whole = [&](size_t i, const char* field, uint64_t fallback, uint64_t max) {
    if (i >= parts.size()) return fallback;
    uint64_t v = 0;
    const std::string problem = sim::ParseWholeNumber(parts[i], max, &v);
    if (!problem.empty()) throw std::invalid_argument(where + field + ": " + problem);
    return v;
  };
  sim::GeneratorSpec spec;
  spec.generator = parts[0];
  spec.tasks = static_cast<int>(whole(1, "TASKS", 200, sim::kMaxTasks));
  spec.fleet.robots = static_cast<int>(whole(2, "UAVS", 20, sim::kMaxRobots));
  spec.seed = whole(3, "SEED", 1, std::numeric_limits<uint64_t>::max());
  spec.count = std::max(1, index + 1);
  const std::string problem = sim::CheckGeneratorSpec(spec);
  if (!problem.empty()) throw std::invalid_argument(where + problem);
  return sim::Generate(spec);
}

}  // namespace

std::string NetworkSpecFor(const std::string& weightFile) {
  std::error_code ec;
  const fs::path abs = fs::absolute(weightFile, ec);
  const std::string path = ec ? weightFile : abs.lexically_normal().string();
  try {
    // Its header alone: the whole file is read (in slices, in the page) when planning.
    return std::string(infer::ModelKindName(infer::WeightFile::ReadConfig(path).kind)) + ":" + path;
  } catch (const std::exception&) {
    return "cam:" + path;  // the planner reports the file's problem
  }
}

std::string PolicySpecProblem(const std::string& spec) {
  try {
    if (infer::ParseNetworkSpec(spec) || sim::MakeClassicalPolicy(spec)) return "";
  } catch (const std::exception& e) {
    return e.what();
  }
  if (spec.size() > 4 && spec.compare(spec.size() - 4, 4, ".bin") == 0) return "";
  std::string names;
  for (const std::string& name : sim::ClassicalPolicyNames()) names += name + ", ";
  return "unknown policy '" + spec + "'; expected " + names + infer::NetworkPolicyHelp() + " or a .bin file";
}

Focus ParseFocus(const std::string& name) {
  if (name == "mission") return Focus::kMission;
  if (name == "editor") return Focus::kEditor;
  if (name == "compare") return Focus::kCompare;
  if (name == "training") return Focus::kTraining;
  return Focus::kNone;
}

// [SECTION] Policies

void PolicyList::Load(const std::string& assetsDir) {
  entries.clear();
  const std::string dir = assetsDir + "/policies/";
  for (const app::ShippedPolicy& s : app::kShippedPolicies) {
    const std::string file = dir + s.role + ".bin";
    if (fs::exists(file)) entries.push_back({s.description, NetworkSpecFor(file), true});
  }
  for (const std::string& name : sim::ClassicalPolicyNames()) entries.push_back({name, name, false});
}

MissionKind KindOf(const sim::Scenario& scenario) {
  return scenario.Dynamic() ? MissionKind::kLive : MissionKind::kStatic;
}

std::string PolicyList::DefaultSpec(MissionKind kind) const {
  auto installed = [&](const std::string& role) -> const Entry* {
    const std::string file = "/" + role + ".bin";
    for (const Entry& e : entries) {
      if (e.network && e.spec.size() > file.size() &&
          e.spec.compare(e.spec.size() - file.size(), file.size(), file) == 0) {
        return &e;
      }
    }
    return nullptr;
  };
  // The pooled networks fly any fleet size, so either is a better fallback than a
  // paper-context one.
  const char* order[2] = {"cam-pooled", "cam-live"};
  if (kind == MissionKind::kLive) std::swap(order[0], order[1]);
  for (const char* role : order) {
    if (const Entry* e = installed(role)) return e->spec;
  }
  for (const Entry& e : entries) {
    if (e.network) return e.spec;
  }
  return "slack";
}

bool PolicyList::FollowScenario(MissionKind kind) {
  if (!followsScenario) return false;
  const std::string want = DefaultSpec(kind);
  const Entry* now = current();
  if (now && now->spec == want) return false;
  const Decode keepDecode = decode;
  const int keepK = bestK;
  Select(want);
  decode = keepDecode, bestK = keepK, followsScenario = true;
  return true;
}

void PolicyList::Select(const std::string& spec) {
  // The one parser of policy specs (infer::ParseNetworkSpec, as mrta eval's): a bad
  // option, best=0 say, is refused. Best-of-K becomes the list's decoding; the entry is
  // the spec without it. A refused spec changes nothing, the following included.
  std::string base = spec;
  const std::optional<infer::NetworkSpec> parsed = infer::ParseNetworkSpec(spec);
  followsScenario = false;
  if (parsed && parsed->decode.mode == infer::DecodeOptions::Mode::kBestOf) {
    decode = Decode::kBestOf;
    bestK = parsed->decode.samples;
    infer::NetworkSpec entry = *parsed;
    entry.decode.mode = infer::DecodeOptions::Mode::kGreedy;
    base = entry.ToText();
  }
  auto find = [&](const std::string& s) {
    for (size_t i = 0; i < entries.size(); ++i) {
      if (entries[i].spec == s) {
        index = static_cast<int>(i);
        return true;
      }
    }
    return false;
  };
  if (find(base)) return;
  // A weight file or a classical name not in the list yet.
  if (base.size() > 4 && base.compare(base.size() - 4, 4, ".bin") == 0 && base.rfind("cam:", 0) != 0 &&
      base.rfind("am:", 0) != 0) {
    base = NetworkSpecFor(base);
    if (find(base)) return;
  }
  const bool network = base.rfind("cam:", 0) == 0 || base.rfind("am:", 0) == 0;
  entries.push_back({network ? fs::path(base.substr(base.find(':') + 1)).filename().string() : base, base, network});
  index = static_cast<int>(entries.size()) - 1;
}

const PolicyList::Entry* PolicyList::current() const {
  return index >= 0 && index < static_cast<int>(entries.size()) ? &entries[index] : nullptr;
}

PolicyChoice PolicyList::Current() const {
  PolicyChoice c;
  const Entry* e = current();
  if (!e) return c;
  c.spec = e->spec;
  c.label = e->label;
  if (e->network && decode == Decode::kBestOf) {
    c.spec += ",best=" + std::to_string(bestK);
    c.label += " best-of-" + std::to_string(bestK);
  }
  return c;
}

// [SECTION] Playback

void Playback::Advance(double dtS, double endH) {
  if (!playing) return;
  timeH += dtS * speed * kHoursPerSecondAt1x;
  if (timeH >= endH) timeH = endH, playing = false;
}

void Playback::Step(const Plan& plan, Direction direction) {
  const auto& ds = plan.timeline->Decisions();
  if (direction == Direction::kForward) {
    auto it = std::find_if(ds.begin(), ds.end(), [&](const sim::Decision& d) { return d.timeH > timeH + 1e-9; });
    if (it != ds.end()) timeH = it->timeH;
  } else {
    auto it = std::find_if(ds.rbegin(), ds.rend(), [&](const sim::Decision& d) { return d.timeH < timeH - 1e-9; });
    if (it != ds.rend()) timeH = it->timeH;
  }
  playing = false;
}

// [SECTION] The model

StudioModel::StudioModel(const StudioOptions& options)
    : assetsDir(options.assetsDir),
      shareBase(options.shareBase),
      ignoreMouse(options.ignoreMouse),
      recordMarkers(options.ignoreMouse || options.recordMarkers) {
  settingsDir = SettingsDir(options.settingsDir);
  settings = LoadSettings(settingsDir);
  playback.speed = static_cast<float>(settings.speed);
  if (assetsDir.empty()) {
#ifdef MRTA_ASSETS_DIR
    std::error_code ec;
    assetsDir = fs::exists("assets/policies", ec) ? "assets" : MRTA_ASSETS_DIR;
#else
    assetsDir = "assets";
#endif
  }
  policies.Load(assetsDir);
  std::string spec = !options.policy.empty() ? options.policy : settings.policy;
  if (options.policy.empty() && !spec.empty()) {
    // The remembered weight file may have moved since (or the setting is garbled): fall
    // back to the default.
    try {
      const std::optional<infer::NetworkSpec> network = infer::ParseNetworkSpec(spec);
      std::error_code ec;
      if (network && !fs::exists(network->path, ec)) spec.clear();
    } catch (const std::exception&) {
      spec.clear();
    }
  }
  const std::string fallback = policies.DefaultSpec();
  // Nothing asked for or picked (the settings keep no policy while it follows, and an
  // older file's remembered default is still the default): the default, which follows
  // the scenario; a policy asked for or picked does not.
  bool follows = spec.empty() || (options.policy.empty() && !settings.policyPicked &&
                                  (spec == fallback || spec == policies.DefaultSpec(MissionKind::kLive)));
  if (spec.empty()) spec = fallback;
  try {
    policies.Select(spec);
  } catch (const std::exception& e) {
    errorPopup = std::string("--policy: ") + e.what();
    policies.Select(fallback);
    follows = true;
  }
  policies.followsScenario = follows;
  if (!options.scenario.empty()) OpenFile(options.scenario, options.index);
  if (!options.generate.empty()) {
    try {
      doc.Load(GenerateFromOption(options.generate, options.index), options.index, "");
      structureRevision = doc.revision();
    } catch (const std::exception& e) {
      errorPopup = e.what();
    }
  }
  if (!options.open.empty()) OpenShareLink(options.open);
  policies.FollowScenario(KindOf(doc.scenario()));
  selection.tasks.assign(doc.scenario().NumTasks(), 0);
  if (options.timeH >= 0) {
    playback.timeH = options.timeH;
    playback.playing = false;
  }
  if (options.edit) tool = Tool::kAdd, focus = Focus::kEditor;
  m_improveAtStart = options.improve;
  if (!options.panel.empty()) focus = ParseFocus(options.panel);
}

void StudioModel::BeginFrame(double now) {
  ++frames;
  nowS = now;
  auto latest = planner.Latest();
  if (latest && latest != plan) plan = latest;
  if (const ImprovedPlan* best = improver.Latest()) improved = *best;
  if (m_improveAtStart && plan && plan->request == requestId && !planner.Busy()) {
    m_improveAtStart = false;
    StartImproving();
  }
  // The trainer's newest snapshot replaces the plan, at most twice a second.
  if (training.watching && training.snapshot && training.version != m_watchedVersion &&
      nowS - m_watchedAtS > kWatchIntervalS && !planner.Busy()) {
    Replan(Pinned::kKeep);
  }
}

void StudioModel::StartImproving() {
  const std::string problem = improver.Start(doc.scenario(), rules, policies.Current(), seed, doc.revision());
  if (!problem.empty()) {
    Refuse("Improve plan: " + problem);
    return;
  }
  improved.reset();
  pinned.reset();
  Note("Improving the plan with " + policies.Current().Label());
}

void StudioModel::StopImproving() { improver.Stop(); }

void StudioModel::DropImproved() {
  improver.Stop();
  improver.Clear();
  improved.reset();
}

void StudioModel::Replan(Pinned keep) {
  DropImproved();
  PolicyChoice choice = policies.Current();
  if (training.watching) {
    const auto& snap = training.snapshot;
    const sim::Scenario& sc = doc.scenario();
    // A paper-context snapshot flies only its own fleet size.
    if (snap && (snap->config().context == infer::ContextKind::kPooled || snap->config().robots == sc.fleet.robots)) {
      choice.network = snap;
      choice.spec.clear();
      if (policies.decode == Decode::kBestOf) {
        choice.decode.mode = infer::DecodeOptions::Mode::kBestOf;
        choice.decode.samples = policies.bestK;
      }
      choice.label = "training snapshot";
      m_watchedVersion = training.version;
      m_watchedAtS = nowS;
    }
  }
  requestId = planner.Request(doc.scenario(), rules, choice, seed, doc.revision());
  requestPolicy = choice.Label();
  if (keep == Pinned::kDrop) pinned.reset();
}

const Plan* StudioModel::ShownPlan() const {
  if (!pinned && improved && improved->plan->revision == doc.revision() &&
      improved->plan->problem->NumTasks() == doc.scenario().NumTasks()) {
    return improved->plan.get();
  }
  const Plan* p = RawPlan();
  if (!p || !p->error.empty() || !p->problem) return nullptr;
  if (p->problem->NumTasks() != doc.scenario().NumTasks()) return nullptr;
  // Plans of an earlier scenario (another file, dataset entry, generated set; tasks added,
  // deleted, undone) are hidden; after a move or a fleet edit the last plan stays until
  // the re-plan arrives.
  if (p->revision < structureRevision) return nullptr;
  return p;
}

void StudioModel::Refuse(const std::string& text) {
  message = text;
  messageIsError = true;
  messageAtS = nowS;
}

void StudioModel::Note(const std::string& text) {
  message = text;
  messageIsError = false;
  messageAtS = nowS;
}

void StudioModel::Edit(const sim::Scenario& edited, const std::string& what, const std::string& mergeKey) {
  // Adding or deleting tasks renumbers them: older plans no longer describe the scenario.
  const bool structural = edited.NumTasks() != doc.scenario().NumTasks();
  const std::string problem = doc.Apply(edited, what, mergeKey);
  if (!problem.empty()) {
    Refuse("Refused (" + what + "): " + problem);
    return;
  }
  Note(what);
  selection.tasks.resize(doc.scenario().NumTasks(), 0);
  if (structural) structureRevision = doc.revision();
  Replan();
}

void StudioModel::ScenarioReplaced() {
  DropImproved();
  structureRevision = doc.revision();
  selection.tasks.assign(doc.scenario().NumTasks(), 0);
}

std::string StudioModel::ScenarioOpened() {
  ScenarioReplaced();
  if (!policies.FollowScenario(KindOf(doc.scenario()))) return "";
  const PolicyList::Entry* e = policies.current();
  const std::string file = e ? fs::path(e->spec.substr(e->spec.find(':') + 1)).filename().string() : "";
  std::string note = "flying " + file + ", the default for " + (doc.scenario().Dynamic() ? "live" : "static") + " missions";
  Note(note);
  return note;
}

void StudioModel::OpenFile(const std::string& path, int index) {
  try {
    io::ScenarioFile file = io::LoadScenarios(path);
    if (index < 0 || index >= static_cast<int>(file.scenarios.size())) {
      throw std::runtime_error(path + ": scenario " + std::to_string(index) + " requested, the file holds " +
                               std::to_string(file.scenarios.size()));
    }
    doc.Load(std::move(file.scenarios), index, path);
    settings.AddRecent(path);
    const std::string followed = ScenarioOpened();
    selection.depot = false;
    mapRequests.fit = true;
    playback.timeH = 0;
    Note("Opened " + path + (file.warnings.empty() ? "" : " (" + file.warnings.front() + ")") +
         (followed.empty() ? "" : "; " + followed));
    Replan();
  } catch (const std::exception& e) {
    errorPopup = e.what();
  }
}

void StudioModel::SaveFile(const std::string& path) {
  try {
    doc.Save(path);
    settings.AddRecent(path);
    OfferSavedFile(path);
    Note("Saved " + path);
  } catch (const std::exception& e) {
    errorPopup = e.what();
  }
}

void StudioModel::UndoRedo(History which) {
  if (which == History::kRedo ? !doc.CanRedo() : !doc.CanUndo()) return;
  if (which == History::kRedo) doc.Redo();
  else doc.Undo();
  ScenarioReplaced();
  selection.depot = false;
  Replan();
}

void StudioModel::DeleteSelected() {
  sim::Scenario s = doc.scenario();
  std::vector<sim::Task> kept;
  for (int i = 0; i < s.NumTasks(); ++i) {
    if (!selection.tasks[i]) kept.push_back(s.tasks[i]);
  }
  if (kept.size() == s.tasks.size()) return;
  const size_t removed = s.tasks.size() - kept.size();
  s.tasks = std::move(kept);
  Edit(s, "delete " + std::to_string(removed) + " task(s)");
  selection.tasks.assign(doc.scenario().NumTasks(), 0);
}

namespace {

/// A mission time for status messages: "0.2500 h".
std::string HoursText(double h) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4f h", h);
  return text;
}

}  // namespace

void StudioModel::ReportVictimNow(double xKm, double yKm) {
  const double t = playback.timeH;
  sim::Scenario s = doc.scenario();
  sim::Task task{xKm, yKm, t + newTaskDeadlineH};
  task.releaseH = t;
  s.tasks.push_back(task);
  Edit(s, "a victim reported at " + HoursText(t));
  selection.tasks.assign(doc.scenario().NumTasks(), 0);
  if (doc.scenario().NumTasks() == s.NumTasks()) selection.tasks.back() = 1;
}

void StudioModel::LoseUavNow(int robot) {
  const double t = playback.timeH;
  sim::Scenario s = doc.scenario();
  for (const sim::Loss& l : s.losses) {
    if (l.robot == robot) {
      Refuse("Refused (lose UAV " + std::to_string(robot) + "): it is lost at " + HoursText(l.timeH) + " already");
      return;
    }
  }
  s.losses.push_back({robot, t});
  Edit(s, "UAV " + std::to_string(robot) + " lost at " + HoursText(t));
}

std::string StudioModel::DefaultSaveName() const {
  if (!doc.path().empty()) return doc.path();
  return doc.dataset().size() > 1 ? "scenarios.jsonl" : "scenario.json";
}

void StudioModel::SaveSettingsNow() {
  settings.speed = playback.speed;
  if (const PolicyList::Entry* e = policies.current()) {
    settings.policy = policies.followsScenario ? "" : e->spec;
    settings.policyPicked = !policies.followsScenario;
  }
  mrta::studio::SaveSettings(settingsDir, settings);
}

// [SECTION] Share links

namespace {

/// The shipped weight file of a link's network here, and the policies folder as the
/// policy list names it (absolute, normalised: NetworkSpecFor's form).
std::string PoliciesDir(const std::string& assetsDir) {
  std::error_code ec;
  const fs::path abs = fs::absolute(assetsDir + "/policies", ec);
  return ec ? assetsDir + "/policies" : abs.lexically_normal().string();
}

/// The share-link fingerprint of a weight file, 0 if it cannot be read.
uint32_t FingerprintOf(const std::string& path) {
  try {
    return share::WeightFileFingerprint(path);
  } catch (const std::exception&) {
    return 0;
  }
}

}  // namespace

bool StudioModel::OpenShareLink(const std::string& link) {
  share::SharedMission m;
  try {
    m = share::DecodeShareLink(link);
  } catch (const std::exception& e) {
    errorPopup = e.what();
    return false;
  }
  doc.Load({m.scenario}, 0, "");
  const std::string followed = ScenarioOpened();  // a link that names a policy installed here overrides it
  selection.depot = false;
  rules = m.rules;
  seed = m.seed;
  m_linkDatasetSize = m.datasetSize;
  std::string note = "Opened a share link: " + (m.scenario.name.empty() ? "(unnamed)" : m.scenario.name);
  if (!m.policy.name.empty()) {
    const std::string dir = PoliciesDir(assetsDir);
    const std::string file = dir + "/" + m.policy.name + ".bin";
    if (m.policy.IsNetwork() && !fs::exists(file)) {
      note += "; its policy " + m.policy.name + " is not installed here (" + file + ")";
    } else {
      policies.decode = Decode::kGreedy;  // a ",best=K" in the spec sets it again
      policies.Select(share::PolicySpec(m.policy, dir));
      if (m.policy.weightsFingerprint != 0 && FingerprintOf(file) != m.policy.weightsFingerprint) {
        note += "; made with other " + m.policy.name + " weights than these: decisions may differ";
      }
    }
  }
  if (!followed.empty() && policies.followsScenario) note += "; " + followed;
  playback.timeH = m.timeH.value_or(0);
  playback.playing = !m.timeH;
  mapRequests.fit = true;
  mapRequests.view = m.view;
  Note(note);
  Replan();
  return true;
}

std::string StudioModel::ShareLink(std::string* summary) const {
  share::SharedMission m;
  m.scenario = doc.scenario();
  // An authors scenario's set size: the dataset's, or the link's it came from.
  m.datasetSize = doc.dataset().size() > 1 ? static_cast<int>(doc.dataset().size()) : m_linkDatasetSize;
  m.rules = rules;
  m.seed = seed;
  m.timeH = playback.timeH;
  m.view = shownView;
  std::string leftOut;
  const PolicyChoice choice = policies.Current();
  if (training.watching && training.snapshot) {
    leftOut = "; without its policy (a training snapshot cannot travel in a link)";
  } else {
    try {
      m.policy = share::SharedPolicyFromSpec(choice.spec);
      if (m.policy.IsNetwork()) m.policy.weightsFingerprint = FingerprintOf(share::WeightFileOf(choice.spec));
    } catch (const std::exception&) {
      leftOut = "; without its policy (only the shipped networks and the classical policies can travel in a link)";
    }
  }
  try {
    const std::string link = shareBase + share::EncodeShareLink(m);
    const bool exact = share::FormOf(m) == share::ScenarioForm::kGenerated;
    *summary = "Copied a share link (" + std::to_string(link.size()) + " characters, " +
               (exact ? "the generated scenario" : "positions and deadlines rounded to the link's grid") + ")" + leftOut;
    return link;
  } catch (const std::exception& e) {
    *summary = e.what();
    return "";
  }
}

}  // namespace mrta::studio
