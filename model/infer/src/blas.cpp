#include "mrta/infer/blas.h"

#include <atomic>
#include <cstdlib>

#if !defined(__EMSCRIPTEN__)
#include <dlfcn.h>
#endif

namespace mrta::infer {

namespace {

std::atomic<bool> allowed{true};

#if !defined(__EMSCRIPTEN__)
template <class F>
F Find(const char* name) {
  return reinterpret_cast<F>(dlsym(RTLD_DEFAULT, name));
}

using Sgemm = void (*)(int, int, int, int, int, int, float, const float*, int, const float*, int, float, float*, int);

/// cblas_sgemm when it may compute now, otherwise null.
Sgemm ActiveGemm() {
  static const auto gemm = Find<Sgemm>("cblas_sgemm");
  static const auto threads = Find<int (*)()>("openblas_get_num_threads");
  return gemm && threads && allowed.load(std::memory_order_relaxed) && threads() == 1 ? gemm : nullptr;
}
#endif

}  // namespace

void SingleThreadedBlas() {
#if !defined(__EMSCRIPTEN__)
  if (std::getenv("OPENBLAS_NUM_THREADS") != nullptr) return;
  if (auto set = Find<void (*)(int)>("openblas_set_num_threads")) set(1);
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
