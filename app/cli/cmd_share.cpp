// mrta share: a share link for one scenario of a file with a policy (docs/share-links.md),
// and back: --decode writes the link's scenario and prints the rest of what it says.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/common.h"
#include "cli_options.h"
#include "mrta/io/scenario_io.h"
#include "mrta/sim/evaluate.h"
#include "share/share_link.h"

namespace mrta::cli {

namespace {

struct ShareOptions {
  std::string data;
  int index = 0;
  std::string policy;
  double timeH = -1;
  std::string view;  // "X,Y,ZOOM"
  std::string rules = "paper";
  uint64_t seed = 1;
  std::string base = "index.html";
  std::string decode;
  std::string out;
  std::string policiesDir = "assets/policies";
  int gridBits = 0;  // 0 = automatic
};

/// The decisions of `policySpec` flying `scenario` on the link's stream (seed, 0), as the
/// studio flies it and `mrta eval --seed` flies a one-scenario file.
std::vector<sim::Decision> Fly(const sim::Scenario& scenario, const std::string& policySpec, sim::RuleSet rules,
                               uint64_t seed, sim::Outcome* outcome) {
  sim::Mission mission(std::make_shared<const sim::Problem>(scenario, rules));
  const std::unique_ptr<sim::Policy> policy = MakePolicy(policySpec);
  sim::Rng rng = sim::Rng::ForStream(seed, 0);
  *outcome = sim::FlyMission(mission, *policy, rng);
  return mission.Decisions();
}

/// A mission flown: its decisions and outcome.
struct Flight {
  std::vector<sim::Decision> decisions;
  sim::Outcome outcome;
};

Flight FlyLinkStream(const sim::Scenario& scenario, const std::string& policySpec, const share::SharedMission& m) {
  Flight f;
  f.decisions = Fly(scenario, policySpec, m.rules, m.seed, &f.outcome);
  return f;
}

/// How many leading decisions two flights share.
size_t SharedPrefix(const Flight& a, const Flight& b) {
  size_t n = 0;
  while (n < a.decisions.size() && n < b.decisions.size() && a.decisions[n].robot == b.decisions[n].robot &&
         a.decisions[n].node == b.decisions[n].node) {
    ++n;
  }
  return n;
}

bool SameFlight(const Flight& a, const Flight& b) {
  return SharedPrefix(a, b) == a.decisions.size() && a.decisions.size() == b.decisions.size();
}

/// Links up to this long travel everywhere (chat tools, mail, browsers' address bars): the
/// automatic grid refines only within it.
constexpr size_t kPortableLinkChars = 2000;

/// The link of `m` on a grid: `--grid-bits`, else the default one or, if the policy flies
/// other decisions on it than on the file's scenario, the first finer one on which it flies
/// the same, if the link stays portable. Reports the rounding and its effect on stderr.
std::string QuantizedLink(share::SharedMission m, const ShareOptions& opt) {
  const Flight onFile = FlyLinkStream(m.scenario, opt.policy, m);
  // The default (or forced) grid; automatically, a finer one only if it keeps the decisions.
  m.grid.bits = opt.gridBits > 0 ? opt.gridBits : share::kDefaultGridBits;
  std::string link = opt.base + share::EncodeShareLink(m);
  share::SharedMission back = share::DecodeShareLink(link);
  Flight onLink = FlyLinkStream(back.scenario, opt.policy, m);
  for (int bits = m.grid.bits + 1; opt.gridBits == 0 && !SameFlight(onFile, onLink) && bits <= share::kMaxGridBits; ++bits) {
    share::SharedMission finer = m;
    finer.grid.bits = bits;
    const std::string candidate = opt.base + share::EncodeShareLink(finer);
    if (candidate.size() > kPortableLinkChars) break;
    const share::SharedMission candidateBack = share::DecodeShareLink(candidate);
    const Flight candidateFlight = FlyLinkStream(candidateBack.scenario, opt.policy, m);
    if (SameFlight(onFile, candidateFlight)) link = candidate, back = candidateBack, onLink = candidateFlight;
  }
  double moveKm = std::max(std::abs(m.scenario.depotX - back.scenario.depotX), std::abs(m.scenario.depotY - back.scenario.depotY));
  double shiftH = 0;
  for (int i = 0; i < m.scenario.NumTasks(); ++i) {
    const sim::Task &a = m.scenario.tasks[i], &b = back.scenario.tasks[i];
    moveKm = std::max({moveKm, std::abs(a.x - b.x), std::abs(a.y - b.y)});
    shiftH = std::max(shiftH, std::abs(a.deadlineH - b.deadlineH));
  }
  std::fprintf(stderr, "mrta share: quantized on a %d-bit grid: positions moved by at most %.3g m, deadlines by at most %.3g ms\n",
               back.grid.bits, moveKm * 1000, shiftH * 3.6e6);
  if (SameFlight(onFile, onLink)) {
    std::fprintf(stderr, "mrta share: the rounding changes none of the %zu decisions of %s (cost %.6g)\n",
                 onLink.decisions.size(), opt.policy.c_str(), onLink.outcome.cost);
  } else {
    std::fprintf(stderr,
                 "mrta share: warning: the rounding changes the decisions of %s from decision %zu on (%zu decisions, "
                 "cost %.6g, on the file's scenario; %zu, cost %.6g, on the link's, which is the mission it shows)%s\n",
                 opt.policy.c_str(), SharedPrefix(onFile, onLink) + 1, onFile.decisions.size(), onFile.outcome.cost,
                 onLink.decisions.size(), onLink.outcome.cost,
                 opt.gridBits > 0 ? "" : "; no finer grid keeps them within 2,000 characters (--grid-bits N forces one)");
  }
  return link;
}

void MakeLink(const ShareOptions& opt) {
  if (opt.base.find('#') != std::string::npos) throw std::invalid_argument("--base must not hold a '#': the link adds its own");
  if (opt.policy.empty()) throw std::invalid_argument("--policy is required with --data");
  const io::ScenarioFile file = io::LoadScenarios(opt.data);
  if (opt.index < 0 || opt.index >= static_cast<int>(file.scenarios.size())) {
    throw std::invalid_argument("--index " + std::to_string(opt.index) + ": " + opt.data + " holds " +
                                std::to_string(file.scenarios.size()) + " scenarios");
  }
  share::SharedMission m;
  m.scenario = file.scenarios[opt.index];
  m.datasetSize = static_cast<int>(file.scenarios.size());
  m.rules = ParseRules(opt.rules);
  m.seed = opt.seed;
  m.policy = share::SharedPolicyFromSpec(opt.policy);
  MakePolicy(opt.policy);  // the spec must fly (its weight file exists and is of its kind)
  if (m.policy.IsNetwork()) m.policy.weightsFingerprint = share::WeightFileFingerprint(share::WeightFileOf(opt.policy));
  if (opt.timeH >= 0) m.timeH = opt.timeH;
  if (!opt.view.empty()) {
    share::SharedView v;
    char tail = 0;
    if (std::sscanf(opt.view.c_str(), "%lf,%lf,%lf%c", &v.centerXKm, &v.centerYKm, &v.zoom, &tail) != 3) {
      throw std::invalid_argument("--view: expected X,Y,ZOOM (km, km, 1 = the whole area), got '" + opt.view + "'");
    }
    m.view = v;
  }
  const bool generated = share::FormOf(m) == share::ScenarioForm::kGenerated;
  const std::string link = generated ? opt.base + share::EncodeShareLink(m) : QuantizedLink(m, opt);
  std::printf("%s\n", link.c_str());
  std::fprintf(stderr, "mrta share: %s, %d tasks, %zu characters; %s\n", m.scenario.name.c_str(), m.scenario.NumTasks(),
               link.size(), generated ? "a generator reference: exact" : "quantized values");
}

void ReadLink(const ShareOptions& opt) {
  const share::SharedMission m = share::DecodeShareLink(opt.decode);
  const sim::Scenario& s = m.scenario;
  const bool generated = share::FormOf(m) == share::ScenarioForm::kGenerated;
  const std::string spec = share::PolicySpec(m.policy, opt.policiesDir);
  // The scenario is never written onto the weight file the link's policy reads here.
  const std::string overwrite = mrta::app::OutputOverInput({{"-o", opt.out}}, {{"--policies", share::WeightFileOf(spec)}});
  if (!overwrite.empty()) throw std::invalid_argument(overwrite);
  if (!opt.out.empty()) io::SaveScenarios(opt.out, {s});
  std::printf("scenario: %s (%d tasks, %d UAVs, %g x %g km; %s)%s%s\n", s.name.empty() ? "(unnamed)" : s.name.c_str(),
              s.NumTasks(), s.fleet.robots, s.widthKm, s.heightKm,
              generated ? "a generator reference, exact" : "quantized values", opt.out.empty() ? "" : " -> ",
              opt.out.c_str());
  std::printf("rules: %s\nseed: %llu\n", sim::RuleSetName(m.rules), static_cast<unsigned long long>(m.seed));
  std::printf("policy: %s\n", spec.empty() ? "(none: the opener's choice)" : spec.c_str());
  if (m.timeH) std::printf("time: %.9g h\n", *m.timeH);
  if (m.view) std::printf("view: centre %.6g, %.6g km, zoom %.4g\n", m.view->centerXKm, m.view->centerYKm, m.view->zoom);
  // The link names a shipped network; say so if the file here is not the one it was made with.
  if (m.policy.IsNetwork() && m.policy.weightsFingerprint != 0) {
    const std::string path = share::WeightFileOf(spec);
    try {
      const uint32_t here = share::WeightFileFingerprint(path);
      if (here != m.policy.weightsFingerprint) {
        std::fprintf(stderr, "mrta share: warning: %s is not the file the link was made with (fingerprint %08x, "
                     "the link's %08x): its decisions may differ\n", path.c_str(), here, m.policy.weightsFingerprint);
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "mrta share: warning: %s (--policies DIR: where the shipped networks are)\n", e.what());
    }
  }
}

}  // namespace

void RegisterShare(CLI::App& app) {
  auto opt = std::make_shared<ShareOptions>();
  CLI::App* cmd = app.add_subcommand("share", "Make a share link for a mission, or read one (docs/share-links.md)");
  CLI::Option* data = cmd->add_option("--data,-d", opt->data, "scenario file (.jsonl or .json)")->check(CLI::ExistingFile);
  cmd->add_option("--index,-i", opt->index, "scenario of the file (0-based)")->check(mrta::app::AtLeast(0))->capture_default_str();
  cmd->add_option("--policy,-p", opt->policy, "policy: a classical one or a shipped network (cam:assets/policies/cam.bin"
                                              "[,best=K,t=T,sample]; cam, am, cam-pooled, am-pooled, cam-live)");
  cmd->add_option("--time", opt->timeH, "playback time the link opens at, paused (hours)")->check(mrta::app::AtLeast(0));
  cmd->add_option("--view", opt->view, "map view: X,Y,ZOOM (centre in km, zoom 1 = the whole area)");
  cmd->add_option("--rules", opt->rules, "paper | authors-code")->capture_default_str();
  cmd->add_option("--seed", opt->seed, "the mission's random stream (stochastic policies)")->capture_default_str();
  cmd->add_option("--grid-bits", opt->gridBits,
                  "grid of an edited scenario, 12 ... 26 bits (default: 16, or the first finer one on which the policy "
                  "flies the file's decisions, within 2,000 characters)")
      ->check(mrta::app::Within(share::kMinGridBits, share::kMaxGridBits));
  cmd->add_option("--base", opt->base, "the page the link opens (its address without '#')")->capture_default_str();
  CLI::Option* decode = cmd->add_option("--decode", opt->decode, "read this link (or its fragment) instead");
  cmd->add_option("-o,--out", opt->out, "--decode: write the link's scenario here (.json or .jsonl; - for standard output)")
      ->check(mrta::app::NonEmptyPath());
  cmd->add_option("--policies", opt->policiesDir, "--decode: where the shipped networks are")->capture_default_str();
  data->excludes(decode);
  cmd->callback([opt, data, decode]() {
    if (data->count() == 0 && decode->count() == 0) {
      throw std::invalid_argument("mrta share needs --data FILE (make a link) or --decode LINK (read one)");
    }
    if (decode->count() > 0) ReadLink(*opt);
    else MakeLink(*opt);
  });
}

}  // namespace mrta::cli
