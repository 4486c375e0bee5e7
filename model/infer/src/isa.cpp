// Which instruction-set variant of the kernels this process runs (isa.h). Compiled for
// the build's baseline like everything outside the kernels, so it runs on any CPU.
#include "mrta/infer/isa.h"

#include <cstdlib>
#include <stdexcept>

namespace mrta::infer {

namespace {

/// The variants this build compiled (model/CMakeLists.txt defines MRTA_HAS_ISA_*), the
/// widest first: the automatic choice is the first the CPU runs.
constexpr Isa kCompiled[] = {
#if defined(MRTA_HAS_ISA_NATIVE)
    Isa::kNative,
#endif
#if defined(MRTA_HAS_ISA_AVX512)
    Isa::kAvx512,
#endif
#if defined(MRTA_HAS_ISA_AVX2)
    Isa::kAvx2,
#endif
#if defined(MRTA_HAS_ISA_GENERIC)
    Isa::kGeneric,
#endif
};

/// What a variant is compiled for.
const char* Target(Isa isa) {
  switch (isa) {
    case Isa::kGeneric:
#if defined(__EMSCRIPTEN__)
      return "WebAssembly SIMD128";
#else
      return "the build's baseline";
#endif
    case Isa::kAvx2: return "x86-64-v3";
    case Isa::kAvx512: return "x86-64-v4";
    case Isa::kNative: return "-march=native";
  }
  return "?";
}

/// Whether this CPU can run a variant. The psABI levels are exactly the -march of the
/// variants (the compiler may use any of their instructions, BMI2 and MOVBE included), and
/// libgcc's test includes the operating system's support for the wider registers. A native
/// build is assumed to run where it was built.
bool CpuRuns(Isa isa) {
#if defined(__x86_64__)
  __builtin_cpu_init();
  if (isa == Isa::kAvx2) return __builtin_cpu_supports("x86-64-v3");
  if (isa == Isa::kAvx512) return __builtin_cpu_supports("x86-64-v4");
  return true;
#else
  return isa == Isa::kGeneric || isa == Isa::kNative;
#endif
}

/// The compiled variants' names, narrowest first.
std::string CompiledNames() {
  std::string names;
  for (Isa isa : kCompiled) names = IsaName(isa) + (names.empty() ? "" : " " + names);
  return names;
}

struct Choice {
  Isa isa = Isa::kGeneric;
  bool forced = false;  // by MRTA_ISA
};

Choice Choose() {
  const char* wanted = std::getenv("MRTA_ISA");
  if (wanted && *wanted) {
    for (Isa isa : kCompiled) {
      if (std::string(wanted) != IsaName(isa)) continue;
      if (!CpuRuns(isa)) {
        throw std::runtime_error(std::string("MRTA_ISA=") + wanted + ": this CPU lacks " + Target(isa));
      }
      return {isa, true};
    }
    throw std::runtime_error(std::string("MRTA_ISA=") + wanted + ": this build holds the kernel variants " +
                             CompiledNames());
  }
  for (Isa isa : kCompiled) {
    if (CpuRuns(isa)) return {isa, false};
  }
  throw std::runtime_error("no kernel variant of this build (" + CompiledNames() + ") runs on this CPU");
}

const Choice& Chosen() {
  static const Choice choice = Choose();
  return choice;
}

}  // namespace

Isa ActiveIsa() { return Chosen().isa; }

const char* IsaName(Isa isa) {
  switch (isa) {
    case Isa::kGeneric: return "generic";
    case Isa::kAvx2: return "avx2";
    case Isa::kAvx512: return "avx512";
    case Isa::kNative: return "native";
  }
  return "?";
}

std::string DescribeActiveIsa() {
  const Choice& c = Chosen();
  return std::string(IsaName(c.isa)) + " (" + Target(c.isa) + "; this build holds " + CompiledNames() + "; " +
         (c.forced ? "forced by MRTA_ISA" : "chosen for this CPU") + ")";
}

}  // namespace mrta::infer
