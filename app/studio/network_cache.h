// The networks the studio's jobs have read, by weight file: a re-plan, a comparison row
// or Improve plan with a file read before reuses its Network instead of reading, checking
// and building it again (in the web page, tens of milliseconds of one slice for the AM).
#pragma once

#include <memory>

#include "mrta/infer/network.h"
#include "mrta/infer/policy.h"

namespace mrta::studio {

/// The network of `spec` (infer::ReadNetwork), from the cache when its file has the size
/// and modification time it had when read (a file rewritten, say a training run's
/// checkpoint, is read anew). Throws as infer::ReadNetwork. Thread-safe: the desktop's
/// jobs call it from their worker threads; the returned network is immutable and shared.
std::shared_ptr<const infer::Network> CachedNetwork(const infer::NetworkSpec& spec);

/// CachedNetwork in two steps, for jobs that read a file in one slice and build its
/// network in the next (the web page's frames): the cached network, or nullptr if it
/// must be read; then the network built from the file's `weights` (WeightFile::Read of
/// spec.path), now cached. Thread-safe.
std::shared_ptr<const infer::Network> FindCachedNetwork(const infer::NetworkSpec& spec);
std::shared_ptr<const infer::Network> CacheNetwork(const infer::NetworkSpec& spec, infer::WeightFile weights);

}  // namespace mrta::studio
