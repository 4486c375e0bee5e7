#include "mrta/infer/policy.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "mrta/eval/parallel.h"
#include "mrta/sim/evaluate.h"

namespace mrta::infer {

namespace {

/// Greedy or sampling decisions, one at a time.
class StepPolicy final : public sim::Policy {
 public:
  StepPolicy(std::shared_ptr<const Network> network, DecodeOptions options, std::string name)
      : m_network(std::move(network)), m_options(options), m_name(std::move(name)) {}

  std::string Name() const override { return m_name; }
  void Begin(const sim::Mission& mission, sim::Rng&) override { m_network->Encode(mission.problem(), &m_encoding); }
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

double ParseNumber(const std::string& text, const std::string& option) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v)) {
    throw std::invalid_argument("policy option " + option + ": '" + text + "' is not a number");
  }
  return v;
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
         ",sym=1..8 ,starts=M ,improve=none|branch|sample|beam ,beam=WxE (docs/search.md)";
}

namespace {

/// The options after a spec's file (or classical name): sets `options` (and `actions`
/// where allowed); throws std::invalid_argument naming the spec.
void ParseOptions(const std::string& spec, const std::string& rest, size_t comma, bool network, DecodeOptions* options,
                  std::optional<ActionKind>* actions) {
  bool searchOnly = false;  // search keys without search=
  for (size_t at = comma; at != std::string::npos;) {
    const size_t end = rest.find(',', at + 1);
    const std::string opt = rest.substr(at + 1, end == std::string::npos ? std::string::npos : end - at - 1);
    at = end;
    const size_t eq = opt.find('=');
    const std::string key = opt.substr(0, eq), value = eq == std::string::npos ? "" : opt.substr(eq + 1);
    SearchOptions& search = options->search;
    if (network && key == "greedy" && eq == std::string::npos) {
      options->mode = DecodeOptions::Mode::kGreedy;
    } else if (network && key == "sample" && eq == std::string::npos) {
      options->mode = DecodeOptions::Mode::kSample;
    } else if (network && key == "best") {
      options->mode = DecodeOptions::Mode::kBestOf;
      const double k = ParseNumber(value, "best");
      if (k < 1 || k > 100000 || k != std::floor(k)) throw std::invalid_argument("policy option best=K needs an integer K >= 1");
      options->samples = static_cast<int>(k);
    } else if (key == "t") {
      options->temperature = ParseNumber(value, "t");
      if (!(options->temperature > 0)) throw std::invalid_argument("policy option t=T needs T > 0");
      search.temperature = options->temperature;
    } else if (network && key == "threads") {
      const double n = ParseNumber(value, "threads");
      if (n < 0 || n > 1024 || n != std::floor(n)) throw std::invalid_argument("policy option threads=N needs an integer in 0..1024");
      options->threads = static_cast<int>(n);
    } else if (network && key == "actions") {
      ActionKind kind;
      if (!ParseActionKind(value, &kind)) {
        throw std::invalid_argument("policy option actions=" + value + " is not rules or timely");
      }
      *actions = kind;
    } else if (key == "search") {
      options->mode = DecodeOptions::Mode::kSearch;
      const bool timed = !value.empty() && value.back() == 's';
      const double v = ParseNumber(timed ? value.substr(0, value.size() - 1) : value, "search");
      if (timed) {
        if (!(v > 0) || v > 86400) throw std::invalid_argument("policy option search=Ns needs 0 < N <= 86400 seconds");
        search.budget.kind = SearchBudget::Kind::kSeconds;
        search.budget.seconds = v;
      } else {
        if (v < 1 || v > 1e8 || v != std::floor(v)) throw std::invalid_argument("policy option search=K needs an integer K >= 1 (or Ns)");
        search.budget.kind = SearchBudget::Kind::kRollouts;
        search.budget.rollouts = static_cast<int>(v);
      }
    } else if (key == "sym") {
      const double n = ParseNumber(value, "sym");
      if (n < 1 || n > 8 || n != std::floor(n)) throw std::invalid_argument("policy option sym=S needs an integer in 1..8");
      search.symmetries = static_cast<int>(n);
      searchOnly = true;
    } else if (key == "starts") {
      const double n = ParseNumber(value, "starts");
      if (n < 0 || n > 100000 || n != std::floor(n)) throw std::invalid_argument("policy option starts=M needs an integer M >= 0");
      search.starts = static_cast<int>(n);
      searchOnly = true;
    } else if (key == "improve") {
      using Improve = SearchOptions::Improve;
      if (value == "none") search.improve = Improve::kNone;
      else if (value == "branch") search.improve = Improve::kBranch;
      else if (value == "sample") search.improve = Improve::kSample;
      else if (value == "beam") search.improve = Improve::kBeam;
      else throw std::invalid_argument("policy option improve=" + value + " is not none, branch, sample or beam");
      searchOnly = true;
    } else if (key == "beam") {
      const size_t x = value.find('x');
      const double w = ParseNumber(value.substr(0, x), "beam");
      const double e = x == std::string::npos ? 0 : ParseNumber(value.substr(x + 1), "beam");
      if (w < 1 || e < 1 || w > 64 || e > 64 || w != std::floor(w) || e != std::floor(e)) {
        throw std::invalid_argument("policy option beam=WxE needs integers W, E in 1..64");
      }
      search.beamWidth = static_cast<int>(w);
      search.beamExpand = static_cast<int>(e);
      search.improve = SearchOptions::Improve::kBeam;
      searchOnly = true;
    } else {
      throw std::invalid_argument("policy '" + spec + "': unknown option '" + opt + "' (" + NetworkPolicyHelp() + ")");
    }
  }
  if (searchOnly && options->mode != DecodeOptions::Mode::kSearch) {
    throw std::invalid_argument("policy '" + spec + "': sym, starts, improve and beam need search=");
  }
  if (!network && options->mode != DecodeOptions::Mode::kSearch) {
    throw std::invalid_argument("policy '" + spec + "': a classical policy takes only search options");
  }
}

/// The network of a "cam:FILE,..." spec and its options; nullptr if it is no network spec.
std::shared_ptr<const Network> ParseNetworkSpec(const std::string& spec, DecodeOptions* options) {
  const size_t colon = spec.find(':');
  if (colon == std::string::npos) return nullptr;
  ModelKind kind;
  if (!ParseModelKind(spec.substr(0, colon), &kind)) return nullptr;
  const std::string rest = spec.substr(colon + 1);
  const size_t comma = rest.find(',');
  const std::string path = rest.substr(0, comma);
  if (path.empty()) throw std::invalid_argument("policy '" + spec + "': no weight file given");
  std::optional<ActionKind> actions;  // overrides the file's
  ParseOptions(spec, rest, comma, true, options, &actions);
  WeightFile weights = WeightFile::Read(path);
  if (actions) weights.config.actions = *actions;
  auto network = std::make_shared<const Network>(std::move(weights));
  if (network->config().kind != kind) {
    throw WeightError(path + ": holds a " + std::string(ModelKindName(network->config().kind)) + " policy, not " +
                      ModelKindName(kind));
  }
  return network;
}

/// The guide of a classical "NAME,search=..." spec; nullptr if NAME is no classical policy.
std::unique_ptr<Guide> ParseClassicalSpec(const std::string& spec, DecodeOptions* options) {
  const size_t comma = spec.find(',');
  if (comma == std::string::npos) return nullptr;
  const std::string name = spec.substr(0, comma);
  if (!sim::MakeClassicalPolicy(name)) return nullptr;
  if (name != "slack") throw std::invalid_argument("policy '" + spec + "': only slack can guide a search");
  std::optional<ActionKind> actions;
  ParseOptions(spec, spec, comma, false, options, &actions);
  return MakeSlackGuide();
}

}  // namespace

std::unique_ptr<sim::Policy> MakeNetworkPolicyFromSpec(const std::string& spec) {
  DecodeOptions options;
  std::shared_ptr<const Network> network = ParseNetworkSpec(spec, &options);
  if (!network) return nullptr;
  return MakeNetworkPolicy(std::move(network), options, spec);
}

std::unique_ptr<sim::Policy> MakeClassicalSearchFromSpec(const std::string& spec) {
  DecodeOptions options;
  const std::unique_ptr<Guide> guide = ParseClassicalSpec(spec, &options);
  if (!guide) return nullptr;
  return MakeSearchPolicy(*guide, options.search, spec);
}

SearchSpec ParseSearchSpec(const std::string& spec) {
  DecodeOptions options;
  SearchSpec out;
  if (std::shared_ptr<const Network> network = ParseNetworkSpec(spec, &options)) {
    out.guide = MakeNetworkGuide(std::move(network), spec);
  } else {
    out.guide = ParseClassicalSpec(spec, &options);
  }
  if (!out.guide || options.mode != DecodeOptions::Mode::kSearch) {
    throw std::invalid_argument("policy '" + spec + "' is no search (add ,search=1s)");
  }
  out.options = options.search;
  return out;
}

}  // namespace mrta::infer
