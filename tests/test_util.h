// Shared helpers for the tests: synthetic volumes with known answers and a
// one-line render call.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "optivol/field/synthetic.h"
#include "optivol/field/volume.h"
#include "optivol/image.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render.h"
#include "optivol/render/camera.h"
#include "optivol/traverse/macrocell.h"

namespace optivol::test {

// A float volume over [0,1]^3 (n samples per axis) with samples f(x, y, z).
inline std::shared_ptr<Volume> unit_volume(int n, const std::function<float(float, float, float)>& f) {
  return sample_unit_cube(n, f, "test volume");
}

// Smooth Gaussian blobs in [0,1]^3, zero at the faces (the bench's field).
inline float blobs(float x, float y, float z) {
  const float c[4][3] = {{0.35f, 0.4f, 0.5f}, {0.65f, 0.6f, 0.45f}, {0.5f, 0.3f, 0.7f}, {0.45f, 0.7f, 0.3f}};
  float v = 0;
  for (const auto& p : c) {
    const float dx = x - p[0], dy = y - p[1], dz = z - p[2];
    v += std::exp(-(dx * dx + dy * dy + dz * dz) / (2 * 0.09f * 0.09f));
  }
  const float edge = 16.0f * x * (1 - x) * y * (1 - y) * z * (1 - z) / 0.25f;  // 0 at faces
  return std::fmin(1.0f, v) * std::fmin(1.0f, edge);
}

// One ray along +z through (x, y), orthographic, 1x1 pixels.
inline Camera axis_camera(float x = 0.5f, float y = 0.5f) {
  Camera c;
  c.position = Vec3(x, y, -1);
  c.focal_point = Vec3(x, y, 0);
  c.view_up = Vec3(0, 1, 0);
  c.parallel_scale = 1e-6f;
  return c;
}

// One ray along +x through (y, z), orthographic, 1x1 pixels.
inline Camera x_axis_camera(float y = 0.5f, float z = 0.5f) {
  Camera c;
  c.position = Vec3(-1, y, z);
  c.focal_point = Vec3(0.5f, y, z);
  c.view_up = Vec3(0, 0, 1);
  c.parallel_scale = 1e-6f;
  return c;
}

// A grey TF of constant tau 2 over [0, 1] (an optical depth of 2 across the
// unit cube).
inline TransferFunction grey_slab_tf() {
  return TransferFunction({{0.0f, 0.5f, 0.5f, 0.5f, 2}, {1.0f, 0.5f, 0.5f, 0.5f, 2}}, false);
}

// A camera seeing the whole unit cube from an oblique direction.
inline Camera oblique_camera() {
  Camera c;
  c.position = Vec3(2.2f, 1.6f, -1.8f);
  c.focal_point = Vec3(0.5f, 0.5f, 0.5f);
  c.view_up = Vec3(0, 1, 0);
  c.view_angle = 30;
  return c;
}

// The blob scene's TF: tau up to 20 per unit, colour varying with the value.
inline TransferFunction blob_tf() {
  return TransferFunction({{0.0f, 0, 0, 0, 0},
                           {0.15f, 0, 0, 0, 0},
                           {0.3f, 0.9f, 0.4f, 0.1f, 4.0f},
                           {0.6f, 0.2f, 0.8f, 0.3f, 10.0f},
                           {1.0f, 1.0f, 1.0f, 1.0f, 20.0f}},
                          false);
}

inline RenderOptions exact_options(int w = 1, int h = 1) {
  RenderOptions o;
  o.width = w;
  o.height = h;
  o.jitter = false;
  o.ert_threshold = 0;
  o.threads = 1;
  return o;
}

inline double max_abs_diff(const Image& a, const Image& b) {
  double m = 0;
  for (size_t i = 0; i < a.rgba.size(); ++i) m = std::fmax(m, std::fabs(double(a.rgba[i]) - double(b.rgba[i])));
  return m;
}

// Directory holding the fetched real data (set by CMake).
inline std::string data_dir() { return OPTIVOL_TEST_DATA_DIR; }
// A file of the fetched real data, by its name under data_dir().
inline std::string data(const std::string& name) { return data_dir() + "/" + name; }

// A cube grid of side 1.8 about (0.5, 0.5, 0.5) with n points per axis,
// turned 30 degrees about z and then 20 about x (D = Rx Rz, a direction
// matrix that is no signed permutation), so that it contains the unit cube;
// its samples are the world field f = z, which trilinear interpolation
// reproduces exactly on any affine lattice.
inline std::shared_ptr<Volume> rotated_z_volume(int n = 19) {
  const double pi = 3.14159265358979323846, az = 30 * pi / 180, ax = 20 * pi / 180;
  const double Rz[9] = {std::cos(az), -std::sin(az), 0, std::sin(az), std::cos(az), 0, 0, 0, 1};
  const double Rx[9] = {1, 0, 0, 0, std::cos(ax), -std::sin(ax), 0, std::sin(ax), std::cos(ax)};
  double R[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      R[3 * i + j] = 0;
      for (int k = 0; k < 3; ++k) R[3 * i + j] += Rx[3 * i + k] * Rz[3 * k + j];
    }
  GridGeometry geo;
  geo.dims = {n, n, n};
  const float h = 1.8f / float(n - 1);
  geo.spacing = Vec3(h, h, h);
  for (int k = 0; k < 9; ++k) geo.direction[size_t(k)] = float(R[k]);
  // origin = centre - R (0.9, 0.9, 0.9)
  geo.origin = Vec3(0.5f - float(0.9 * (R[0] + R[1] + R[2])), 0.5f - float(0.9 * (R[3] + R[4] + R[5])),
                    0.5f - float(0.9 * (R[6] + R[7] + R[8])));
  auto samples = std::make_shared<std::vector<float>>(size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        (*samples)[size_t(i) + size_t(n) * (size_t(j) + size_t(n) * size_t(k))] =
            float(geo.origin.z + h * (R[6] * i + R[7] * j + R[8] * k));
  return make_float_volume(geo, samples, "rotated");
}

// Orthographic, looking down -z at the unit square [0,1]^2 (image x along +x).
inline Camera top_camera() {
  Camera c;
  c.position = Vec3(0.5f, 0.5f, 3);
  c.focal_point = Vec3(0.5f, 0.5f, 0.5f);
  c.view_up = Vec3(0, 1, 0);
  c.parallel_scale = 0.5f;
  return c;
}

// Does a film's standard-error image match the spread of independent runs?
// Over K runs with different seeds: the empirical variance of each pixel's
// mean (channel c), summed over pixels, over the sum of the predicted se^2
// averaged over runs. E[ratio] = 1; its relative spread is about
// sqrt(2 / (pixels x (K - 1))) for light-tailed samples.
struct SpreadRatio {
  std::vector<double> sum, sum2, pred;
  int runs = 0;
  void add(const Image& mean, const Image& se, int c) {
    const size_t n = size_t(mean.width) * size_t(mean.height);
    if (sum.empty()) sum.assign(n, 0), sum2.assign(n, 0), pred.assign(n, 0);
    for (size_t i = 0; i < n; ++i) {
      const double m = mean.rgba[4 * i + size_t(c)], e = se.rgba[4 * i + size_t(c)];
      sum[i] += m;
      sum2[i] += m * m;
      pred[i] += e * e;
    }
    ++runs;
  }
  double predicted() const {
    double p = 0;
    for (double v : pred) p += v / runs;
    return p;
  }
  double ratio() const {
    double emp = 0;
    for (size_t i = 0; i < sum.size(); ++i) {
      const double mean = sum[i] / runs;
      emp += (sum2[i] - runs * mean * mean) / (runs - 1);
    }
    return emp / predicted();
  }
};

// Per-macrocell value ranges on an n^3 macrocell grid (or n x ny x nz),
// x fastest: what EmptyMask reads of a Macrocells (traverse/macrocell.h).
struct MaskRanges {
  int32_t n;
  std::vector<float> l, h;
  int32_t ny = 0, nz = 0;  // 0: n
  int32_t mx() const { return n; }
  int32_t my() const { return ny ? ny : n; }
  int32_t mz() const { return nz ? nz : n; }
  size_t size() const { return l.size(); }
  float lo(size_t i) const { return l[i]; }
  float hi(size_t i) const { return h[i]; }
};

// The empty mask of ranges r (a macrocell is empty where its maximum is 0),
// with its leap distances, built serially.
inline EmptyMask mask_of(const MaskRanges& r) {
  return EmptyMask(
      r, [](float, float hi) { return hi == 0.0f; },
      [](size_t m, auto&& fn) {
        for (size_t i = 0; i < m; ++i) fn(i);
      });
}

}  // namespace optivol::test
