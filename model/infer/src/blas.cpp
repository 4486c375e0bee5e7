#include "mrta/infer/blas.h"

#include <atomic>
#include <cstdlib>

#if !defined(__EMSCRIPTEN__)
#include <dlfcn.h>
#endif

namespace mrta::infer {

namespace {

std::atomic<bool> allowed{true};
std::atomic<bool> singleThreaded{false};  // SingleThreadedBlas was called

#if !defined(__EMSCRIPTEN__)
using Sgemm = void (*)(int, int, int, int, int, int, float, const float*, int, const float*, int, float, float*, int);

/// OpenBLAS's entry points, from the library LibTorch links (libopenblas.so.0): the one in
/// the process, else loaded now (about 7 ms); all null without it.
struct OpenBlas {
  Sgemm gemm = nullptr;
  int (*getThreads)() = nullptr;
  void (*setThreads)(int) = nullptr;
};

const OpenBlas& Library() {
  static const OpenBlas blas = [] {
    OpenBlas b;
    void* scope = dlopen("libopenblas.so.0", RTLD_NOW | RTLD_GLOBAL);
    if (!scope) return b;
    b.gemm = reinterpret_cast<Sgemm>(dlsym(scope, "cblas_sgemm"));
    b.getThreads = reinterpret_cast<int (*)()>(dlsym(scope, "openblas_get_num_threads"));
    b.setThreads = reinterpret_cast<void (*)(int)>(dlsym(scope, "openblas_set_num_threads"));
    if (singleThreaded && b.setThreads && std::getenv("OPENBLAS_NUM_THREADS") == nullptr) b.setThreads(1);
    return b;
  }();
  return blas;
}

/// cblas_sgemm when it may compute now, otherwise null.
Sgemm ActiveGemm() {
  if (!allowed.load(std::memory_order_relaxed)) return nullptr;
  const OpenBlas& b = Library();
  return b.gemm && b.getThreads && b.getThreads() == 1 ? b.gemm : nullptr;
}
#endif

}  // namespace

void SingleThreadedBlas() {
  singleThreaded = true;
#if !defined(__EMSCRIPTEN__)
  if (std::getenv("OPENBLAS_NUM_THREADS") != nullptr) return;
  // OpenBLAS already in the process (LibTorch's): now; otherwise when it is first needed.
  if (void* loaded = dlopen("libopenblas.so.0", RTLD_NOW | RTLD_NOLOAD)) {
    if (auto set = reinterpret_cast<void (*)(int)>(dlsym(loaded, "openblas_set_num_threads"))) set(1);
    dlclose(loaded);
  }
#endif
}

bool BlasActive() {
#if defined(__EMSCRIPTEN__)
  return false;
#else
  return ActiveGemm() != nullptr;
#endif
}

void AllowBlas(bool allow) { allowed = allow; }

bool BlasGemm(bool transposeA, bool transposeB, int m, int n, int k, const float* a, int lda, const float* b, int ldb,
              float* c, int ldc) {
#if defined(__EMSCRIPTEN__)
  (void)transposeA, (void)transposeB, (void)m, (void)n, (void)k, (void)a, (void)lda, (void)b, (void)ldb, (void)c, (void)ldc;
  return false;
#else
  const Sgemm gemm = ActiveGemm();
  if (!gemm || m <= 0 || n <= 0 || k <= 0) return false;  // empty products: BLAS rejects their leading dimensions
  constexpr int kRowMajor = 101, kNoTrans = 111, kTrans = 112;  // CBLAS_ORDER, CBLAS_TRANSPOSE
  gemm(kRowMajor, transposeA ? kTrans : kNoTrans, transposeB ? kTrans : kNoTrans, m, n, k, 1.0f, a, lda, b, ldb, 0.0f,
       c, ldc);
  return true;
#endif
}

}  // namespace mrta::infer
