// The instruction-set variants of the Eigen kernels: the networks' inference
// (network_kernels.cpp) and the trainer's fused attention and batched products
// (bmm_kernels.cpp). A portable build holds three and runs the widest the CPU supports;
// a build with MRTA_NATIVE_ARCH one, for the host; the web build one (docs/model.md,
// "Instruction sets").
#pragma once

#include <string>

namespace mrta::infer {

/// One variant of the kernels.
enum class Isa {
  kGeneric,  ///< the build's baseline: x86-64 (SSE2), or WebAssembly SIMD128
  kAvx2,     ///< x86-64-v3: AVX2, FMA, BMI2
  kAvx512,   ///< x86-64-v4: AVX-512 F, CD, BW, DQ, VL
  kNative,   ///< -march=native (MRTA_NATIVE_ARCH): the only variant of such a build
};

/// The variant this process runs, chosen at the first call and fixed after: the one the
/// environment variable MRTA_ISA names (generic, avx2, avx512, native) when it is set and
/// not empty, otherwise the widest this build holds that the CPU supports. Thread-safe.
/// Throws std::runtime_error when MRTA_ISA names a variant this build lacks or the CPU
/// cannot run; the networks' constructors call it, so they throw then too.
Isa ActiveIsa();

/// "generic", "avx2", "avx512" or "native".
const char* IsaName(Isa isa);

/// One line for benchmarks and logs, e.g. "avx512 (x86-64-v4; this build holds generic
/// avx2 avx512; chosen for this CPU)". Throws as ActiveIsa().
std::string DescribeActiveIsa();

}  // namespace mrta::infer
