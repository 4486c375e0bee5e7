#include "mrta/infer/config.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

namespace mrta::infer {

const char* ModelKindName(ModelKind kind) { return kind == ModelKind::kCam ? "cam" : "am"; }
const char* ContextKindName(ContextKind kind) {
  return kind == ContextKind::kPaper ? "paper" : "pooled";
}

const char* ActionKindName(ActionKind kind) { return kind == ActionKind::kRules ? "rules" : "timely"; }

bool ParseActionKind(const std::string& text, ActionKind* out) {
  if (text == "rules") return *out = ActionKind::kRules, true;
  if (text == "timely") return *out = ActionKind::kTimely, true;
  return false;
}

const char* DynamicKindName(DynamicKind kind) {
  switch (kind) {
    case DynamicKind::kNone: return "none";
    case DynamicKind::kSlack: return "slack";
    case DynamicKind::kRivals: return "rivals";
    case DynamicKind::kLast: return "last";
    case DynamicKind::kCover: return "cover";
  }
  return "?";
}

DynamicFeatureSet FeaturesOf(DynamicKind kind) {
  DynamicFeatureSet f;
  f.slack = kind != DynamicKind::kNone;
  f.rival = kind == DynamicKind::kRivals || kind == DynamicKind::kLast || kind == DynamicKind::kCover;
  f.lastChance = kind == DynamicKind::kLast || kind == DynamicKind::kCover;
  f.cover = kind == DynamicKind::kCover;
  return f;
}

const char* FleetCodeName(FleetCode code) { return code == FleetCode::kHat ? "hat" : "none"; }

bool ParseFleetCode(const std::string& text, FleetCode* out) {
  if (text == "none") return *out = FleetCode::kNone, true;
  if (text == "hat") return *out = FleetCode::kHat, true;
  return false;
}

bool ParseDynamicKind(const std::string& text, DynamicKind* out) {
  if (text == "none") return *out = DynamicKind::kNone, true;
  if (text == "slack") return *out = DynamicKind::kSlack, true;
  if (text == "rivals") return *out = DynamicKind::kRivals, true;
  if (text == "last") return *out = DynamicKind::kLast, true;
  if (text == "cover") return *out = DynamicKind::kCover, true;
  return false;
}

bool ParseModelKind(const std::string& text, ModelKind* out) {
  if (text == "cam") return *out = ModelKind::kCam, true;
  if (text == "am") return *out = ModelKind::kAm, true;
  return false;
}

bool ParseContextKind(const std::string& text, ContextKind* out) {
  if (text == "paper") return *out = ContextKind::kPaper, true;
  if (text == "pooled") return *out = ContextKind::kPooled, true;
  return false;
}

int ModelConfig::ContextSize() const {
  // [time, range, payload | h[current node] | paper: (x, y, range, payload) per robot;
  //  pooled: mean of the other robots' embeddings, number of others / 20]
  return kOwnFeatures + embed + (context == ContextKind::kPaper ? 4 * robots : embed + 1);
}

std::string ModelConfig::Check() const {
  auto bad = [](const char* what, int v, const char* need) {
    return std::string(what) + " " + std::to_string(v) + " " + need;
  };
  if (embed < 1 || embed > 4096) return bad("embed", embed, "must be in 1..4096");
  if (heads < 1 || embed % heads != 0) return bad("heads", heads, "must divide embed");
  if (kind == ModelKind::kCam && (neighbours < 0 || neighbours > 64)) {
    return bad("neighbours", neighbours, "must be in 0..64");
  }
  if (kind == ModelKind::kAm && (layers < 1 || layers > 16)) return bad("layers", layers, "must be in 1..16");
  if (kind == ModelKind::kAm && (feedForward < 1 || feedForward > 65536)) {
    return bad("feed_forward", feedForward, "must be in 1..65536");
  }
  if (context == ContextKind::kPaper && (robots < 1 || robots > 10000)) {
    return bad("robots", robots, "must be in 1..10000 for the paper context");
  }
  if (context == ContextKind::kPooled && robots != 0) return bad("robots", robots, "must be 0 for the pooled context");
  if (fleet != FleetCode::kNone && context != ContextKind::kPooled) return "fleet=hat needs the pooled context";
  if (!(tanhClip > 0) || !(tanhClip <= 1e6)) return "tanh_clip must be a number in (0, 1e6]";
  return "";
}

std::string ModelConfig::ToText() const {
  std::ostringstream o;
  o << "model=" << ModelKindName(kind) << "\n"
    << "context=" << ContextKindName(context) << "\n"
    << "embed=" << embed << "\n"
    << "heads=" << heads << "\n"
    << "neighbours=" << neighbours << "\n"
    << "layers=" << layers << "\n"
    << "feed_forward=" << feedForward << "\n"
    << "robots=" << robots << "\n"
    << "tanh_clip=" << tanhClip << "\n";
  // Written only when not the default, so that rules-action files stay as they were.
  if (actions != ActionKind::kRules) o << "actions=" << ActionKindName(actions) << "\n";
  if (dynamic != DynamicKind::kNone) o << "dynamic=" << DynamicKindName(dynamic) << "\n";
  if (fleet != FleetCode::kNone) o << "fleet=" << FleetCodeName(fleet) << "\n";
  return o.str();
}

std::string ModelConfig::FromText(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  bool seen[9] = {};
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const size_t eq = line.find('=');
    if (eq == std::string::npos) return "config line '" + line + "' is not key=value";
    const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    char* end = nullptr;
    const long n = std::strtol(value.c_str(), &end, 10);
    const bool isInt = !value.empty() && *end == '\0' && n >= -1000000 && n <= 1000000;
    auto intField = [&](int idx, int* field) {
      if (!isInt) return "config " + key + "=" + value + " is not an integer";
      *field = static_cast<int>(n);
      seen[idx] = true;
      return std::string();
    };
    std::string err;
    if (key == "model") {
      if (!ParseModelKind(value, &kind)) return "config model=" + value + " is not cam or am";
      seen[0] = true;
    } else if (key == "context") {
      if (!ParseContextKind(value, &context)) return "config context=" + value + " is not paper or pooled";
      seen[1] = true;
    } else if (key == "embed") {
      err = intField(2, &embed);
    } else if (key == "heads") {
      err = intField(3, &heads);
    } else if (key == "neighbours") {
      err = intField(4, &neighbours);
    } else if (key == "layers") {
      err = intField(5, &layers);
    } else if (key == "feed_forward") {
      err = intField(6, &feedForward);
    } else if (key == "robots") {
      err = intField(7, &robots);
    } else if (key == "tanh_clip") {
      tanhClip = std::strtod(value.c_str(), &end);
      if (value.empty() || *end != '\0') return "config tanh_clip=" + value + " is not a number";
      seen[8] = true;
    } else if (key == "actions") {  // optional: weight files before it fly the rules' actions
      if (!ParseActionKind(value, &actions)) return "config actions=" + value + " is not rules or timely";
    } else if (key == "dynamic") {  // optional, as actions
      if (!ParseDynamicKind(value, &dynamic)) return "config dynamic=" + value + " is not none, slack, rivals, last or cover";
    } else if (key == "fleet") {  // optional, as actions
      if (!ParseFleetCode(value, &fleet)) return "config fleet=" + value + " is not none or hat";
    } else {
      return "unknown config key '" + key + "'";
    }
    if (!err.empty()) return err;
  }
  const char* names[9] = {"model", "context", "embed", "heads", "neighbours", "layers", "feed_forward", "robots", "tanh_clip"};
  for (int i = 0; i < 9; ++i) {
    if (!seen[i]) return std::string("config is missing '") + names[i] + "'";
  }
  return Check();
}

