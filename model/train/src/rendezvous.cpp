// The rendezvous from the environment (communicator.h): torchrun's and Slurm's variables.
#include <algorithm>
#include <cstdlib>
#include <mutex>
#include <stdexcept>

#include "communicator.h"

namespace mrta::train {

namespace {

/// The variable's value, or nullopt when unset or empty.
std::optional<std::string> Env(const char* name) {
  const char* v = std::getenv(name);
  if (!v || !*v) return std::nullopt;
  return std::string(v);
}

/// A whole number in [lo, hi] from variable `name`; throws naming it.
int EnvInt(const char* name, const std::string& value, int lo, int hi) {
  size_t used = 0;
  long v = 0;
  try {
    v = std::stol(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != value.size() || v < lo || v > hi) {
    throw std::invalid_argument(std::string("distributed: ") + name + "=" + value + ": not a whole number in [" +
                                std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return static_cast<int>(v);
}

}  // namespace

std::string FirstSlurmHost(const std::string& nodelist) {
  // The first entry at bracket depth 0, then its first name: "a[3-5,9]" -> "a3".
  std::string first;
  int depth = 0;
  for (char c : nodelist) {
    if (c == ',' && depth == 0) break;
    depth += c == '[' ? 1 : c == ']' ? -1 : 0;
    first += c;
  }
  const size_t open = first.find('[');
  if (open == std::string::npos) return first;
  std::string range = first.substr(open + 1);
  range = range.substr(0, range.find_first_of(",]"));
  return first.substr(0, open) + range.substr(0, range.find('-'));
}

std::optional<RendezvousOptions> RendezvousFromEnvironment() {
  RendezvousOptions o;
  const std::optional<std::string> rank = Env("RANK"), world = Env("WORLD_SIZE");
  const std::optional<std::string> procId = Env("SLURM_PROCID"), tasks = Env("SLURM_NTASKS");
  if (rank || world) {
    if (!rank || !world) throw std::invalid_argument(std::string("distributed: ") + (rank ? "RANK" : "WORLD_SIZE") +
                                                     " is set without " + (rank ? "WORLD_SIZE" : "RANK"));
    o.source = "torchrun";
    o.worldSize = EnvInt("WORLD_SIZE", *world, 1, 65536);
    o.rank = EnvInt("RANK", *rank, 0, 65535);
    if (o.rank >= o.worldSize) {
      throw std::invalid_argument("distributed: RANK=" + *rank + " is not below WORLD_SIZE=" + *world);
    }
    if (const auto local = Env("LOCAL_WORLD_SIZE")) o.localWorldSize = EnvInt("LOCAL_WORLD_SIZE", *local, 1, o.worldSize);
  } else if (procId && tasks) {
    o.source = "slurm";
    o.worldSize = EnvInt("SLURM_NTASKS", *tasks, 1, 65536);
    o.rank = EnvInt("SLURM_PROCID", *procId, 0, o.worldSize - 1);
    if (const auto nodes = Env("SLURM_JOB_NODELIST")) o.masterAddr = FirstSlurmHost(*nodes);
    // "2(x3),1": the tasks of the first node type; enough to share the cores.
    if (const auto perNode = Env("SLURM_NTASKS_PER_NODE")) o.localWorldSize = std::max(1, std::atoi(perNode->c_str()));
  } else {
    return std::nullopt;
  }
  if (o.worldSize == 1) return std::nullopt;  // one process: the ordinary path
  if (const auto addr = Env("MASTER_ADDR")) o.masterAddr = *addr;
  if (const auto port = Env("MASTER_PORT")) o.masterPort = EnvInt("MASTER_PORT", *port, 1, 65535);
  if (const auto file = Env("MRTA_FILE_STORE")) o.fileStore = *file;
  if (const auto ifname = Env("GLOO_SOCKET_IFNAME")) o.interface = *ifname;
  if (o.source == "torchrun" && !Env("MASTER_ADDR") && o.fileStore.empty()) {
    throw std::invalid_argument("distributed: WORLD_SIZE=" + *world + " needs MASTER_ADDR (or MRTA_FILE_STORE)");
  }
  return o;
}

Shard ShardOf(int n, int world, int rank) {
  // The first n % world shards hold one item more.
  const int base = n / world, extra = n % world;
  Shard s;
  s.begin = rank * base + std::min(rank, extra);
  s.end = s.begin + base + (rank < extra ? 1 : 0);
  return s;
}

std::vector<int> ShardSizes(int n, int world) {
  std::vector<int> out;
  for (int r = 0; r < world; ++r) out.push_back(ShardOf(n, world, r).size());
  return out;
}

}  // namespace mrta::train

namespace mrta::train {

Communicator* ProcessCommunicator(double timeoutS, int* localRanks) {
  static std::mutex mutex;
  static std::unique_ptr<Communicator> comm;
  static bool joined = false;
  static int local = 1;
  std::lock_guard<std::mutex> lock(mutex);
  if (!joined) {
    if (std::optional<RendezvousOptions> o = RendezvousFromEnvironment()) {
      o->timeoutS = timeoutS;
      local = o->localWorldSize;
      comm = Connect(*o);
    }
    joined = true;
  }
  if (localRanks) *localRanks = local;
  return comm.get();
}

}  // namespace mrta::train
