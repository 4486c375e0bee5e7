#include "mrta/eval/parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace mrta::eval {

int ResolveThreads(int threads) {
  return threads >= 1 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

void ParallelWorkers(int count, int threads, const std::function<void(int, const NextIndex&)>& worker) {
  if (count <= 0) return;
  const int workers = std::max(1, std::min(ResolveThreads(threads), count));
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  const NextIndex take = [&]() {
    const int i = next++;
    return failed || i >= count ? -1 : i;
  };
  std::exception_ptr failure;
  std::mutex failureMutex;
  auto guarded = [&](int w) {
    try {
      worker(w, take);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(failureMutex);
      if (!failure) failure = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(guarded, w);
  guarded(0);
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace mrta::eval
