// Data-parallel training's link between ranks (docs/training.md#many-machines): where the
// ranks meet (the rendezvous, from torchrun's or Slurm's variables) and the few
// collectives the trainer needs. No torch or c10d types here: communicator.cpp is the one
// translation unit that includes c10d (ProcessGroupGloo, TCPStore, FileStore).
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace mrta::train {

/// Where a rank finds the others.
struct RendezvousOptions {
  int rank = 0;
  int worldSize = 1;
  std::string masterAddr = "127.0.0.1";  ///< the TCPStore's host (rank 0 serves it)
  int masterPort = 29500;
  /// Non-empty: a FileStore at this path (a shared filesystem) instead of the TCPStore.
  std::string fileStore;
  /// GLOO_SOCKET_IFNAME: the network interface Gloo binds to (empty: the master
  /// address's route for loopback, else what the hostname resolves to).
  std::string interface;
  double timeoutS = 300;  ///< the store's and every collective's timeout
  std::string source;     ///< "torchrun" or "slurm": which variables named the ranks
  /// Ranks on this machine (LOCAL_WORLD_SIZE, SLURM_NTASKS_PER_NODE; 1 when unknown):
  /// a run with threads=0 gives each rank its share of the cores.
  int localWorldSize = 1;
};

/// The rendezvous the environment describes: torchrun's RANK and WORLD_SIZE (with
/// MASTER_ADDR, MASTER_PORT), else Slurm's SLURM_PROCID and SLURM_NTASKS (master: the
/// first host of SLURM_JOB_NODELIST, or MASTER_ADDR; port MASTER_PORT or 29500);
/// MRTA_FILE_STORE selects a FileStore, GLOO_SOCKET_IFNAME the interface. nullopt when
/// neither is set. Throws std::invalid_argument (one line) for a missing, malformed or
/// inconsistent value.
std::optional<RendezvousOptions> RendezvousFromEnvironment();

/// The first host of a Slurm node list: "node[03-05,9],gpu1" -> "node03".
std::string FirstSlurmHost(const std::string& nodelist);

/// The ranks of one run. Every call is collective: each rank makes the same calls in
/// the same order. A failure (a lost rank, a timeout) throws std::runtime_error naming
/// the lost rank when it can be told. Not thread-safe: the training thread's alone.
class Communicator {
 public:
  virtual ~Communicator() = default;
  virtual int Rank() const = 0;
  virtual int WorldSize() const = 0;
  /// In place, element-wise sum over the ranks; every rank gets the same bits.
  virtual void AllReduceSum(float* data, size_t n) = 0;
  virtual void AllReduceSum(double* data, size_t n) = 0;
  /// `root`'s bytes replace every other rank's.
  virtual void Broadcast(std::string* bytes, int root) = 0;
  /// Rank r's `local` holds counts[r] values; returns them all, in rank order.
  virtual std::vector<double> AllGather(const std::vector<double>& local, const std::vector<int>& counts) = 0;
  /// True on every rank when `local` is true on any (a stop asked of one rank).
  virtual bool Any(bool local) = 0;
  /// Seconds spent in the calls above since the previous TakeSeconds().
  virtual double TakeSeconds() = 0;
};

/// Joins the run `options` describe (blocks until every rank has joined, at most the
/// timeout). Throws std::runtime_error with a one-line reason (a port in use, an
/// unreachable master, a timeout).
std::unique_ptr<Communicator> Connect(const RendezvousOptions& options);

/// This process's link to the other ranks: joined from the environment on the first call
/// (RendezvousFromEnvironment, with this timeout; Connect) and kept for the process's
/// life, so that a recipe's stages share it; null for one process. `*localRanks` (when
/// given) receives the ranks on this machine. Throws as those two do. Thread-safe.
Communicator* ProcessCommunicator(double timeoutS, int* localRanks = nullptr);

/// Rank `rank`'s contiguous share [begin, end) of n items in `world` shards (sizes
/// differ by at most one; rank order is item order).
struct Shard {
  int begin = 0, end = 0;
  int size() const { return end - begin; }
};
Shard ShardOf(int n, int world, int rank);
/// Every rank's shard size of n items.
std::vector<int> ShardSizes(int n, int world);

}  // namespace mrta::train
