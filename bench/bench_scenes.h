// The benchmark scenes of issue 2 §6, shared by the Google Benchmark program
// and the VTK comparison (which reads the files written by `make_blob_files`).
#pragma once

#include <cmath>
#include <memory>
#include <vector>

#include "optivol/field/synthetic.h"
#include "optivol/field/volume.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render/camera.h"

namespace optivol::bench {

// 128^3 float32 smooth Gaussian blobs on the unit box, values 0..1, zero at the faces.
inline float blob_field(float x, float y, float z) {
  const float c[6][3] = {{0.3f, 0.35f, 0.5f},  {0.68f, 0.62f, 0.45f}, {0.5f, 0.28f, 0.72f},
                         {0.42f, 0.72f, 0.3f}, {0.7f, 0.3f, 0.3f},    {0.3f, 0.7f, 0.72f}};
  float v = 0;
  for (const auto& p : c) {
    const float dx = x - p[0], dy = y - p[1], dz = z - p[2];
    v += std::exp(-(dx * dx + dy * dy + dz * dz) / (2 * 0.08f * 0.08f));
  }
  const float edge = 64.0f * x * (1 - x) * y * (1 - y) * z * (1 - z);
  return std::fmin(1.0f, v) * std::fmin(1.0f, 4.0f * edge);
}

inline std::shared_ptr<Volume> blob_volume(int n = 128) { return sample_unit_cube(n, blob_field, "blobs128"); }

// tau up to 20 per unit on the unit box.
inline TransferFunction blob_tf() {
  return TransferFunction({{0.0f, 0, 0, 0, 0},
                           {0.1f, 0, 0, 0, 0},
                           {0.3f, 0.9f, 0.4f, 0.1f, 3.0f},
                           {0.6f, 0.2f, 0.8f, 0.3f, 8.0f},
                           {1.0f, 1.0f, 1.0f, 1.0f, 20.0f}},
                          false);
}

inline Camera blob_camera() {
  Camera c;
  c.position = Vec3(0.5f, 0.5f, 3.2f);
  c.focal_point = Vec3(0.5f, 0.5f, 0.5f);
  c.view_up = Vec3(0, 1, 0);
  c.view_angle = 30;
  return c;
}

}  // namespace optivol::bench
