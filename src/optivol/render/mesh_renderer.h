// Host side of rendering a tetrahedral mesh (issue 3), by cell traversal or by
// projected tetrahedra (render/projected_tetrahedra.cpp):
// set-up builds the per-tet records (points + neighbours), the inward-ordered
// boundary faces and their BVH once; per frame it decodes the options, picks
// the field (cached), builds the pre-integration table when that scheme is
// asked for (cached per TF), and walks one ray per pixel in parallel tiles.
#pragma once

#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "optivol/bulk_allocator.h"
#include "optivol/core/clip.h"
#include "optivol/field/tet_mesh.h"
#include "optivol/integrate/mesh_schemes.h"
#include "optivol/integrate/preintegration.h"
#include "optivol/light/shading_options.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/optics/transfer_function_2d.h"
#include "optivol/render.h"
#include "optivol/render/camera.h"
#include "optivol/render/mesh_shading.h"
#include "optivol/render/passes.h"
#include "optivol/traverse/bvh.h"

namespace optivol {

struct MeshFrame {
  MeshScheme scheme = MeshScheme::Linear;
  int width = 0, height = 0, threads = 0;
  float substep = 0;
  int gauss_n = 4;
  int preint_n = 128, preint_nl = 64;
  float ert_threshold = 1e-3f;
  Rgb background;
  std::vector<float> iso;
  float iso_opacity = 1;
  EaStop stop;  // samples per pixel (over 1: jittered in the pixel, a box filter) or the film's rules
  uint64_t seed = 0;
  bool skip_empty = true;
  bool simd = true;        // the linear scheme's pieces integrated in lanes (MeshLinearBatchEstimator)
  bool projected = false;  // method projected (else raycast)
  ClipRegion clip;         // --crop, --clip-plane (world): segments and fragments cut exactly
  // Local illumination (survey §3): the source term C becomes C L(n), the
  // normal from each tet's gradient or from least-squares vertex gradients.
  ShadingSetup shading;
  bool shaded = false, vertex_gradient = false, silhouette = false;
  // The sampled models (render/mesh_shading.h): a 2D TF, surface presence
  // (width default: the mean edge), a lighting TF, vicinity shading.
  Presence presence;
  bool tf2d = false, lighting_tf = false, sampled = false;
  float ltf_distance = 0;  // default: the mean edge
  int vicinity_radius = 4;
  // Refraction (render/mesh_refraction.h); the isovalues are its interfaces.
  RefractionSetup refraction;
};

namespace mesh_detail {
// A pixel's radiance and opacity 1 - T.
inline void put(Image& img, int x, int y, Rgb L, float T) {
  float* p = img.pixel(x, y);
  p[0] = L.x;
  p[1] = L.y;
  p[2] = L.z;
  p[3] = 1.0f - T;
}
// The frame's stats: time since t0, samples (or segments, fragments), rays.
inline void frame_stats(RenderStats* st, std::chrono::steady_clock::time_point t0, uint64_t samples, int w, int h) {
  if (!st) return;
  *st = {};
  st->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  st->samples = samples;
  st->rays = uint64_t(w) * uint64_t(h);
}
}  // namespace mesh_detail

class MeshRenderer {
 public:
  explicit MeshRenderer(std::shared_ptr<const TetMesh> mesh, int threads = 0);
  Image render(const TransferFunction& tf, const Camera& camera, const RenderOptions& options,
               RenderStats* stats = nullptr) const;
  void render_into(Image& out, const TransferFunction& tf, const Camera& camera, const RenderOptions& options,
                   RenderStats* stats = nullptr) const;
  // Options decoded for this mesh; throws optivol::Error naming the bad option.
  MeshFrame decode(const RenderOptions& o) const;

  const TetMesh& mesh() const { return *m_mesh; }
  Bbox bounds() const { return m_bounds; }
  double setup_seconds() const { return m_setup_seconds; }
  // Bytes of the render structures (tet records, points, faces, BVH).
  size_t bytes() const;
  float longest_edge() const { return m_l_max; }
  float mean_edge() const { return m_l_mean; }
  // Boundary faces and BVH over the renderer's point ids (see positions()).
  const BoundaryBvh& bvh() const { return m_bvh; }
  // Point positions in the renderer's order: tets and points are reordered
  // along a Morton curve so that a ray's consecutive cells share cache lines.
  const std::vector<Vec3>& positions() const { return m_positions; }
  // The view of the named field (empty: the first); for tests and tools.
  TetMeshView view(const std::string& field) const;

