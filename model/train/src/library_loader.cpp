// Loading the LibTorch half on demand (library.h).
#include <dlfcn.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "mrta/train/library.h"

namespace mrta::train {

namespace {

constexpr const char* kPlugin = "libmrta_train_plugin.so";

std::mutex g_mutex;
std::atomic<const TrainingLibrary*> g_library{nullptr};

/// Where to look for the plugin, in order.
std::vector<std::string> Candidates() {
  std::vector<std::string> out;
  if (const char* env = std::getenv("MRTA_TRAIN_PLUGIN"); env && *env) out.push_back(env);
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    out.push_back((exe.parent_path() / kPlugin).string());
    out.push_back((exe.parent_path().parent_path() / "bin" / kPlugin).string());
  }
  return out;
}

/// The variable is set to something other than "0".
bool NonZero(const char* name) {
  const char* v = std::getenv(name);
  return v && *v && std::string(v) != "0";
}

}  // namespace

bool IsOtherRank() { return std::getenv("RANK") ? NonZero("RANK") : NonZero("SLURM_PROCID"); }

const TrainingLibrary& LoadTrainingLibrary() {
  if (const TrainingLibrary* loaded = g_library.load()) return *loaded;
  const std::lock_guard<std::mutex> lock(g_mutex);
  if (const TrainingLibrary* loaded = g_library.load()) return *loaded;
  std::string tried;
  for (const std::string& path : Candidates()) {
    if (!std::filesystem::exists(path)) {
      tried += (tried.empty() ? "" : ", ") + path;
      continue;
    }
    // RTLD_LOCAL: the plugin keeps its own copies of the project's libraries.
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) throw std::runtime_error(std::string("cannot load the training library: ") + dlerror());
    using Entry = const TrainingLibrary* (*)();
    const auto entry = reinterpret_cast<Entry>(dlsym(handle, "MrtaTrainingLibrary"));
    if (!entry) throw std::runtime_error(path + ": not a training library (no MrtaTrainingLibrary)");
    g_library = entry();
    return *g_library.load();
  }
  throw std::runtime_error("this command needs the training library " + std::string(kPlugin) +
                           " (LibTorch), not found (looked for " + tried +
                           "); build with MRTA_WITH_TORCH=ON or set MRTA_TRAIN_PLUGIN");
}

bool TrainingLibraryLoaded() { return g_library.load() != nullptr; }

}  // namespace mrta::train
