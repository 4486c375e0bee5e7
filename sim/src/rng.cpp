#include "mrta/sim/rng.h"

namespace mrta::sim {

Rng Rng::ForStream(uint64_t seed, uint64_t stream) {
  // SplitMix64 finaliser over (seed, stream): well-mixed, distinct seeds per stream.
  uint64_t z = seed * 0x9E3779B97F4A7C15ull + (stream + 1) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return Rng(z);
}

}  // namespace mrta::sim
