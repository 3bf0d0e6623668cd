// Deterministic random numbers from (pixel, sample index, seed), never from
// thread identity (DESIGN.md §4, Determinism).
#pragma once

#include <cstdint>

#include "optivol/core/hd.h"

namespace optivol {

// SplitMix64 finaliser: a bijective 64-bit mix with good avalanche.
OPTIVOL_HD constexpr uint64_t mix64(uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Uniform in [0, 1) from the three keys, using the top 24 bits so that the
// float is exact and strictly below 1.
OPTIVOL_HD constexpr float uniform01(uint64_t pixel, uint64_t sample, uint64_t seed) {
  const uint64_t h = mix64(mix64(mix64(seed) ^ pixel) ^ (sample * 0xD1B54A32D192ED03ull));
  return static_cast<float>(h >> 40) * (1.0f / 16777216.0f);
}

}  // namespace optivol
