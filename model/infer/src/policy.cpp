#include "mrta/infer/policy.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unistd.h>

#include <cstdio>
#include <iomanip>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "mrta/eval/parallel.h"
#include "mrta/sim/evaluate.h"
#include "mrta/sim/numbers.h"

namespace mrta::infer {

namespace {

/// Greedy or sampling decisions, one at a time.
class StepPolicy final : public sim::Policy {
 public:
  StepPolicy(std::shared_ptr<const Network> network, DecodeOptions options, std::string name)
      : m_network(std::move(network)), m_options(options), m_name(std::move(name)) {}

  std::string Name() const override { return m_name; }
  void Begin(const sim::Mission& mission, sim::Rng& rng) override {
    while (!BeginStep(mission, rng)) {
    }
  }
  bool BeginStep(const sim::Mission& mission, sim::Rng&) override {
    // The first call for a problem checks the memory and begins its encoding; each call
    // is then a step of it.
    if (m_encodingOf != &mission.problem()) {
      m_encodingOf = nullptr;
      const std::string memory = EncoderMemoryProblem(m_network->config(), mission.problem().NumTasks());
      if (!memory.empty()) throw std::runtime_error(m_name + ": " + memory);
      m_network->BeginEncode(mission.problem(), &m_encoding);
      m_encodingOf = &mission.problem();
    }
    if (!m_network->EncodeStep(&m_encoding)) return false;
    m_encodingOf = nullptr;
    return true;
  }
  int Choose(const sim::Mission& mission, sim::Rng& rng) override {
    m_network->LogProbs(mission, &m_encoding, &m_logp);
    return SelectNode(m_logp, m_encoding.Actions().Nodes(), m_options, rng);
  }
  std::unique_ptr<sim::Policy> Clone() const override {
    return std::make_unique<StepPolicy>(m_network, m_options, m_name);
  }

 private:
  std::shared_ptr<const Network> m_network;
  DecodeOptions m_options;
  std::string m_name;
  Encoding m_encoding;
  const sim::Problem* m_encodingOf = nullptr;  // BeginStep: the problem whose encoding is under way
  std::vector<float> m_logp;
};

/// Best of K sampled missions, chosen at Begin() and replayed decision by decision.
class BestOfPolicy final : public sim::Policy {
 public:
  BestOfPolicy(std::shared_ptr<const Network> network, DecodeOptions options, std::string name)
      : m_network(std::move(network)), m_options(options), m_name(std::move(name)) {}

  std::string Name() const override { return m_name; }
  void Begin(const sim::Mission& mission, sim::Rng& rng) override {
    const int k = m_options.samples;
    const uint64_t base = rng.Bits();
    DecodeOptions sample = m_options;
    sample.mode = DecodeOptions::Mode::kSample;
    // Each worker keeps its cheapest plan (ties to the lower sample index).
    struct Best {
      double cost = std::numeric_limits<double>::infinity();
      int index = -1;
      std::vector<sim::Decision> plan;
    };
    const int threads = std::max(1, std::min(eval::ResolveThreads(m_options.threads), k));
    std::vector<Best> best(threads);
    eval::ParallelWorkers(k, threads, [&](int w, const eval::NextIndex& next) {
      StepPolicy policy(m_network, sample, m_name);
      for (int i = next(); i >= 0; i = next()) {
        sim::Mission m(mission.problemPtr());
        sim::Rng r = sim::Rng::ForStream(base, static_cast<uint64_t>(i));
        const double cost = sim::FlyMission(m, policy, r).cost;
        if (cost < best[w].cost || (cost == best[w].cost && i < best[w].index)) best[w] = {cost, i, m.Decisions()};
      }
    });
    Best* winner = &best[0];
    for (Best& b : best) {
      if (b.cost < winner->cost || (b.cost == winner->cost && b.index < winner->index)) winner = &b;
    }
    m_plan = std::move(winner->plan);
    m_step = 0;
  }
  int Choose(const sim::Mission& mission, sim::Rng&) override {
    if (m_step >= m_plan.size() || m_plan[m_step].robot != mission.Robot()) {
      throw std::logic_error(m_name + ": the mission diverged from the sampled plan");
    }
    return m_plan[m_step++].node;
  }
  std::unique_ptr<sim::Policy> Clone() const override {
    return std::make_unique<BestOfPolicy>(m_network, m_options, m_name);
  }

