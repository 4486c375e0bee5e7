// The ranks' collectives on c10d's ProcessGroupGloo (communicator.h): the one
// translation unit that includes c10d's headers (and through them Gloo's).
#include "communicator.h"

#include <torch/csrc/distributed/c10d/FileStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <chrono>
#include <csignal>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace mrta::train {

namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kHeartbeat = std::chrono::milliseconds(500);  // a rank's sign of life in the store
constexpr auto kSilence = std::chrono::milliseconds(2000);   // no sign for this long: the rank is lost

/// The first line of an exception's text (c10d's carry a C++ backtrace after it).
std::string FirstLine(const std::string& s) { return s.substr(0, s.find('\n')); }

std::string AliveKey(int rank) { return "mrta/alive/" + std::to_string(rank); }

class GlooCommunicator final : public Communicator {
 public:
  explicit GlooCommunicator(const RendezvousOptions& o) : m_opt(o) {
    const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(o.timeoutS * 1000));
    if (!o.fileStore.empty()) {
      m_store = c10::make_intrusive<c10d::FileStore>(o.fileStore, o.worldSize);
    } else {
      c10d::TCPStoreOptions so;
      so.port = static_cast<uint16_t>(o.masterPort);
      so.isServer = o.rank == 0;
      so.numWorkers = o.worldSize;
      so.waitWorkers = false;  // the process group's own rendezvous waits for every rank
      so.timeout = timeout;
      m_store = c10::make_intrusive<c10d::TCPStore>(o.masterAddr, so);
    }
    m_store->setTimeout(timeout);
    auto options = c10d::ProcessGroupGloo::Options::create(timeout);
    const bool loopback = o.masterAddr == "127.0.0.1" || o.masterAddr == "localhost";
    options->devices.push_back(!o.interface.empty() ? c10d::ProcessGroupGloo::createDeviceForInterface(o.interface)
                               : loopback           ? c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1")
                                                    : c10d::ProcessGroupGloo::createDefaultDevice());
    options->threads = 1;  // one collective at a time: the trainer waits for each
    m_pg = c10::make_intrusive<c10d::ProcessGroupGloo>(m_store, o.rank, o.worldSize, options);
    // Signs of life, on a store connection of their own so that a blocked collective
    // does not hold them up; read by Lost() to name a rank that died.
    if (o.fileStore.empty()) {
      c10d::TCPStoreOptions so;
      so.port = static_cast<uint16_t>(o.masterPort);
      so.waitWorkers = false;
      so.timeout = kSilence;
      m_beatStore = c10::make_intrusive<c10d::TCPStore>(o.masterAddr, so);
    } else {
      m_beatStore = m_store;
    }
    m_beatStore->add(AliveKey(o.rank), 1);
    m_beats = std::thread([this] { Beat(); });
  }

  ~GlooCommunicator() override {
    {
      std::lock_guard<std::mutex> lock(m_mutex);
      m_stopBeats = true;
    }
    m_wake.notify_all();
    if (m_beats.joinable()) m_beats.join();
  }

  int Rank() const override { return m_opt.rank; }
  int WorldSize() const override { return m_opt.worldSize; }

  void AllReduceSum(float* data, size_t n) override { AllReduce(at::from_blob(data, {int64_t(n)}, at::kFloat)); }
  void AllReduceSum(double* data, size_t n) override { AllReduce(at::from_blob(data, {int64_t(n)}, at::kDouble)); }

  void Broadcast(std::string* bytes, int root) override {
    Timed([&] {
      int64_t size = static_cast<int64_t>(bytes->size());
      std::vector<at::Tensor> t{at::from_blob(&size, {1}, at::kLong)};
      c10d::BroadcastOptions bo;
      bo.rootRank = root;
      m_pg->broadcast(t, bo)->wait();
      bytes->resize(static_cast<size_t>(size));
      if (size == 0) return;
      std::vector<at::Tensor> b{at::from_blob(bytes->data(), {size}, at::kByte)};
      m_pg->broadcast(b, bo)->wait();
    });
  }

  std::vector<double> AllGather(const std::vector<double>& local, const std::vector<int>& counts) override {
    std::vector<double> out;
    Timed([&] {
      int most = 0;
      for (int c : counts) most = std::max(most, c);
      std::vector<double> padded(local);
      padded.resize(std::max(most, 1), 0.0);
      std::vector<at::Tensor> in{at::from_blob(padded.data(), {int64_t(padded.size())}, at::kDouble)};
      std::vector<std::vector<at::Tensor>> gathered(1);
      for (int r = 0; r < m_opt.worldSize; ++r) gathered[0].push_back(at::empty({int64_t(padded.size())}, at::kDouble));
      m_pg->allgather(gathered, in)->wait();
      for (int r = 0; r < m_opt.worldSize; ++r) {
        const double* p = gathered[0][r].data_ptr<double>();
        out.insert(out.end(), p, p + counts.at(r));
      }
    });
    return out;
  }

  bool Any(bool local) override {
    float flag = local ? 1.0f : 0.0f;
    AllReduceSum(&flag, 1);
    return flag > 0;
  }

  double TakeSeconds() override {
    const double s = m_seconds;
    m_seconds = 0;
    return s;
  }

 private:
  void AllReduce(const at::Tensor& t) {
    Timed([&] {
      std::vector<at::Tensor> v{t};
      m_pg->allreduce(v)->wait();
    });
  }

  /// Runs a collective, timed; a failure becomes Lost()'s error.
  template <typename F>
  void Timed(F&& f) {
    const auto t0 = Clock::now();
    try {
      f();
    } catch (const std::exception& e) {
      Lost(e.what());
    }
    m_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  }

  /// After a failed collective: the ranks whose signs of life stopped, named in the error.
  [[noreturn]] void Lost(const std::string& what) {
    std::string lost;
    try {
      std::vector<int64_t> before(m_opt.worldSize);
      for (int r = 0; r < m_opt.worldSize; ++r) before[r] = m_beatStore->add(AliveKey(r), 0);
      std::this_thread::sleep_for(kSilence);
      for (int r = 0; r < m_opt.worldSize; ++r) {
        if (r != m_opt.rank && m_beatStore->add(AliveKey(r), 0) == before[r]) {
          lost += (lost.empty() ? "" : ", ") + std::to_string(r);
        }
      }
    } catch (const std::exception&) {
      // The store is gone: with a TCPStore, rank 0 served it.
      if (m_opt.fileStore.empty() && m_opt.rank != 0) lost = "0";
    }
    const std::string who = lost.empty() ? "a collective failed" : "lost rank " + lost + " of " + std::to_string(m_opt.worldSize);
    throw std::runtime_error("distributed: " + who + " (rank " + std::to_string(m_opt.rank) + " stops): " + FirstLine(what));
  }

  void Beat() {
    std::unique_lock<std::mutex> lock(m_mutex);
    while (!m_wake.wait_for(lock, kHeartbeat, [this] { return m_stopBeats; })) {
      lock.unlock();
      try {
        m_beatStore->add(AliveKey(m_opt.rank), 1);
      } catch (const std::exception&) {
        // The store's host has gone; the next collective reports it.
      }
      lock.lock();
    }
  }

  RendezvousOptions m_opt;
  c10::intrusive_ptr<c10d::Store> m_store, m_beatStore;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> m_pg;
  double m_seconds = 0;
  std::thread m_beats;
  std::mutex m_mutex;
  std::condition_variable m_wake;
  bool m_stopBeats = false;
};

}  // namespace

std::unique_ptr<Communicator> Connect(const RendezvousOptions& o) {
  // A peer that has gone closes its sockets: a write to one must become Gloo's error (and
  // our message naming the rank), not SIGPIPE ending this rank silently.
  std::signal(SIGPIPE, SIG_IGN);
  try {
    return std::make_unique<GlooCommunicator>(o);
  } catch (const std::exception& e) {
    const std::string where = o.fileStore.empty() ? o.masterAddr + ":" + std::to_string(o.masterPort) : o.fileStore;
    throw std::runtime_error("distributed: rank " + std::to_string(o.rank) + " of " + std::to_string(o.worldSize) +
                             " could not join at " + where + ": " + FirstLine(e.what()));
  }
}

}  // namespace mrta::train
