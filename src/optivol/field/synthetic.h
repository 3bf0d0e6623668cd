// Synthetic volumes for tests and benchmarks: a function sampled on the
// vertices of an n^3 grid over the unit cube (vertex-centred, x fastest).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "optivol/field/volume.h"

namespace optivol {

template <class F>
std::shared_ptr<Volume> sample_unit_cube(int n, F&& f, std::string name) {
  GridGeometry g;
  g.dims = {n, n, n};
  const float h = 1.0f / float(n - 1);
  g.spacing = Vec3(h, h, h);
  auto s = std::make_shared<std::vector<float>>(size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        (*s)[size_t(i) + size_t(n) * (size_t(j) + size_t(n) * k)] = f(float(i) * h, float(j) * h, float(k) * h);
  return make_float_volume(g, s, std::move(name));
}

}  // namespace optivol