 private:
  std::shared_ptr<const Network> m_network;
  DecodeOptions m_options;
  std::string m_name;
  std::vector<sim::Decision> m_plan;
  size_t m_step = 0;
};

/// `text` with control characters as \xHH, so that a message quoting it stays one line.
std::string OneLine(const std::string& text) {
  std::string out;
  for (const char c : text) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "\\x%02x", static_cast<unsigned char>(c));
    out += static_cast<unsigned char>(c) < 0x20 || c == 0x7f ? std::string(hex) : std::string(1, c);
  }
  return out;
}

/// A finite number written out whole (strtod's syntax), or false.
bool ParseNumber(const std::string& text, double* out) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

}  // namespace

int SelectNode(const std::vector<float>& logp, const sim::NodeSpan& feasible, const DecodeOptions& options,
               sim::Rng& rng) {
  if (options.mode == DecodeOptions::Mode::kGreedy) {
    int best = feasible[0];
    for (int k : feasible) {
      if (logp[k] > logp[best]) best = k;
    }
    return best;
  }
  // Sampling from softmax(log p / T), by inverse CDF over the feasible nodes.
  const double invT = 1.0 / options.temperature;
  double maxScaled = -std::numeric_limits<double>::infinity();
  for (int k : feasible) maxScaled = std::max(maxScaled, logp[k] * invT);
  double total = 0.0;
  for (int k : feasible) total += std::exp(logp[k] * invT - maxScaled);
  double u = rng.Uniform() * total;
  for (int k : feasible) {
    u -= std::exp(logp[k] * invT - maxScaled);
    if (u < 0) return k;
  }
  return feasible[feasible.size() - 1];
}

std::unique_ptr<sim::Policy> MakeNetworkPolicy(std::shared_ptr<const Network> network, DecodeOptions options,
                                               std::string name) {
  if (!(options.temperature > 0)) throw std::invalid_argument("temperature must be > 0");
  if (options.mode == DecodeOptions::Mode::kBestOf) {
    if (options.samples < 1) throw std::invalid_argument("best-of-K needs K >= 1");
    return std::make_unique<BestOfPolicy>(std::move(network), options, std::move(name));
  }
  if (options.mode == DecodeOptions::Mode::kSearch) {
    const std::unique_ptr<Guide> guide = MakeNetworkGuide(std::move(network), name);
    return MakeSearchPolicy(*guide, options.search, std::move(name));
  }
  return std::make_unique<StepPolicy>(std::move(network), options, std::move(name));
}

std::string NetworkPolicyHelp() {
  return "cam:FILE or am:FILE (greedy), with ,sample | ,best=K and ,t=TEMPERATURE ,threads=N ,actions=rules|timely "
         "(override the file's action set); or a search, also over slack: ,search=1s | ,search=K (rollouts) with "
         ",sym=1..8 ,starts=M ,improve=none|branch|sample|beam ,repair=0..1 ,beam=WxE ,objective=auto|cost|served "
         "(docs/search.md)";
}

double EncoderMemoryBytes(const ModelConfig& c, int tasks) {
  const double nodes = tasks + 1.0, d = c.embed, f = 4.0;  // float32
  // The decoder's precomputed keys, values and context rows, and the node features.
  const double decoder = 6 * nodes * d * f;
  if (c.kind == ModelKind::kCam) return decoder + 5 * nodes * d * f + nodes * (c.neighbours * 4.0 + 16.0);
  // Q, K, V, the heads' concatenation, the residual and the feed-forward hidden layer;
  // then per head Q_h K_h^T and its scaled copy.
  return decoder + 6 * nodes * d * f + nodes * c.feedForward * f + 2 * nodes * nodes * f;
}

