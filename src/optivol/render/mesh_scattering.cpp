// The scattering estimators on a tetrahedral mesh: the mesh medium
// (medium/mesh_medium.h) over the exact cell walk, with per-tet majorants of
// the TF's tau. Compiled with -ffp-contract=off like every walk
// (traverse/tet_walk.h).
#include <algorithm>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/error.h"
#include "optivol/medium/mesh_medium.h"
#include "optivol/render/mesh_renderer.h"
#include "optivol/render/pick.h"
#include "optivol/render/projection.h"
#include "optivol/render/scattering_render.h"

namespace optivol {

const std::vector<float>& MeshRenderer::majorants(const TransferFunction& tf, const FieldData& fd, int threads) const {
  // Caller holds m_mutex.
  if (m_majorant.maj.empty() || m_majorant.points != tf.points() || m_majorant.field != fd.name) {
    const size_t nt = m_tets.size(), block = 4096;
    m_majorant.maj.resize(nt);
    m_majorant.min.resize(nt);
    parallel_for((nt + block - 1) / block, threads, [&](size_t b) {
      for (size_t t = b * block; t < std::min(nt, (b + 1) * block); ++t) {
        float lo, hi;
        tet_range(fd, t, lo, hi);
        m_majorant.maj[t] = tf.max_tau(lo, hi);
        m_majorant.min[t] = tf.min_tau(lo, hi);
      }
    });
    m_majorant.points = tf.points();
    m_majorant.field = fd.name;
  }
  return m_majorant.maj;
}

void MeshRenderer::render_projection(Image& img, const TransferFunction& tf, const Camera& camera,
                                     const RenderOptions& options, RenderStats* stats) const {
  const auto t0 = std::chrono::steady_clock::now();
  check_projection_options(options, tf);
  if (options.method != MeshMethod::Raycast)
    fail("method", "the projections trace rays through the cells (method raycast)");
  const MeshFrame f = decode(options);
  const CameraView cv = camera.view();
  const CentreCamera cam{cv};
  std::lock_guard<std::mutex> lock(m_mutex);
  MeshMedium m;
  m.mesh = view(options.field);  // every tet: a projection sees values where tau is 0 too
  m.eye_tet = eye_tet(cv, f.threads);
  m.clip = decode_clip(options);
  if (stats) *stats = {};
  SampleCount total;
  const ProjectionEstimator<MeshMedium> est{&m, projection_setup(options, tf, 0.0f)};
  render_ea_frame(f.stop, f.width, f.height, f.threads, img, stats, image_tiles(cam, est, f.seed, f.threads, total));
  frame_stats(stats, t0, total.samples, img);
}

void MeshRenderer::render_scattering(Image& img, const TransferFunction& tf, const Camera& camera,
                                     const RenderOptions& options, RenderStats* stats) const {
  const CameraView cam = camera.view();
  ScatteringFrame f;
  decode_scattering(options, cam, tf, f);
  if (options.method != MeshMethod::Raycast)
    fail("method", "the scattering estimators trace rays through the cells (method raycast)");
  std::lock_guard<std::mutex> lock(m_mutex);
  const TetMeshView mesh = view(options.field);
  const FieldData& fd = field(options.field);
  MeshMedium m;
  m.mesh = mesh;
  m.majorant = majorants(tf, fd, options.threads).data();
  // A grey TF's minorants bound sigma_t below (per-channel tau: the grey tau
  // is the channels' maximum, no lower bound of each).
  m.minorant = tf.extinction() ? nullptr : m_majorant.min.data();
  m.eye_tet = eye_tet(cam, options.threads);
  m.optics = f.optics;
  m.clip = decode_clip(options);
  render_scattering_passes(m, cam, f, img, stats);
}

}  // namespace optivol
