// The policies a link may name, and the translation from and to the policy specs of
// `mrta` and the studio ("cam:assets/policies/cam-pooled.bin,best=16,t=0.5", "slack").
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "mrta/sim/policy.h"
#include "share/share_link.h"
#include "shipped_policies.h"

namespace mrta::share {

namespace {

[[noreturn]] void BadSpec(const std::string& spec, const std::string& why) {
  throw std::invalid_argument("share link: policy '" + spec + "': " + why);
}

/// "cam" for cam and cam-pooled, "am" for am and am-pooled: the spec prefix of a shipped role.
std::string KindOf(const std::string& role) { return role.substr(0, role.find('-')); }

std::string ShippedList() {
  std::string list;
  for (const app::ShippedPolicy& s : app::kShippedPolicies) list += (list.empty() ? "" : ", ") + std::string(s.role);
  return list;
}

/// A number option's value, or an error naming the option.
double Value(const std::string& spec, const std::string& key, const std::string& value) {
  char* end = nullptr;
  const double v = std::strtod(value.c_str(), &end);
  if (value.empty() || *end != '\0' || !std::isfinite(v)) BadSpec(spec, key + "=" + value + " is not a number");
  return v;
}

/// Applies one ",option" of a network spec.
void ApplyOption(const std::string& spec, const std::string& opt, SharedPolicy* p) {
  const size_t eq = opt.find('=');
  const std::string key = opt.substr(0, eq), value = eq == std::string::npos ? "" : opt.substr(eq + 1);
  const bool bare = eq == std::string::npos;
  if (key == "greedy" && bare) {
    p->decode = SharedPolicy::Decode::kGreedy;
  } else if (key == "sample" && bare) {
    p->decode = SharedPolicy::Decode::kSample;
  } else if (key == "best" && !bare) {
    const double k = Value(spec, key, value);
    if (k < 1 || k > 100000 || k != std::floor(k)) BadSpec(spec, "best=K needs an integer K in 1 ... 100000");
    p->decode = SharedPolicy::Decode::kBestOf;
    p->samples = static_cast<int>(k);
  } else if (key == "t" && !bare) {
    p->temperature = Value(spec, key, value);
    if (!(p->temperature > 0)) BadSpec(spec, "t=T needs T > 0");
  } else if (key == "actions" && (value == "rules" || value == "timely")) {
    p->actions = value == "rules" ? SharedPolicy::Actions::kRules : SharedPolicy::Actions::kTimely;
  } else if (key == "threads" && !bare) {
    // How many cores fly best-of-K changes no decision: a link does not keep it.
  } else {
    BadSpec(spec, "unknown option '" + opt + "'");
  }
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
  const size_t colon = spec.find(':');
  const std::string kind = colon == std::string::npos ? "" : spec.substr(0, colon);
  if (kind != "cam" && kind != "am") BadSpec(spec, "not a policy a link can name (" + ShippedList() + " or a classical one)");
  const std::string rest = spec.substr(colon + 1);
  const size_t comma = rest.find(',');
  const std::string path = rest.substr(0, comma);
  // The file's base name, without ".bin", must be a shipped role.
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
  if (KindOf(base) != kind) BadSpec(spec, base + ".bin is a " + KindOf(base) + " network, not " + kind);
  p.name = base;
  for (size_t at = comma; at != std::string::npos;) {
    const size_t end = rest.find(',', at + 1);
    ApplyOption(spec, rest.substr(at + 1, end == std::string::npos ? std::string::npos : end - at - 1), &p);
    at = end;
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
  const size_t colon = spec.find(':');
  if (colon == std::string::npos) return "";
  const size_t comma = spec.find(',', colon);
  return spec.substr(colon + 1, comma == std::string::npos ? std::string::npos : comma - colon - 1);
}

uint32_t WeightsFingerprint(const std::string& fileBytes) {
  uint32_t h = 2166136261u;
  for (unsigned char c : fileBytes) h = (h ^ c) * 16777619u;
  return h == 0 ? 1 : h;
}

}  // namespace mrta::share
