// The process's BLAS, when there is one: Debian's LibTorch loads OpenBLAS (through
// libblas.so.3), and the inference half, which links no BLAS of its own (it builds with
// em++), borrows it for its larger products. Looked up at run time; in WebAssembly and in
// binaries without OpenBLAS everything here is a no-op and callers compute with Eigen.
#pragma once

namespace mrta::infer {

/// Makes OpenBLAS run each call on the calling thread (unless OPENBLAS_NUM_THREADS is
/// set). Its own idle workers busy-wait and take the cores from torch's, the rollouts' and
/// the evaluators' threads: one BLAS thread made `mrta bench train` about 10 % faster. The
/// trainer, `mrta` and the studio call it first thing. Without LibTorch in the process,
/// OpenBLAS (libopenblas.so.0) is loaded when a product first needs it, and set then.
void SingleThreadedBlas();

/// Whether BlasGemm computes now: OpenBLAS is loaded, runs on one thread and is allowed.
bool BlasActive();
/// Allows or forbids BlasGemm (allowed by default), for tests and comparisons of the two
/// paths. Process-wide; set it while no other thread computes.
void AllowBlas(bool allowed);

/// C = op(A) op(B), row-major, float: A is m x k (k x m if transposeA), B is k x n (n x k
/// if transposeB), with leading dimensions lda, ldb, ldc. Computed by OpenBLAS, and true,
/// when BlasActive() and no dimension is 0; otherwise false and C untouched (the caller
/// computes it). With more BLAS threads, callers' own threads (rollouts, row blocks) would
/// oversubscribe the cores, so OpenBLAS computes only on one.
bool BlasGemm(bool transposeA, bool transposeB, int m, int n, int k, const float* a, int lda, const float* b, int ldb,
              float* c, int ldc);

}  // namespace mrta::infer