 private:
  struct FieldData {
    std::string name;
    bool per_cell = false;
    std::vector<MeshPoint> points;  // positions + this field (point fields)
    std::vector<float> cell;        // cell fields, in the renderer's tet order
    float lo = 0, hi = 0;
  };
  const FieldData& field(const std::string& name) const;
  // The range of the field's values over tet t (its four point values, or its cell value).
  void tet_range(const FieldData& fd, size_t t, float& lo, float& hi) const;
  // The face of tet t opposite vertex slot i, ordered to face into t.
  BoundaryFace inward_face(size_t t, int i) const;
  // The boundary of the walked tets (all, or those not marked inactive).
  std::vector<BoundaryFace> region_boundary(const uint8_t* inactive) const;
  // The tet holding p (-1: none), by brute force.
  int32_t locate(Vec3 p, int threads) const;
  // The tet holding a perspective camera's eye (-1: orthographic, or outside).
  int32_t eye_tet(const CameraView& cam, int threads) const;
  // Projected tetrahedra (render/projected_tetrahedra.cpp), on the same
  // region and optics as the ray caster.
  void render_projected(Image& img, const MeshFrame& f, const CameraView& cam, const TetMeshView& walk,
                        const MeshOptics& optics, const MeshShading& shading, RenderStats* stats) const;
  // The projections, MIP, MinIP and average (render/projection.h), exact on
  // the cell walk's linear segments (render/mesh_scattering.cpp).
  void render_projection(Image& img, const TransferFunction& tf, const Camera& camera, const RenderOptions& options,
                         RenderStats* stats) const;
  // The scattering estimators (render/mesh_scattering.cpp).
  void render_scattering(Image& img, const TransferFunction& tf, const Camera& camera, const RenderOptions& options,
                         RenderStats* stats) const;
  // Refraction: bent paths per pixel over the whole mesh.
  void render_refracted(Image& img, const MeshFrame& f, const CameraView& cam, const TetMeshView& mesh,
                        const MeshOptics& optics, const MeshShading& geo, RenderStats* stats) const;
  // The emission frame's set-up (render/mesh_renderer.cpp): the segment
  // optics (with the pre-integration table, cached per TF and field); the
  // walked region (tets whose range the TF, 2D TF and isovalues leave empty
  // are skipped; cached); the shading state.
  bool split_channels(const MeshFrame& f) const;
  MeshOptics bind_optics(const MeshFrame& f, const TransferFunction& tf, const FieldData& fd) const;
  TetMeshView walked_region(const MeshFrame& f, const TransferFunction& tf, const RenderOptions& options,
                            const FieldData& fd, const TetMeshView& mesh) const;
  struct MeshShadingState {
    MeshShading sh;
    std::vector<uint8_t> contour;  // sh's presence contour table points here
    std::shared_ptr<const BrdfTable> tables[2];
    std::shared_ptr<const Environment> env;
  };
  void bind_shading(MeshShadingState& state, const MeshFrame& f, const TransferFunction& tf,
                    const RenderOptions& options, const FieldData& fd, const TetMeshView& mesh) const;

  std::shared_ptr<const TetMesh> m_mesh;
  std::vector<TetRecord> m_tets;        // Morton order
  std::vector<Vec3> m_positions;        // Morton order
  std::vector<uint32_t> m_point_order;  // renderer point -> mesh point
  std::vector<uint32_t> m_tet_order;    // renderer tet -> mesh tet
  BoundaryBvh m_bvh;
  MemoryCharge m_charge;  // the records, points and BVH against the memory limit
  Bbox m_bounds;
  float m_l_max = 0, m_l_mean = 0;
  double m_setup_seconds = 0;
  mutable std::mutex m_mutex;
  mutable std::unique_ptr<FieldData> m_field;
  struct PreCache {
    std::vector<TfPoint> points;
    bool premultiplied = false;
    std::string field;
    int n = 0, nl = 0;
    std::unique_ptr<PreintegrationTable> table;
  };
  mutable PreCache m_pre;
  // Empty-space skipping, for the last TF, field and isovalues: tets where the
  // TF is zero over the tet's scalar range (and no isovalue lies in it) emit
  // nothing and attenuate nothing, so rays walk only the other tets, entering
  // them through the boundary of that region (its own BVH). Exact.
  struct EmptyCache {
    std::vector<TfPoint> points;
    bool premultiplied = false;
    std::string field;
    std::vector<float> iso;
    std::string tf2d;  // the 2D TF's content_key()
    std::vector<uint8_t> empty;
    size_t empty_count = 0;
    BoundaryBvh bvh;  // boundary of the non-empty tets
  };
  mutable EmptyCache m_empty;
  // Gradients of the last shaded field: per tet (cell) or per point (vertex).
  struct GradCache {
    std::string field;
    bool vertex = false;
    std::vector<Vec3> g;
  };
  mutable GradCache m_grad;
  mutable ShadingCache m_tables;
  struct VicinityCache {
    std::string field;
    int radius = 0;
    std::vector<float> v;
  };
  mutable VicinityCache m_vicinity;
  // Per-tet majorants of tau for the last TF and field (scattering estimators).
  struct MajorantCache {
    std::vector<TfPoint> points;
    std::string field;
    std::vector<float> maj, min;  // per tet: the largest and the least tau of the TF over its values
  };
  mutable MajorantCache m_majorant;
  // The per-tet majorants of tf's tau over field fd, cached (caller holds
  // m_mutex); m_majorant.min holds the minorants beside them.
  const std::vector<float>& majorants(const TransferFunction& tf, const FieldData& fd, int threads) const;

 public:
  // World-unit gradients of the named point field: each tet's own (the
  // gradient of its linear interpolant), or at each point the least-squares
  // fit over the edges of its tets; for tests. Call with no render running.
  const std::vector<Vec3>& gradients(const std::string& field, bool vertex) const;
  // Stewart's vicinity (survey §3.4) at every point of the named point field,
  // in the renderer's point order: the fraction of the 26 lattice directions
  // (offsets in {-1, 0, 1}^3 times the mean edge) along which none of the
  // first `radius` samples inside the mesh is denser than the point, by more
  // than float rounding of the interpolation (1e-6 of the field's range). The
  // samples are located by a walk from a tet of the point. Call with no
  // render running.
  const std::vector<float>& vicinity(const std::string& field, int radius) const;
  // The point field at world point p (false: outside the mesh), for tests.
  bool value_at(const std::string& field, Vec3 p, float& f) const;
};

}  // namespace optivol
