// Host owner of a regular grid: storage (memory-mapped or decoded) plus
// geometry. Kernels get a GridView<T> from it.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "optivol/bulk_allocator.h"
#include "optivol/core/affine.h"
#include "optivol/field/grid.h"

namespace optivol {

size_t dtype_size(DType t);
const char* dtype_name(DType t);
// Parses "uint8", "int16", "uint16", "float32" (and common aliases); throws naming `where`.
DType parse_dtype(const std::string& s, const std::string& where);

enum class AnatomicalFrame : uint8_t { None, RAS, LPS };

struct GridGeometry {
  std::array<int64_t, 3> dims{0, 0, 0};
  Vec3 spacing{1, 1, 1};
  Vec3 origin{0, 0, 0};
  // Direction cosines (row-major, columns the world directions of the index
  // axes), as VTK's and ITK's direction matrix: index (i, j, k) sits at
  // origin + D diag(spacing) (i, j, k). Identity for axis-aligned grids.
  std::array<float, 9> direction{1, 0, 0, 0, 1, 0, 0, 0, 1};
  // The anatomical frame of the world coordinates above, as the file
  // declares it: NIfTI is RAS by definition; NRRD's `space` names one; DICOM
  // and MetaImage (ITK's physical space) are LPS. None: no anatomy declared
  // (VTK image data, raw + sidecar, NRRD without `space`).
  AnatomicalFrame frame = AnatomicalFrame::None;
  bool axis_aligned() const { return direction == std::array<float, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1}; }
  // index (i, j, k) -> origin + D diag(spacing) (i, j, k).
  Affine3 index_to_world() const;
  // The world box of the grid's 8 corner samples.
  Bbox world_bounds() const;
};

// Sets spacing, direction and origin from an index-to-world affine
// x = M (i, j, k) + t (M row-major): spacing the lengths of M's columns,
// direction the columns over their lengths (orthonormal unless M shears).
// Throws naming `source` when M or t is not finite, a column is zero or M is
// singular.
void set_index_to_world(GridGeometry& g, const double M[9], const double t[3], const std::string& source);

// The orientation code of the index axes: for each of i, j, k the anatomical
// direction it points to most (nibabel's aff2axcodes: "RAS", "LAS", "LPI",
// ...), each world axis used once. The letters name anatomy, so they are the
// same in an RAS and an LPS world; signed world axes ("+x-y+z") where the
// frame is none.
std::string orientation_code(const GridGeometry& g);
const char* frame_name(AnatomicalFrame f);

// The world frame the renderer works in (--world): RAS (3D Slicer's world;
// files in LPS are converted), LPS (DICOM's and ITK's; RAS files converted),
// or index (the grid's own index space: sample (i, j, k) at (i, j, k), unit
// spacing). Files without an anatomical frame keep their coordinates under
// ras and lps.
enum class WorldFrame : uint8_t { RAS, LPS, Index };
WorldFrame parse_world_frame(const std::string& s, const std::string& where);
const char* world_frame_name(WorldFrame w);
// `g` in world frame w (frame updated: RAS, LPS, or None for index).
GridGeometry in_world(const GridGeometry& g, WorldFrame w);

// Checks dims (each >= 2, product without overflow, below a sane memory bound),
// spacing (finite, > 0) and origin (finite); throws naming `source`.
// Returns the number of samples.
size_t validate_geometry(const GridGeometry& g, DType t, const std::string& source);

class Volume {
 public:
  // `data` must hold dims[0]*dims[1]*dims[2] samples of `dtype`, x fastest,
  // kept alive by `keepalive`. Scans the samples once for the value range and
  // rejects NaN/Inf samples (naming the first bad sample and `source`).
  Volume(DType dtype, const GridGeometry& geometry, const void* data, std::shared_ptr<const void> keepalive,
         std::string source);

  DType dtype() const { return m_dtype; }
  const GridGeometry& geometry() const { return m_geom; }
  const std::string& source() const { return m_source; }
  size_t sample_count() const { return m_count; }
  const void* data() const { return m_data; }
  // The data's values: slope * stored + intercept (NIfTI scl_slope/scl_inter,
  // DICOM rescale), where the kernels read the stored samples and the
  // renderer folds the rescale into the TF's value axis
  // (GridRenderer::render_into).
  float value_min() const { return m_slope > 0 ? physical(m_min) : physical(m_max); }
  float value_max() const { return m_slope > 0 ? physical(m_max) : physical(m_min); }
  float value_at(size_t index) const { return physical(stored_at(index)); }
  float stored_at(size_t index) const;
  double slope() const { return m_slope; }
  double intercept() const { return m_intercept; }
  bool rescaled() const { return m_slope != 1.0 || m_intercept != 0.0; }
  float physical(float stored) const { return float(m_slope * double(stored) + m_intercept); }
  // Sets the rescale (finite, slope != 0); throws naming the source.
  void set_rescale(double slope, double intercept);
  // Places the volume in world frame w (in_world).
  void place_in(WorldFrame w) { m_geom = in_world(m_geom, w); }

  template <class T>
  GridView<T> view() const {
    GridView<T> v;
    v.data = static_cast<const T*>(m_data);
    v.nx = int32_t(m_geom.dims[0]);
    v.ny = int32_t(m_geom.dims[1]);
    v.nz = int32_t(m_geom.dims[2]);
    v.origin = m_geom.origin;
    v.spacing = m_geom.spacing;
    v.inv_spacing = Vec3(1.0f / m_geom.spacing.x, 1.0f / m_geom.spacing.y, 1.0f / m_geom.spacing.z);
    return v;
  }

  Bbox bounds() const { return view<uint8_t>().bounds(); }

 private:
  DType m_dtype;
  GridGeometry m_geom;
  const void* m_data;
  std::shared_ptr<const void> m_keepalive;
  std::string m_source;
  size_t m_count = 0;
  float m_min = 0, m_max = 0;  // of the stored samples
  double m_slope = 1, m_intercept = 0;
};

// Makes an owned float32 volume (tests, synthetic data, conversions).
std::shared_ptr<Volume> make_float_volume(const GridGeometry& g, std::shared_ptr<std::vector<float>> samples,
                                          std::string source);
std::shared_ptr<Volume> make_float_volume(const GridGeometry& g,
                                          std::shared_ptr<std::vector<float, BulkAllocator<float>>> samples,
                                          std::string source);

}  // namespace optivol
