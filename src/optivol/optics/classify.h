// Classification (survey §2.2, end): turning the field into optical
// properties at a sample. Post-classification interpolates the scalar and then
// applies the transfer function (the default, and more accurate: the TF's
// sharp features survive between grid points); pre-classification applies the
// TF at the grid points and interpolates tau and C = tau c.
#pragma once

#include "optivol/field/grid.h"
#include "optivol/modes.h"
#include "optivol/optics/transfer_function.h"

namespace optivol {

// Classification: optivol/modes.h (a RenderOptions mode).

template <class T, Interpolation I>
struct PostClassifier {
  static constexpr Interpolation interpolation = I;
  GridView<T> grid;
  TransferFunctionView tf;
  OPTIVOL_HD OPTIVOL_INLINE void eval(Vec3 u, float& f, Optical& o) const {
    f = grid.template sample<I>(u);
    o = tf(f);
  }
};

// tau and the premultiplied C at one grid point.
struct OpticalVoxel {
  float tau, r, g, b;
};

template <Interpolation I>
struct PreClassifier {
  GridView<uint8_t> geometry;  // dims only; data unused
  const OpticalVoxel* voxels = nullptr;

  OPTIVOL_HD OPTIVOL_INLINE void eval(Vec3 u, float& f, Optical& o) const {
    f = 0.0f;  // no scalar survives pre-classification
    const GridView<uint8_t>& g = geometry;
    if constexpr (I == Interpolation::Nearest) {
      auto rc = [](float x, int n) {
        int i = int(x + 0.5f);
        return i < 0 ? 0 : (i > n - 1 ? n - 1 : i);
      };
      const OpticalVoxel& v = voxels[g.index(rc(u.x, g.nx), rc(u.y, g.ny), rc(u.z, g.nz))];
      o.tau = v.tau;
      o.C = Rgb(v.r, v.g, v.b);
    } else {
      float fx, fy, fz;
      const size_t sy = size_t(g.nx), sz = size_t(g.nx) * size_t(g.ny);
      const OpticalVoxel* p = voxels + GridView<uint8_t>::cell_index(u, g.nx, g.ny, g.nz, fx, fy, fz);
      float acc[4];
      for (int c = 0; c < 4; ++c) {
        auto ch = [&](size_t off) { return (&p[off].tau)[c]; };
        const float c00 = ch(0) + fx * (ch(1) - ch(0)), c10 = ch(sy) + fx * (ch(sy + 1) - ch(sy));
        const float c01 = ch(sz) + fx * (ch(sz + 1) - ch(sz));
        const float c11 = ch(sz + sy) + fx * (ch(sz + sy + 1) - ch(sz + sy));
        const float c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
        acc[c] = c0 + fz * (c1 - c0);
      }
      o.tau = acc[0];
      o.C = Rgb(acc[1], acc[2], acc[3]);
    }
  }
};

}  // namespace optivol