std::string EncoderMemoryProblem(const ModelConfig& c, int tasks) {
  const double need = EncoderMemoryBytes(c, tasks);
  const long pages = ::sysconf(_SC_PHYS_PAGES), pageSize = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || pageSize <= 0) return "";  // unknown: let the allocation decide
  const double have = static_cast<double>(pages) * static_cast<double>(pageSize);
  if (need <= have) return "";
  char buf[400];
  if (c.kind == ModelKind::kAm) {
    ModelConfig cam;
    cam.embed = c.embed;
    std::snprintf(buf, sizeof buf,
                  "an AM encoder on %d tasks needs about %.3g GB (its attention holds two %d x %d float matrices at "
                  "once), more than this machine's %.3g GB of memory; a CAM encodes them in about %.2g GB",
                  tasks, need / 1e9, tasks + 1, tasks + 1, have / 1e9, EncoderMemoryBytes(cam, tasks) / 1e9);
  } else {
    std::snprintf(buf, sizeof buf, "a CAM encoder on %d tasks needs about %.3g GB, more than this machine's %.3g GB of memory",
                  tasks, need / 1e9, have / 1e9);
  }
  return buf;
}

namespace {

/// The whole number `value` of option `key` in [lo, hi]; throws `bad`'s message otherwise.
template <typename Bad>
int WholeOption(const std::string& key, const std::string& value, int64_t lo, int64_t hi, const Bad& bad) {
  int64_t n = 0;
  const std::string problem = sim::ParseWholeNumber(value, lo, hi, &n);
  if (!problem.empty()) throw bad("option " + key + ": " + problem);
  return static_cast<int>(n);
}

/// The options after a spec's file (or classical name), from `comma` on: sets `decode`
/// (and `actions` for a network); throws std::invalid_argument naming the spec.
void ParseOptions(const std::string& spec, const std::string& rest, size_t comma, bool network, DecodeOptions* decode,
                  std::optional<ActionKind>* actions) {
  auto bad = [&](const std::string& problem) {
    return std::invalid_argument(OneLine("policy '" + spec + "': " + problem));
  };
  bool searchOnly = false;  // search keys without search=
  SearchOptions& search = decode->search;
  for (size_t at = comma; at != std::string::npos;) {
    const size_t end = rest.find(',', at + 1);
    const std::string opt = rest.substr(at + 1, end == std::string::npos ? std::string::npos : end - at - 1);
    at = end;
    const size_t eq = opt.find('=');
    const std::string key = opt.substr(0, eq), value = eq == std::string::npos ? "" : opt.substr(eq + 1);
    if (network && key == "greedy" && eq == std::string::npos) {
      decode->mode = DecodeOptions::Mode::kGreedy;
    } else if (network && key == "sample" && eq == std::string::npos) {
      decode->mode = DecodeOptions::Mode::kSample;
    } else if (network && key == "best") {
      decode->mode = DecodeOptions::Mode::kBestOf;
      decode->samples = WholeOption("best=K", value, 1, 100000, bad);
    } else if (key == "t") {
      if (!ParseNumber(value, &decode->temperature) || !(decode->temperature > 0)) {
        throw bad("option t=T needs a number T > 0, got '" + value + "'");
      }
      search.temperature = decode->temperature;
    } else if (network && key == "threads") {
      decode->threads = WholeOption("threads=N", value, 0, 1024, bad);
    } else if (network && key == "actions") {
      ActionKind kind;
      if (!ParseActionKind(value, &kind)) throw bad("option actions=" + value + " is not rules or timely");
      *actions = kind;
    } else if (key == "search") {
      decode->mode = DecodeOptions::Mode::kSearch;
      if (!value.empty() && value.back() == 's') {
        double seconds = 0;
        if (!ParseNumber(value.substr(0, value.size() - 1), &seconds) || !(seconds > 0) || seconds > 86400) {
          throw bad("option search=Ns needs 0 < N <= 86400 seconds, got '" + value + "'");
        }
        search.budget.kind = SearchBudget::Kind::kSeconds;
        search.budget.seconds = seconds;
      } else {
        search.budget.kind = SearchBudget::Kind::kRollouts;
        search.budget.rollouts = WholeOption("search=K (rollouts; or Ns)", value, 1, 100000000, bad);
      }
    } else if (key == "sym") {
      search.symmetries = WholeOption("sym=S", value, 1, 8, bad);
      searchOnly = true;
    } else if (key == "starts") {
      search.starts = WholeOption("starts=M", value, 0, 100000, bad);
      searchOnly = true;
    } else if (key == "improve") {
      using Improve = SearchOptions::Improve;
      if (value == "none") search.improve = Improve::kNone;
      else if (value == "branch") search.improve = Improve::kBranch;
      else if (value == "sample") search.improve = Improve::kSample;
      else if (value == "beam") search.improve = Improve::kBeam;
      else throw bad("option improve=" + value + " is not none, branch, sample or beam");
      searchOnly = true;
    } else if (key == "repair") {
      if (!ParseNumber(value, &search.repair) || !(search.repair >= 0 && search.repair <= 1)) {
        throw bad("option repair=R needs a share 0 <= R <= 1, got '" + value + "'");
      }
      searchOnly = true;
    } else if (key == "objective") {
      using Objective = SearchOptions::Objective;
      if (value == "auto") search.objective = Objective::kAuto;
      else if (value == "cost") search.objective = Objective::kCost;
      else if (value == "served") search.objective = Objective::kServed;
      else throw bad("option objective=" + value + " is not auto, cost or served");
      searchOnly = true;
    } else if (key == "beam") {
      const size_t x = value.find('x');
      if (x == std::string::npos) throw bad("option beam=WxE needs two whole numbers, e.g. beam=2x2, got '" + value + "'");
      search.beamWidth = WholeOption("beam=WxE (W)", value.substr(0, x), 1, 64, bad);
      search.beamExpand = WholeOption("beam=WxE (E)", value.substr(x + 1), 1, 64, bad);
      search.improve = SearchOptions::Improve::kBeam;
      searchOnly = true;
    } else {
      throw bad("unknown option '" + opt + "' (" + NetworkPolicyHelp() + ")");
    }
  }
  if (searchOnly && decode->mode != DecodeOptions::Mode::kSearch) {
    throw bad("sym, starts, improve, repair, beam and objective need search=");
  }
  if (!network && decode->mode != DecodeOptions::Mode::kSearch) throw bad("a classical policy takes only search options");
}

/// The guide of a classical "NAME,search=..." spec; nullptr if NAME is no classical policy.
std::unique_ptr<Guide> ParseClassicalSpec(const std::string& spec, DecodeOptions* decode) {
  const size_t comma = spec.find(',');
  if (comma == std::string::npos) return nullptr;
  const std::string name = spec.substr(0, comma);
  if (!sim::MakeClassicalPolicy(name)) return nullptr;
  if (name != "slack") throw std::invalid_argument(OneLine("policy '" + spec + "': only slack can guide a search"));
  std::optional<ActionKind> actions;
  ParseOptions(spec, spec, comma, false, decode, &actions);
  return MakeSlackGuide();
}

}  // namespace

