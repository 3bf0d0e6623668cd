// Public facade: render a regular grid with the emission-absorption model.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "optivol/image.h"

namespace optivol {

class Volume;
class TransferFunction;
struct Camera;

struct RenderOptions {
  int width = 512;
  int height = 512;
  std::string scheme = "exact";             // riemann | exact | taylor (survey §2.2–2.3)
  std::string interpolation = "trilinear";  // trilinear | nearest
  std::string classify = "post";            // post | pre
  std::string order = "front-to-back";      // front-to-back | back-to-front
  float step = 0;                           // world units; <= 0: half the smallest spacing
  float ert_threshold = 1e-3f;              // early ray termination when T < this (front to back); 0 = off
  bool empty_space_skipping = true;
  bool jitter = true;  // jittered ray start, from (pixel, sample, seed)
  int samples = 1;     // samples per pixel (jitter + averaging)
  uint64_t seed = 0;
  int threads = 0;  // 0: all cores
  std::array<float, 3> background{0, 0, 0};
  bool progress = false;  // progress bar on stderr for renders over a second
  bool simd = true;       // CPU packet kernel where it applies (same image within float rounding)
};

struct RenderStats {
  double seconds = 0;    // render time, loading excluded
  uint64_t samples = 0;  // field samples taken
  uint64_t rays = 0;
  double samples_per_second() const { return seconds > 0 ? double(samples) / seconds : 0; }
};

// Throws optivol::Error on invalid options.
Image render(const Volume& volume, const TransferFunction& tf, const Camera& camera, const RenderOptions& options,
             RenderStats* stats = nullptr);

}  // namespace optivol
