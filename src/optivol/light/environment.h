// Environment-map lighting (survey §3.4): a latitude–longitude HDR map of the
// radiance L(w) arriving from every direction, z up: row v = theta / pi
// (theta from +z, row 0 at the top), column u = phi / (2 pi), phi =
// atan2(y, x). For local illumination it is prefiltered once into small
// lat-long maps, each a convolution of L with a lobe:
//  - diffuse:  D(n) = (1/pi) int L(w) max(0, n.w) dw, so a Lambertian sample
//              reflects kd D(n) (kd L0 under a uniform sky L0);
//  - specular: S(r) = ((s+1)/(2 pi)) int L(w) max(0, r.w)^s dw, the normalized
//              Phong lobe about the mirror direction r; a sample adds ks S(r);
//  - phase:    P(v) = int L(w) p(-w.v) dw, the radiance a medium of phase
//              function p scatters toward the eye v (L0 under a uniform sky,
//              as a light of intensity L0 gives with the lights' 4 pi p).
// Prefiltering is a brute-force sum over a 128 x 64 resampling of the map
// (solid-angle weighted), exact for a uniform map to float rounding.
// Models with no prefiltered lobe (tabulated BRDFs, Gooch) see the map as
// kEnvLights directional lights by Debevec's median cut (2005): the map is
// split recursively, each region across its longer angular side at the
// median of its energy (luminance times solid angle), into regions of equal
// energy; each becomes a light from its energy centroid with intensity
// (1/pi) int_region L dw, the irradiance it sends (a Lambertian sample then
// reflects kd sum_k E_k max(0, n.l_k), kd D(n) in the limit).
constexpr int kEnvLights = 32;
#pragma once

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "optivol/core/vec.h"
#include "optivol/light/lights.h"
#include "optivol/optics/phase.h"

namespace optivol {

struct LatLongView {
  const float* rgb = nullptr;  // w x h RGB, row 0 at theta = 0
  int32_t w = 0, h = 0;
  // The map is in world directions. A renderer that works in a grid's own
  // frame (render/grid_placement.h) sets `turn` to that frame's local-to-world
  // rotation (row-major), and lookups take local directions.
  bool turned = false;
  float turn[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  // Bilinear lookup in direction d (unit), periodic in phi.
  OPTIVOL_HD inline Rgb operator()(Vec3 d) const {
    if (turned)
      d = Vec3(turn[0] * d.x + turn[1] * d.y + turn[2] * d.z, turn[3] * d.x + turn[4] * d.y + turn[5] * d.z,
               turn[6] * d.x + turn[7] * d.y + turn[8] * d.z);
    constexpr float inv_pi = 0.31830988618f, inv_2pi = 0.15915494309f;
    const float th = std::acos(d.z < -1.0f ? -1.0f : (d.z > 1.0f ? 1.0f : d.z));
    float ph = std::atan2(d.y, d.x);
    if (ph < 0.0f) ph += 6.28318530718f;
    const float x = ph * inv_2pi * float(w) - 0.5f, y = th * inv_pi * float(h) - 0.5f;
    int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    const float fx = x - float(x0), fy = y - float(y0);
    auto at = [&](int xi, int yi) {
      xi = ((xi % w) + w) % w;
      yi = yi < 0 ? 0 : (yi > h - 1 ? h - 1 : yi);
      const float* p = rgb + (size_t(yi) * size_t(w) + size_t(xi)) * 3;
      return Rgb(p[0], p[1], p[2]);
    };
    const Rgb a = at(x0, y0) * (1.0f - fx) + at(x0 + 1, y0) * fx;
    const Rgb b = at(x0, y0 + 1) * (1.0f - fx) + at(x0 + 1, y0 + 1) * fx;
    return a * (1.0f - fy) + b * fy;
  }
};

// The prefiltered maps a frame reads (data owned by Environment).
struct EnvironmentView {
  LatLongView diffuse, specular, phase;
  LatLongView radiance;           // the map itself, unfiltered: what refracted paths leaving the volume see
  const Light* lights = nullptr;  // the median-cut lights (directional)
  int32_t nlights = 0;
  float intensity = 1;
  bool on() const { return diffuse.rgb != nullptr; }
};

class Environment {
 public:
  // Reads a lat-long map (.pfm, or .exr where built; not 8-bit formats);
  // throws naming the file.
  Environment(const std::string& path, float shininess, PhaseFunction phase, float g, bool use_phase);
  // From radiance samples already in memory (tests).
  Environment(int w, int h, std::vector<float> rgb, float shininess, PhaseFunction phase, float g, bool use_phase);
  EnvironmentView view(float intensity) const;
  // The median-cut lights, for tests.
  const std::vector<Light>& lights() const { return m_lights; }

 private:
  void prefilter(int w, int h, const std::vector<float>& rgb, float shininess, PhaseFunction phase, float g,
                 bool use_phase);
  void median_cut(int rw, int rh, const std::vector<Vec3>& dir, const std::vector<Rgb>& rad,
                  const std::vector<double>& dw);
  std::vector<float> m_diffuse, m_specular, m_phase, m_radiance;
  std::vector<Light> m_lights;
  int m_dw = 0, m_dh = 0, m_sw = 0, m_sh = 0, m_rw = 0, m_rh = 0;
};

}  // namespace optivol