std::shared_ptr<const Network> ReadNetwork(const NetworkSpec& spec) { return BuildNetwork(spec, WeightFile::Read(spec.path)); }

std::shared_ptr<const Network> BuildNetwork(const NetworkSpec& spec, WeightFile weights) {
  if (spec.actions) weights.config.actions = *spec.actions;
  auto network = std::make_shared<const Network>(std::move(weights));
  if (network->config().kind != spec.kind) {
    throw WeightError(spec.path + ": holds a " + std::string(ModelKindName(network->config().kind)) + " policy, not " +
                      ModelKindName(spec.kind));
  }
  return network;
}

std::optional<NetworkSpec> ParseNetworkSpec(const std::string& spec) {
  const size_t colon = spec.find(':');
  if (colon == std::string::npos) return std::nullopt;
  NetworkSpec out;
  if (!ParseModelKind(spec.substr(0, colon), &out.kind)) return std::nullopt;
  const std::string rest = spec.substr(colon + 1);
  const size_t comma = rest.find(',');
  out.path = rest.substr(0, comma);
  if (out.path.empty()) throw std::invalid_argument(OneLine("policy '" + spec + "': no weight file given"));
  ParseOptions(spec, rest, comma, true, &out.decode, &out.actions);
  return out;
}

std::string NetworkSpec::ToText() const {
  std::ostringstream o;
  o << ModelKindName(kind) << ":" << path;
  if (decode.mode == DecodeOptions::Mode::kSample) o << ",sample";
  if (decode.mode == DecodeOptions::Mode::kBestOf) o << ",best=" << decode.samples;
  if (decode.temperature != 1.0) o << ",t=" << std::setprecision(17) << decode.temperature;
  if (decode.threads != 0) o << ",threads=" << decode.threads;
  if (actions) o << ",actions=" << ActionKindName(*actions);
  if (decode.mode == DecodeOptions::Mode::kSearch) {
    const SearchOptions& s = decode.search;
    const SearchOptions defaults;
    if (s.budget.kind == SearchBudget::Kind::kSeconds) {
      o << ",search=" << std::setprecision(17) << s.budget.seconds << "s";
    } else {
      o << ",search=" << s.budget.rollouts;
    }
    if (s.symmetries != defaults.symmetries) o << ",sym=" << s.symmetries;
    if (s.starts != defaults.starts) o << ",starts=" << s.starts;
    if (s.improve == SearchOptions::Improve::kBeam) {
      o << ",beam=" << s.beamWidth << "x" << s.beamExpand;
    } else if (s.improve != defaults.improve) {
      o << ",improve=" << (s.improve == SearchOptions::Improve::kNone ? "none" : "sample");
    }
    if (s.repair != defaults.repair) o << ",repair=" << std::setprecision(17) << s.repair;
    if (s.objective != defaults.objective) {
      o << ",objective=" << (s.objective == SearchOptions::Objective::kCost ? "cost" : "served");
    }
  }
  return o.str();
}

