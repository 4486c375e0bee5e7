#include "network_cache.h"

#include <cstdint>
#include <mutex>
#include <string>
#include <sys/stat.h>
#include <vector>

namespace mrta::studio {

namespace {

/// How many networks the cache keeps (the five shipped ones and a few more); the one
/// used least recently goes first.
constexpr size_t kCachedNetworks = 8;

/// A cached network and what identifies its file and spec.
struct Entry {
  std::string path;
  int actions = -1;          // the spec's action set override (-1: the file's own)
  infer::ModelKind kind{};
  int64_t bytes = -1;        // the file's size and modification time when read
  int64_t modifiedNs = -1;
  std::shared_ptr<const infer::Network> network;
};

/// The file's size and modification time (ns); false if it cannot be stat'ed.
bool Identify(const std::string& path, int64_t* bytes, int64_t* modifiedNs) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) return false;
  *bytes = static_cast<int64_t>(st.st_size);
  *modifiedNs = static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  return true;
}

/// The cache (most recently used last) and its lock.
std::mutex& CacheMutex() {
  static std::mutex mutex;
  return mutex;
}
std::vector<Entry>& Entries() {
  static std::vector<Entry> entries;
  return entries;
}

}  // namespace

std::shared_ptr<const infer::Network> FindCachedNetwork(const infer::NetworkSpec& spec) {
  int64_t bytes = -1, modifiedNs = -1;
  if (!Identify(spec.path, &bytes, &modifiedNs)) return nullptr;  // read (and fail) as without the cache
  const int actions = spec.actions ? static_cast<int>(*spec.actions) : -1;
  std::lock_guard<std::mutex> lock(CacheMutex());
  std::vector<Entry>& entries = Entries();
  for (size_t i = 0; i < entries.size(); ++i) {
    const Entry& e = entries[i];
    if (e.path == spec.path && e.actions == actions && e.kind == spec.kind && e.bytes == bytes && e.modifiedNs == modifiedNs) {
      Entry hit = e;
      entries.erase(entries.begin() + static_cast<std::ptrdiff_t>(i));
      entries.push_back(hit);
      return hit.network;
    }
  }
  return nullptr;
}

std::shared_ptr<const infer::Network> CacheNetwork(const infer::NetworkSpec& spec, infer::WeightFile weights) {
  // Built outside the lock: another job may build the same file meanwhile; both are equal.
  Entry entry{spec.path, spec.actions ? static_cast<int>(*spec.actions) : -1, spec.kind, -1, -1,
              infer::BuildNetwork(spec, std::move(weights))};
  if (!Identify(spec.path, &entry.bytes, &entry.modifiedNs)) return entry.network;
  std::lock_guard<std::mutex> lock(CacheMutex());
  std::vector<Entry>& entries = Entries();
  for (size_t i = 0; i < entries.size(); ++i) {
    if (entries[i].path == spec.path && entries[i].actions == entry.actions && entries[i].kind == spec.kind) {
      entries.erase(entries.begin() + static_cast<std::ptrdiff_t>(i));
      break;
    }
  }
  if (entries.size() == kCachedNetworks) entries.erase(entries.begin());
  entries.push_back(entry);
  return entry.network;
}

std::shared_ptr<const infer::Network> CachedNetwork(const infer::NetworkSpec& spec) {
  if (std::shared_ptr<const infer::Network> network = FindCachedNetwork(spec)) return network;
  return CacheNetwork(spec, infer::WeightFile::Read(spec.path));
}

}  // namespace mrta::studio
