// The policies a link may name, and the translation from and to the policy specs of
// `mrta` and the studio ("cam:assets/policies/cam-pooled.bin,best=16,t=0.5", "slack").
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <stdexcept>

#include "mrta/infer/policy.h"
#include "mrta/sim/files.h"
#include "mrta/sim/policy.h"
#include "share/share_link.h"
#include "shipped_policies.h"

namespace mrta::share {

namespace {

[[noreturn]] void BadSpec(const std::string& spec, const std::string& why) {
  throw std::invalid_argument("share link: policy '" + spec + "': " + why);
}

/// "cam" for cam, cam-pooled and cam-live, "am" for am and am-pooled: the spec prefix of a shipped role.
std::string KindOf(const std::string& role) { return role.substr(0, role.find('-')); }

std::string ShippedList() {
  std::string list;
  for (const app::ShippedPolicy& s : app::kShippedPolicies) list += (list.empty() ? "" : ", ") + std::string(s.role);
  return list;
}

/// The fewest significant digits that read back as `v` ("0.5", not "0.50000000000000000").
std::string ShortestDigits(double v) {
  char text[32];
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(text, sizeof text, "%.*g", digits, v);
    if (std::strtod(text, nullptr) == v) break;
  }
  return text;
}

}  // namespace

bool SharedPolicy::IsNetwork() const {
  const std::vector<std::string> classical = sim::ClassicalPolicyNames();
  return !name.empty() && std::find(classical.begin(), classical.end(), name) == classical.end();
}

std::vector<std::string> ShareablePolicyNames() {
  std::vector<std::string> names;
  for (const app::ShippedPolicy& s : app::kShippedPolicies) names.push_back(s.role);
  for (const std::string& c : sim::ClassicalPolicyNames()) names.push_back(c);
  return names;
}

SharedPolicy SharedPolicyFromSpec(const std::string& spec) {
  SharedPolicy p;
  const std::vector<std::string> classical = sim::ClassicalPolicyNames();
  if (std::find(classical.begin(), classical.end(), spec) != classical.end()) {
    p.name = spec;
    return p;
  }
  // The project's one parser of network specs (as `mrta eval` and the studio read them).
  std::optional<infer::NetworkSpec> network;
  try {
    network = infer::ParseNetworkSpec(spec);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("share link: ") + e.what());
  }
  if (!network) BadSpec(spec, "not a policy a link can name (" + ShippedList() + " or a classical one)");
  // The file's base name, without ".bin", must be a shipped role.
  const std::string& path = network->path;
  const size_t slash = path.find_last_of("/\\");
  std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  const bool bin = base.size() > 4 && base.compare(base.size() - 4, 4, ".bin") == 0;
  if (bin) base.resize(base.size() - 4);
  const bool shipped = bin && std::any_of(app::kShippedPolicies.begin(), app::kShippedPolicies.end(),
                                          [&](const app::ShippedPolicy& s) { return base == s.role; });
  if (!shipped) {
    BadSpec(spec, "only the shipped networks (" + ShippedList() +
                      ": assets/policies/NAME.bin) can travel in a link, not another weight file");
  }
  const std::string kind = infer::ModelKindName(network->kind);
  if (KindOf(base) != kind) BadSpec(spec, base + ".bin is a " + KindOf(base) + " network, not " + kind);
  p.name = base;
  // ",threads=N" changes no decision: a link does not keep it.
  using Mode = infer::DecodeOptions::Mode;
  const Mode mode = network->decode.mode;
  p.decode = mode == Mode::kSample ? SharedPolicy::Decode::kSample
             : mode == Mode::kBestOf ? SharedPolicy::Decode::kBestOf
                                     : SharedPolicy::Decode::kGreedy;
  if (mode == Mode::kBestOf) p.samples = network->decode.samples;
  p.temperature = network->decode.temperature;
  if (network->actions) {
    p.actions = *network->actions == infer::ActionKind::kRules ? SharedPolicy::Actions::kRules : SharedPolicy::Actions::kTimely;
  }
  return p;
}

std::string PolicySpec(const SharedPolicy& p, const std::string& policiesDir) {
  if (p.name.empty() || !p.IsNetwork()) return p.name;
  std::string dir = policiesDir;
  if (!dir.empty() && dir.back() != '/') dir += '/';
  std::string spec = KindOf(p.name) + ":" + dir + p.name + ".bin";
  if (p.actions != SharedPolicy::Actions::kFile) {
    spec += p.actions == SharedPolicy::Actions::kRules ? ",actions=rules" : ",actions=timely";
  }
  if (p.decode == SharedPolicy::Decode::kSample) spec += ",sample";
  if (p.decode != SharedPolicy::Decode::kGreedy && p.temperature != 1.0) spec += ",t=" + ShortestDigits(p.temperature);
  if (p.decode == SharedPolicy::Decode::kBestOf) spec += ",best=" + std::to_string(p.samples);
  return spec;
}

std::string WeightFileOf(const std::string& spec) {
  try {
    const std::optional<infer::NetworkSpec> network = infer::ParseNetworkSpec(spec);
    return network ? network->path : "";
  } catch (const std::invalid_argument&) {
    return "";  // not a spec that flies: no file
  }
}

uint32_t WeightsFingerprint(const std::string& fileBytes) {
  uint32_t h = 2166136261u;
  for (unsigned char c : fileBytes) h = (h ^ c) * 16777619u;
  return h == 0 ? 1 : h;
}

uint32_t WeightFileFingerprint(const std::string& path) {
  return WeightsFingerprint(sim::ReadWholeFile(path, {sim::kMaxWeightFileBytes, sim::Pipes::kRefuse, "weight file"}));
}

}  // namespace mrta::share