std::vector<TensorSpec> ArchitectureTensors(const ModelConfig& c) {
  const int64_t d = c.embed;
  std::vector<TensorSpec> t;
  auto linear = [&](const std::string& name, int64_t in, int64_t out, bool bias, const char* block) {
    t.push_back({name + ".weight", {out, in}, block});
    if (bias) t.push_back({name + ".bias", {out}, block});
  };
  auto norm = [&](const std::string& name) {
    for (const char* part : {".weight", ".bias", ".running_mean", ".running_var"}) {
      t.push_back({name + part, {d}, "encoder"});
    }
  };
  linear("enc.depot", 2, d, true, "encoder");
  if (c.kind == ModelKind::kCam) {
    linear("enc.d", 3, d, true, "encoder");
    linear("enc.nb", 3, d, true, "encoder");
    linear("enc.f", d, d, true, "encoder");
  } else {
    linear("enc.init", 3, d, true, "encoder");
    for (int l = 0; l < c.layers; ++l) {
      const std::string p = "enc.layers." + std::to_string(l) + ".";
      for (const char* w : {"wq", "wk", "wv", "wo"}) linear(p + w, d, d, false, "encoder");
      norm(p + "bn1");
      linear(p + "ff1", d, c.feedForward, true, "encoder");
      linear(p + "ff2", c.feedForward, d, true, "encoder");
      norm(p + "bn2");
    }
  }
  linear("dec.fixed", d, d, false, "decoder");
  linear("dec.node", d, 3 * d, false, "decoder");
  linear("dec.out", d, d, false, "decoder");
  linear("dec.ctx", c.ContextSize(), d, false, "context");
  if (c.context == ContextKind::kPooled) linear("dec.other", kOtherFeatures, d, true, "context");
  if (c.fleet == FleetCode::kHat) linear("dec.fleet", kFleetCodes, d, false, "context");
  if (c.dynamic != DynamicKind::kNone) {
    linear("dec.dyn_glimpse", FeaturesOf(c.dynamic).Columns(), d, false, "decoder");
    linear("dec.dyn_logit", FeaturesOf(c.dynamic).Columns(), d, false, "decoder");
  }
  return t;
}

}  // namespace mrta::infer
