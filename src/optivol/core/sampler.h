// A stream of uniform numbers for one pixel sample, keyed by (pixel, sample
// index, seed) and a draw counter, never by thread identity (DESIGN.md §4,
// Determinism): the same scene and seed give the same image on any number of
// threads. Each draw hashes the key with the counter (SplitMix64's
// finaliser), so streams of different samples are independent for practical
// purposes and a path of any length draws without a period to run into.
#pragma once

#include <cstdint>

#include "optivol/core/rng.h"

namespace optivol {

struct Sampler {
  static constexpr uint64_t kGolden = 0x9E3779B97F4A7C15ull;
  uint64_t key = 0;
  uint64_t counter = 0;

  OPTIVOL_HD Sampler(uint64_t pixel, uint64_t sample, uint64_t seed)
      : key(mix64(mix64(mix64(seed ^ 0x5851F42D4C957F2Dull) ^ pixel) ^ (sample * 0xD1B54A32D192ED03ull))) {}

  // The emission-absorption stream: its first draw is uniform01(pixel,
  // sample, seed), the ray-start jitter that emission-absorption images have
  // always used (core/rng.h), so those images are unchanged on the film's
  // tile loop; later draws continue the same hash sequence.
  OPTIVOL_HD static Sampler jitter_stream(uint64_t pixel, uint64_t sample, uint64_t seed) {
    Sampler s;
    s.key = (mix64(mix64(seed) ^ pixel) ^ (sample * 0xD1B54A32D192ED03ull)) - kGolden;
    return s;
  }

  // Uniform in [0, 1), exact in float (24 bits).
  OPTIVOL_HD float next() {
    const uint64_t h = mix64(key + (++counter) * kGolden);
    return static_cast<float>(h >> 40) * (1.0f / 16777216.0f);
  }
  OPTIVOL_HD float operator()() { return next(); }

 private:
  OPTIVOL_HD Sampler() = default;
};

}  // namespace optivol
