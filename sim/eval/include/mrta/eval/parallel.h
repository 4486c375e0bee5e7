// Work spread over threads: the one pool every parallel loop of the project uses.
#pragma once

#include <functional>

namespace mrta::eval {

/// The threads a "0 = every core" setting means: `threads` when >= 1, else the
/// hardware's count (at least 1).
int ResolveThreads(int threads);

/// Hands the indices 0..count-1 out in order: each call returns the next one, or -1
/// once they are gone (or a worker failed). Thread-safe.
using NextIndex = std::function<int()>;

/// Runs `worker(w, next)` on min(ResolveThreads(threads), count) workers, w = 0 on the
/// calling thread, the others on threads of their own; each worker keeps its own state
/// (a policy clone, buffers) and calls next() until it returns -1. Returns when all are
/// done. The first exception any worker throws is rethrown here after every worker has
/// stopped (the others get -1 from their next call). No thread is started for one worker.
void ParallelWorkers(int count, int threads, const std::function<void(int worker, const NextIndex& next)>& worker);

}  // namespace mrta::eval
