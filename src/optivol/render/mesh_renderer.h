// Host side of rendering a tetrahedral mesh by cell traversal (issue 3):
// set-up builds the per-tet records (points + neighbours), the inward-ordered
// boundary faces and their BVH once; per frame it decodes the options, picks
// the field (cached), builds the pre-integration table when that scheme is
// asked for (cached per TF), and walks one ray per pixel in parallel tiles.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "optivol/field/tet_mesh.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render.h"
#include "optivol/render/camera.h"
#include "optivol/render/mesh_schemes.h"
#include "optivol/render/preintegration.h"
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
  bool progress = false;
};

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
  const BoundaryBvh& bvh() const { return m_bvh; }
  // The view of the named field (empty: the first); for tests and tools.
  TetMeshView view(const std::string& field) const;

 private:
  struct FieldData {
    std::string name;
    bool per_cell = false;
    std::vector<MeshPoint> points;  // positions + this field (point fields)
    const float* cell = nullptr;    // cell fields: the mesh's values
    float lo = 0, hi = 0;
  };
  const FieldData& field(const std::string& name) const;

  std::shared_ptr<const TetMesh> m_mesh;
  std::vector<TetRecord> m_tets;
  BoundaryBvh m_bvh;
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
};

}  // namespace optivol