std::unique_ptr<sim::Policy> MakeNetworkPolicy(const NetworkSpec& spec, const std::string& name) {
  return MakeNetworkPolicy(ReadNetwork(spec), spec.decode, name.empty() ? spec.ToText() : name);
}

std::unique_ptr<sim::Policy> MakeNetworkPolicyFromSpec(const std::string& spec) {
  const std::optional<NetworkSpec> parsed = ParseNetworkSpec(spec);
  return parsed ? MakeNetworkPolicy(*parsed, spec) : nullptr;
}

std::unique_ptr<sim::Policy> MakeClassicalSearchFromSpec(const std::string& spec) {
  DecodeOptions decode;
  const std::unique_ptr<Guide> guide = ParseClassicalSpec(spec, &decode);
  if (!guide) return nullptr;
  return MakeSearchPolicy(*guide, decode.search, spec);
}

SearchSpec ParseSearchSpec(const std::string& spec) {
  SearchSpec out;
  DecodeOptions decode;
  if (const std::optional<NetworkSpec> parsed = ParseNetworkSpec(spec)) {
    decode = parsed->decode;
    out.guide = MakeNetworkGuide(ReadNetwork(*parsed), spec);
  } else {
    out.guide = ParseClassicalSpec(spec, &decode);
  }
  if (!out.guide || decode.mode != DecodeOptions::Mode::kSearch) {
    throw std::invalid_argument(OneLine("policy '" + spec + "' is no search (add ,search=1s)"));
  }
  out.options = decode.search;
  return out;
}

}  // namespace mrta::infer
