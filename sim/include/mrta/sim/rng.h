// Random numbers that are identical on every platform (libstdc++, libc++/Emscripten).
// The standard engines are fully specified by the standard, the distributions are not,
// so every distribution used by the project is written here on top of the engines.
#pragma once

#include <cstdint>
#include <random>

namespace mrta::sim {

/// General-purpose seeded generator for policies, training and generators.
/// Copyable value; not thread safe (use one per thread).
class Rng {
 public:
  explicit Rng(uint64_t seed = 0) : m_engine(seed) {}

  /// Raw 64 random bits.
  uint64_t Bits() { return m_engine(); }

  /// Uniform double in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(m_engine() >> 11) * 0x1.0p-53; }

  /// Uniform double in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

  /// Uniform integer in [0, n), n >= 1, without modulo bias.
  uint64_t Below(uint64_t n) {
    const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
    uint64_t x = m_engine();
    while (x >= limit) x = m_engine();
    return x % n;
  }

  /// Approximately standard normal deviate: the sum of 12 uniforms minus 6 (Irwin-Hall),
  /// bounded to [-6, 6]. Arithmetic only, so bit-identical on every platform, unlike
  /// anything built on the C library's log/cos.
  double ApproxNormal() {
    double sum = 0.0;
    for (int i = 0; i < 12; ++i) sum += Uniform();
    return sum - 6.0;
  }

  /// Derives an independent stream for (seed, stream) — e.g. one per scenario index —
  /// so results do not depend on thread count or order.
  static Rng ForStream(uint64_t seed, uint64_t stream);

 private:
  std::mt19937_64 m_engine;
};

/// numpy's legacy RandomState as far as the authors' generator uses it:
/// np.random.seed(s) then np.random.uniform() / rand(). Bit-exact.
class NumpyLegacyRng {
 public:
  explicit NumpyLegacyRng(uint32_t seed) : m_engine(seed) {}

  /// numpy's random_sample(): 53-bit double from two consecutive 32-bit outputs.
  double RandomSample() {
    const uint64_t a = m_engine() >> 5;
    const uint64_t b = m_engine() >> 6;
    return (static_cast<double>(a) * 67108864.0 + static_cast<double>(b)) / 9007199254740992.0;
  }

 private:
  std::mt19937 m_engine;  // MT19937 with init_genrand(seed), as numpy's legacy seeding
};

}  // namespace mrta::sim
