#include "optivol/render/mesh_renderer.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/error.h"
#include "optivol/math/gauss_legendre.h"
#include "optivol/render/channel_split.h"
#include "optivol/render/mesh_estimators.h"
#include "optivol/render/mesh_refraction.h"
#include "optivol/render/pick.h"
#include "optivol/util/progress.h"

namespace optivol {

namespace {
// Pixel centres for one sample per pixel (today's images), a box filter
// over the pixel for more (antialiasing).
BoxCamera pixel_camera(const CameraView& cam, const MeshFrame& f) { return {cam, f.stop.stop.max_samples > 1}; }
void finish_stats(RenderStats* stats, std::chrono::steady_clock::time_point t0, const MeshTally& t, const MeshFrame& f,
                  const Image& img) {
  if (!stats) return;
  const int spp = stats->samples_per_pixel;
  const double err = stats->std_error;
  const std::shared_ptr<Image> err_img = stats->error_image;
  mesh_detail::frame_stats(stats, t0, t.samples, f.width, f.height);
  stats->rays *= uint64_t(img.samples_per_pixel);
  stats->ties = t.ties;
  stats->aborted_rays = t.aborted;
  stats->samples_per_pixel = spp;
  stats->std_error = err;
  stats->error_image = err_img;
}

}  // namespace

namespace {
// Interleaves the low 21 bits of x, y, z (Morton order).
uint64_t spread(uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

}  // namespace

MeshRenderer::MeshRenderer(std::shared_ptr<const TetMesh> mesh, int threads) : m_mesh(std::move(mesh)) {
  const auto t0 = std::chrono::steady_clock::now();
  const TetMesh& m = *m_mesh;
  if (m.tets.empty()) fail(m.source(), "the mesh has no tetrahedra to render");
  if (m.neighbors().size() != m.tets.size()) fail(m.source(), "the mesh was not finalized (no adjacency)");
  if (m.tets.size() > size_t(INT32_MAX) || m.points.size() > size_t(INT32_MAX))
    fail(m.source(), "the mesh is too large for 32-bit tet and point indices");
  const size_t nt = m.tets.size(), np = m.points.size();
  // The set-up's working set (the Morton orders and maps, the records, edge
  // statistics: 68 bytes a tet and 36 a point) against the memory limit
  // before it is built; then what the renderer keeps, counted while it lives.
  m_charge = MemoryCharge(m.source(), "the renderer's records of its " + std::to_string(nt) + " tetrahedra",
                          nt * 68 + np * 36);
  Vec3 lo(FLT_MAX), hi(-FLT_MAX);
  for (const Vec3& p : m.points) lo = vmin(lo, p), hi = vmax(hi, p);
  m_bounds = {lo, hi};
  const Vec3 ext = hi - lo;
  const float scale = 2097151.0f / std::max({ext.x, ext.y, ext.z, 1e-30f});
  auto key = [&](Vec3 p) {
    const Vec3 q = (p - lo) * scale;
    return spread(uint64_t(q.x)) | spread(uint64_t(q.y)) << 1 | spread(uint64_t(q.z)) << 2;
  };
  // Points, then tets (by centroid) along the Morton curve.
  std::vector<std::pair<uint64_t, uint32_t>> order(np);
  parallel_blocks(np, threads, [&](size_t i) { order[i] = {key(m.points[i]), uint32_t(i)}; });
  parallel_sort(order, threads);
  m_point_order.resize(np);
  m_positions.resize(np);
  std::vector<int32_t> pmap(np);
  for (size_t i = 0; i < np; ++i) {
    m_point_order[i] = order[i].second;
    pmap[order[i].second] = int32_t(i);
    m_positions[i] = m.points[order[i].second];
  }
  order.resize(nt);
  parallel_blocks(nt, threads, [&](size_t t) {
    Vec3 c;
    for (int k = 0; k < 4; ++k) c += m.points[size_t(m.tets[t][size_t(k)])];
    order[t] = {key(c * 0.25f), uint32_t(t)};
  });
  parallel_sort(order, threads);
  m_tet_order.resize(nt);
  std::vector<int32_t> tmap(nt);
  for (size_t i = 0; i < nt; ++i) {
    m_tet_order[i] = order[i].second;
    tmap[order[i].second] = int32_t(i);
  }
  std::vector<std::pair<uint64_t, uint32_t>>().swap(order);

  m_tets.resize(nt);
  std::vector<double> edge_sum(nt);
  std::vector<float> edge_max(nt);
  parallel_blocks(nt, threads, [&](size_t t) {
    TetRecord& r = m_tets[t];
    const size_t src = m_tet_order[t];
    for (int k = 0; k < 4; ++k) {
      r.v[k] = pmap[size_t(m.tets[src][size_t(k)])];
      const int32_t nb = m.neighbors()[src][size_t(k)];
      r.nb[k] = nb < 0 ? -1 : tmap[size_t(nb)];
    }
    double s = 0;
    float mx = 0;
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) {
        const float l = length(m_positions[size_t(r.v[a])] - m_positions[size_t(r.v[b])]);
        s += l;
        mx = std::max(mx, l);
      }
    edge_sum[t] = s / 6;
    edge_max[t] = mx;
  });
  double mean = 0;
  for (size_t t = 0; t < nt; ++t) {
    mean += edge_sum[t];
    m_l_max = std::max(m_l_max, edge_max[t]);
  }
  m_l_mean = float(mean / double(nt));
  m_bvh = build_boundary_bvh(region_boundary(nullptr), m_positions);
  m_charge.set(bytes());
  m_setup_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

BoundaryFace MeshRenderer::inward_face(size_t t, int i) const {
  // Ordered so that a ray entering the tet through the face has all three
  // edge products positive (traverse/tet_walk.h).
  return optivol::inward_face(m_tets[t], int32_t(t), i, [&](int32_t v) { return m_positions[size_t(v)]; });
}

std::vector<BoundaryFace> MeshRenderer::region_boundary(const uint8_t* inactive) const {
  // Faces of walked tets toward the mesh boundary or an inactive tet.
  std::vector<BoundaryFace> faces;
  for (size_t t = 0; t < m_tets.size(); ++t) {
    if (inactive && inactive[t]) continue;
    for (int i = 0; i < 4; ++i) {
      const int32_t nb = m_tets[t].nb[i];
      if (nb >= 0 && !(inactive && inactive[size_t(nb)])) continue;
      faces.push_back(inward_face(t, i));
    }
  }
  return faces;
}

int32_t MeshRenderer::locate(Vec3 p, int threads) const {
  // Brute force once per frame (a few ms per million tets): barycentric
  // signs in double, a tet whose four signed volumes with p agree.
  const size_t nt = m_tets.size();
  std::vector<int32_t> found(nt > 0 ? (nt + 65535) / 65536 : 0, -1);
  parallel_for(found.size(), threads, [&](size_t blk) {
    for (size_t t = blk * 65536; t < std::min(nt, (blk + 1) * 65536); ++t) {
      const TetRecord& r = m_tets[t];
      const Vec3 a = m_positions[size_t(r.v[0])], b = m_positions[size_t(r.v[1])], c = m_positions[size_t(r.v[2])],
                 d = m_positions[size_t(r.v[3])];
      const double v = TetMesh::signed_volume(a, b, c, d);
      if (v == 0) continue;
      const double s0 = TetMesh::signed_volume(p, b, c, d), s1 = TetMesh::signed_volume(a, p, c, d),
                   s2 = TetMesh::signed_volume(a, b, p, d), s3 = TetMesh::signed_volume(a, b, c, p);
      const bool in = v > 0 ? (s0 >= 0 && s1 >= 0 && s2 >= 0 && s3 >= 0) : (s0 <= 0 && s1 <= 0 && s2 <= 0 && s3 <= 0);
      if (in) {
        found[blk] = int32_t(t);
        break;
      }
    }
  });
  for (int32_t t : found)
    if (t >= 0) return t;
  return -1;
}

int32_t MeshRenderer::eye_tet(const CameraView& cam, int threads) const {
  if (cam.orthographic) return -1;
  const Vec3 e = cam.position;
  const Vec3 lo = m_bounds.lo, hi = m_bounds.hi;
  if (!(lo.x <= e.x && e.x <= hi.x && lo.y <= e.y && e.y <= hi.y && lo.z <= e.z && e.z <= hi.z)) return -1;
  return locate(e, threads);
}

size_t MeshRenderer::bytes() const {
  return m_tets.size() * sizeof(TetRecord) + m_positions.size() * sizeof(MeshPoint) +
         m_bvh.faces.size() * sizeof(BoundaryFace) + m_bvh.nodes.size() * sizeof(BvhNode);
}

const MeshRenderer::FieldData& MeshRenderer::field(const std::string& name) const {
  const TetMesh& m = *m_mesh;
  if (m.fields.empty()) fail(m.source(), "the mesh has no point or cell field to render");
  const MeshField* f = nullptr;
  if (name.empty()) {
    f = &m.fields.front();
  } else {
    // NAME:magnitude is the vector's magnitude field (NAME_magnitude), NAME:x|y|z its components NAME:0|1|2.
    std::string want = name;
    const size_t colon = name.rfind(':');
    if (colon != std::string::npos) {
      const std::string base = name.substr(0, colon), comp = name.substr(colon + 1);
      if (comp == "magnitude") want = base + "_magnitude";
      if (comp == "x" || comp == "y" || comp == "z") want = base + ":" + std::to_string(comp[0] - 'x');
    }
    for (const MeshField& g : m.fields)
      if (g.name == want) f = &g;
    if (!f) {
      std::string known;
      for (const MeshField& g : m.fields) known += (known.empty() ? "" : ", ") + g.name;
      fail(m.source(), "no field '" + name + "' (fields: " + known + ")");
    }
  }
  if (m_field && m_field->name == f->name) return *m_field;
  auto d = std::make_unique<FieldData>();
  d->name = f->name;
  d->per_cell = f->per_cell;
  d->points.resize(m_positions.size());
  for (size_t i = 0; i < m_positions.size(); ++i) {
    const Vec3 p = m_positions[i];
    d->points[i] = {p.x, p.y, p.z, f->per_cell ? 0.0f : f->values[m_point_order[i]]};
  }
  if (f->per_cell) {
    d->cell.resize(m_tet_order.size());
    for (size_t t = 0; t < m_tet_order.size(); ++t) d->cell[t] = f->values[m_tet_order[t]];
  }
  const auto [lo, hi] = std::minmax_element(f->values.begin(), f->values.end());
  d->lo = *lo;
  d->hi = *hi;
  m_field = std::move(d);
  return *m_field;
}

void MeshRenderer::tet_range(const FieldData& fd, size_t t, float& lo, float& hi) const {
  if (fd.per_cell) {
    lo = hi = fd.cell[t];
    return;
  }
  lo = hi = fd.points[size_t(m_tets[t].v[0])].f;
  for (int k = 1; k < 4; ++k) {
    const float x = fd.points[size_t(m_tets[t].v[k])].f;
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
}

TetMeshView MeshRenderer::view(const std::string& name) const {
  const FieldData& f = field(name);
  TetMeshView v;
  v.tets = m_tets.data();
  v.points = f.points.data();
  v.cell_scalar = f.per_cell ? f.cell.data() : nullptr;
  v.faces = m_bvh.faces.data();
  v.nodes = m_bvh.nodes.empty() ? nullptr : m_bvh.nodes.data();
  v.ntets = int32_t(m_tets.size());
  v.max_steps = int32_t(std::min<size_t>(m_tets.size() + 1024, size_t(INT32_MAX)));
  return v;
}

MeshFrame MeshRenderer::decode(const RenderOptions& o) const {
  MeshFrame f;
  check_common_options(o);
  f.shading = decode_shading(o);
  if (o.shadow_volume) fail("shadow_volume", "applies to grids: meshes march their shadow rays through the cells");
  f.shaded = f.shading.model != ShadingModel::None;
  f.silhouette = f.shading.silhouette > 0;
  if (o.gradient != GradientChoice::Auto && o.gradient != GradientChoice::Cell && o.gradient != GradientChoice::Vertex)
    fail("gradient", std::string("'") + o.gradient.name() + "' is a grid gradient; meshes take cell or vertex");
  f.vertex_gradient = o.gradient == GradientChoice::Vertex;
  if (o.gradient_storage != GradientStorage::Auto)
    fail("gradient_storage", "applies to grids only (meshes shade with their cell or vertex gradients)");
  f.presence = decode_presence(o, m_l_mean);
  f.tf2d = o.tf2d != nullptr;
  f.lighting_tf = o.lighting_tf != nullptr;
  check_lighting_tf(o, f.shading);
  if (o.vicinity_radius < 1 || o.vicinity_radius > 64) fail("vicinity_radius", "must be in [1, 64] samples");
  f.vicinity_radius = o.vicinity_radius;
  f.ltf_distance = o.lighting_tf_distance > 0 ? o.lighting_tf_distance : m_l_mean;
  // A 2D TF, presence, a lighting TF or vicinity make the source term a
  // function of more than the scalar: the segment is sampled (gauss default).
  // Shadows vary along a segment too (the transmittance to each light).
  f.sampled = f.tf2d || f.presence.kind != PresenceKind::None || f.lighting_tf ||
              f.shading.model == ShadingModel::Vicinity || f.shading.shadows;
  switch (o.scheme) {
    case SchemeChoice::Auto: f.scheme = f.sampled ? MeshScheme::Gauss : MeshScheme::Linear; break;
    case SchemeChoice::Constant: f.scheme = MeshScheme::Constant; break;
    case SchemeChoice::Linear: f.scheme = MeshScheme::Linear; break;
    case SchemeChoice::Preintegrated: f.scheme = MeshScheme::Preintegrated; break;
    case SchemeChoice::Gauss: f.scheme = MeshScheme::Gauss; break;
    case SchemeChoice::Riemann: f.scheme = MeshScheme::Riemann; break;
    case SchemeChoice::Exact: f.scheme = MeshScheme::Exact; break;
    case SchemeChoice::Taylor:
      fail("scheme", "'taylor' is a grid scheme; meshes take constant, linear, preintegrated, gauss, riemann or exact");
  }
  if (f.sampled && !samples_source(f.scheme))
    fail("scheme",
         std::string(f.tf2d ? "a 2D TF"
                            : (f.presence.kind != PresenceKind::None
                                   ? "presence"
                                   : (f.lighting_tf ? "a lighting TF"
                                                    : (f.shading.shadows ? "shadows" : "vicinity shading")))) +
             " makes the source term depend on more than the scalar: meshes sample it with scheme gauss, "
             "riemann, exact or constant, not '" +
             o.scheme.name() + "'");
  if (f.sampled && !o.isovalues.empty())
    fail("isovalues",
         "exact isosurfaces take their colour from the 1D TF and are shaded with surface models, phase functions or "
         "gooch: not with tf2d, presence or vicinity");
  if (o.order != Order::FrontToBack)
    fail("order", std::string("meshes are ray cast front to back; order '") + o.order.name() + "' applies to grids");
  if (o.classify != Classification::Post) fail("classify", "meshes interpolate the scalar (post-classification) only");
  if (o.interpolation != Interpolation::Trilinear)
    fail("interpolation",
         std::string("meshes interpolate linearly inside each tet; '") + o.interpolation.name() + "' applies to grids");
  if (o.gauss_points < 1 || o.gauss_points > 16) fail("gauss_points", "must be in [1, 16]");
  f.substep = o.step > 0 ? o.step : 0.25f * m_l_mean;
  if (f.scheme == MeshScheme::Riemann || f.scheme == MeshScheme::Exact) {
    const float diag = length(m_bounds.hi - m_bounds.lo);
    if (diag / f.substep > 1e7f)
      fail("step", "step " + std::to_string(f.substep) + " is absurdly small for this mesh (over 1e7 per ray)");
  }
  if (o.isovalues.size() > 8) fail("isovalues", "at most 8 isovalues");
  for (float v : o.isovalues)
    if (!std::isfinite(v)) fail("isovalues", "isovalues must be finite");
  if (!(o.iso_opacity >= 0 && o.iso_opacity <= 1)) fail("iso_opacity", "must be in [0, 1]");
  f.width = o.width;
  f.height = o.height;
  f.threads = o.threads;
  f.gauss_n = o.gauss_points;
  f.preint_n = o.preint_size;
  f.preint_nl = o.preint_lengths;
  f.ert_threshold = o.ert_threshold;
  f.background = Rgb(o.background[0], o.background[1], o.background[2]);
  f.iso = o.isovalues;
  f.iso_opacity = o.iso_opacity;
  f.stop = decode_ea_stop(o);
  f.seed = o.seed;
  f.skip_empty = o.empty_space_skipping;
  f.simd = o.simd;
  f.projected = o.method == MeshMethod::Projected;
  f.clip = decode_clip(o);
  if (f.projected && (f.stop.progressive || f.stop.stop.max_samples > 1))
    fail("samples",
         "projected tetrahedra rasterise each tet once per frame: one sample per pixel, no time limit, target error "
         "or error image (method raycast takes them)");
  f.refraction = decode_refraction(o);
  if (f.refraction.mode != RefractionMode::None && f.projected)
    fail("refraction", "refraction follows bent paths from the eye: it needs method raycast");
  return f;
}

Image MeshRenderer::render(const TransferFunction& tf, const Camera& camera, const RenderOptions& options,
                           RenderStats* stats) const {
  Image img;
  render_into(img, tf, camera, options, stats);
  return img;
}

// Per-channel tau on meshes composites the 1D TF per channel (ray casting,
// every scheme but the pre-integrated table, which is built for one tau).
// Per-channel tau: the unshaded 1D TF composites each channel in one pass
// (MeshChromaticEstimator); what composites one grey tau renders each
// channel's grey TF (render/channel_split.h). Returns whether f needs that.
bool MeshRenderer::split_channels(const MeshFrame& f) const {
  if (f.tf2d)
    fail("tf",
         "per-channel tau ([value, r, g, b, tau_r, tau_g, tau_b]): a 2D TF replaces the 1D TF and its per-channel "
         "tau");
  return f.projected || f.scheme == MeshScheme::Preintegrated || f.shaded || f.silhouette || f.sampled ||
         !f.iso.empty() || f.refraction.mode != RefractionMode::None;
}

MeshOptics MeshRenderer::bind_optics(const MeshFrame& f, const TransferFunction& tf, const FieldData& fd) const {
  MeshOptics optics;
  optics.tf = tf.view();
  optics.substep = f.substep;
  optics.gauss_n = f.gauss_n;
  gauss_legendre(f.gauss_n, optics.gauss_x, optics.gauss_w, optics.gauss_a);
  optics.iso = f.iso.data();
  optics.niso = int32_t(f.iso.size());
  optics.iso_opacity = f.iso_opacity;
  if (f.scheme == MeshScheme::Preintegrated) {
    if (!m_pre.table || m_pre.points != tf.points() || m_pre.premultiplied != tf.premultiplied() ||
        m_pre.field != fd.name || m_pre.n != f.preint_n || m_pre.nl != f.preint_nl) {
      m_pre.table =
          std::make_unique<PreintegrationTable>(tf, fd.lo, fd.hi, m_l_max, f.preint_n, f.preint_nl, f.threads);
      m_pre.points = tf.points();
      m_pre.premultiplied = tf.premultiplied();
      m_pre.field = fd.name;
      m_pre.n = f.preint_n;
      m_pre.nl = f.preint_nl;
    }
    optics.pre = m_pre.table->view();
  }
  return optics;
}

TetMeshView MeshRenderer::walked_region(const MeshFrame& f, const TransferFunction& tf, const RenderOptions& options,
                                        const FieldData& fd, const TetMeshView& mesh) const {
  // A 2D TF replaces the 1D TF (its zero set decides); presence, lighting
  // TFs, silhouettes and shading only scale the 1D TF's tau and C.
  const std::string prims = f.tf2d ? options.tf2d->content_key() : std::string();
  if (f.skip_empty &&
      (m_empty.empty.empty() || m_empty.points != tf.points() || m_empty.premultiplied != tf.premultiplied() ||
       m_empty.field != fd.name || m_empty.iso != f.iso || m_empty.tf2d != prims)) {
    const size_t nt = m_tets.size();
    m_empty.empty.assign(nt, 0);
    parallel_blocks(nt, f.threads, [&](size_t t) {
      float lo, hi;
      tet_range(fd, t, lo, hi);
      bool empty = f.tf2d ? options.tf2d->is_zero(lo, hi) : tf.is_zero(lo, hi);
      for (float v : f.iso) empty = empty && !(v >= lo && v <= hi);
      m_empty.empty[t] = empty ? 1 : 0;
    });
    m_empty.empty_count = size_t(std::count(m_empty.empty.begin(), m_empty.empty.end(), uint8_t(1)));
    // The walked region's boundary, with its own BVH.
    m_empty.bvh = m_empty.empty_count > 0 ? build_boundary_bvh(region_boundary(m_empty.empty.data()), m_positions)
                                          : BoundaryBvh{};
    m_empty.points = tf.points();
    m_empty.premultiplied = tf.premultiplied();
    m_empty.field = fd.name;
    m_empty.iso = f.iso;
    m_empty.tf2d = prims;
  }
  TetMeshView walk = mesh;
  if (f.skip_empty && m_empty.empty_count > 0) {
    walk.inactive = m_empty.empty.data();
    walk.faces = m_empty.bvh.faces.data();
    walk.nodes = m_empty.bvh.nodes.empty() ? nullptr : m_empty.bvh.nodes.data();
  }
  return walk;
}

void MeshRenderer::bind_shading(MeshShadingState& state, const MeshFrame& f, const TransferFunction& tf,
                                const RenderOptions& options, const FieldData& fd, const TetMeshView& mesh) const {
  MeshShading& sh = state.sh;
  std::vector<uint8_t>& contour = state.contour;
  SurfaceTerms& st = sh.terms;
  st.shading = f.shading;
  st.lit = f.shaded;
  sh.sampled = f.sampled;
  m_tables.bind(st.shading, options, state.tables, state.env);
  sh.loc = {m_tets.data(), fd.points.data()};
  sh.mesh = mesh;
  sh.vertex = f.vertex_gradient;
  if (f.shaded || f.silhouette || f.sampled) {
    const char* key =
        f.tf2d ? "tf2d" : (f.presence.kind != PresenceKind::None ? "presence" : (f.shaded ? "shading" : "silhouette"));
    if (fd.per_cell) fail(key, "needs a point field: a cell field is constant in each tet (no gradient)");
    const bool needs_grad = (f.shaded && !st.shading.use_phase && f.shading.model != ShadingModel::Vicinity) ||
                            f.silhouette || f.tf2d || f.presence.kind != PresenceKind::None;
    if (needs_grad) sh.grad = gradients(fd.name, f.vertex_gradient).data();
  }
  if (f.sampled) {
    st.use_tf2d = f.tf2d;
    if (f.tf2d) st.tf2d = options.tf2d->view();
    st.presence = f.presence;
    if (st.presence.kind == PresenceKind::Boundary && !(st.presence.g_ref > 0)) {
      // Levoy's normalization: the largest gradient magnitude over the mesh.
      float g_max = 0;
      for (const Vec3& g : gradients(fd.name, f.vertex_gradient)) g_max = std::fmax(g_max, length(g));
      st.presence.g_ref = g_max > 0 ? g_max : 1.0f;
    }
    if (st.presence.kind == PresenceKind::Contour) {
      st.presence.contour = make_contour_table(contour, st.presence.value, fd.lo, fd.hi);
    }
    st.use_ltf = f.lighting_tf;
    if (f.lighting_tf) st.ltf = options.lighting_tf->view();
    st.ltf_distance = f.ltf_distance;
    if (f.shading.model == ShadingModel::Vicinity) sh.vicinity = vicinity(fd.name, f.vicinity_radius).data();
    sh.half_dt = 0.5f * f.substep;
    if (f.shading.shadows) {
      sh.shadow.mesh = mesh;
      sh.shadow.clip = f.clip;  // the cut-away medium casts no shadow
      sh.shadow.majorant = majorants(tf, fd, f.threads).data();
      sh.shadow.optics.tf = tf.view();
      sh.shadow_dt = f.substep;
    }
  }
}

void MeshRenderer::render_into(Image& img, const TransferFunction& tf, const Camera& camera,
                               const RenderOptions& options, RenderStats* stats) const {
  if (is_projection(options.estimator)) {
    render_projection(img, tf, camera, options, stats);
    return;
  }
  if (options.estimator != EstimatorKind::Emission) {
    render_scattering(img, tf, camera, options, stats);
    return;
  }
  const MeshFrame f = decode(options);
  if (tf.extinction() && split_channels(f)) {
    render_channels(img, tf, options, stats,
                    [&](Image& im, const TransferFunction& t, const RenderOptions& o, RenderStats* st) {
                      render_into(im, t, camera, o, st);
                    });
    return;
  }
  const CameraView cam = camera.view();
  std::lock_guard<std::mutex> lock(m_mutex);
  const auto t0 = std::chrono::steady_clock::now();
  const TetMeshView mesh = view(options.field);
  const FieldData& fd = field(options.field);

  MeshOptics optics = bind_optics(f, tf, fd);
  TetMeshView walk = walked_region(f, tf, options, fd, mesh);
  // Shading: the gradients, the tables of brdf-table, the vicinity.
  MeshShadingState state;
  bind_shading(state, f, tf, options, fd, mesh);
  MeshShading& sh = state.sh;
  if (f.projected) {
    render_projected(img, f, cam, walk, optics, sh, stats);
    return;
  }
  if (f.refraction.mode != RefractionMode::None) {
    if (fd.per_cell) fail("refraction", "needs a point field: a cell field is constant in each tet (no gradient)");
    sh.grad = gradients(fd.name, f.vertex_gradient).data();
    optics.niso = 0;  // the isovalues are interfaces, not surfaces
    render_refracted(img, f, cam, mesh, optics, sh, stats);
    return;
  }
  // A perspective eye inside the walked region starts every ray in its tet.
  const int32_t eye = eye_tet(cam, f.threads);
  if (eye >= 0 && !(walk.inactive && walk.inactive[eye])) walk = walk_from(walk, eye);
  // The mesh medium's segments for the deterministic schemes (its majorants
  // and scattering optics are the scattering estimators').
  MeshMedium medium;
  medium.mesh = walk;
  medium.clip = f.clip;

  if (stats) *stats = {};
  MeshTally total;
  const BoxCamera pixels = pixel_camera(cam, f);
  auto draw = [&](const auto& est) {
    render_ea_frame(f.stop, f.width, f.height, f.threads, img, stats,
                    image_tiles(pixels, est, f.seed, f.threads, total));
  };
  if (tf.extinction()) {
    // Per-channel tau: each channel's grey TF through the same scheme.
    const TransferFunction ch[3] = {tf.channel(0), tf.channel(1), tf.channel(2)};
    MeshOptics oc[3] = {optics, optics, optics};
    for (int c = 0; c < 3; ++c) oc[c].tf = ch[c].view();
    with_mesh_scheme(f.scheme, [&](auto tag) {
      draw(MeshChromaticEstimator<decltype(tag)::value>{
          &medium, {&oc[0], &oc[1], &oc[2]}, f.ert_threshold, f.background});
    });
  } else {
    if (f.scheme == MeshScheme::Linear && sh.plain() && optics.niso == 0 && f.simd)
      draw(MeshLinearBatchEstimator{&medium, &optics, f.ert_threshold, f.background});
    else
      with_mesh_scheme(f.scheme, [&](auto tag) {
        draw(MeshEaEstimator<decltype(tag)::value>{&medium, &sh, &optics, f.ert_threshold, f.background});
      });
  }
  finish_stats(stats, t0, total, f, img);
}

void MeshRenderer::render_refracted(Image& img, const MeshFrame& f, const CameraView& cam, const TetMeshView& mesh,
                                    const MeshOptics& optics, const MeshShading& geo, RenderStats* stats) const {
  const auto t0 = std::chrono::steady_clock::now();
  // A perspective eye inside the mesh starts every path in its tet.
  const int32_t eye = eye_tet(cam, f.threads);
  const RefractionSetup& rs = f.refraction;
  const EnvironmentView& env = geo.terms.shading.env;
  if (stats) *stats = {};
  MeshTally total;
  const BoxCamera camera = pixel_camera(cam, f);
  with_mesh_scheme(f.scheme, [&](auto tag) {
    MeshRefractionTracer<decltype(tag)::value> tr;
    tr.mode = rs.mode;
    tr.mesh = mesh;
    tr.mesh.start_tet = -1;
    tr.optics = optics;
    tr.geo = geo;
    tr.dt = f.substep;
    tr.diag = length(m_bounds.hi - m_bounds.lo);
    tr.ert_threshold = f.ert_threshold;
    tr.index = {rs.index_value.data(), rs.index_n.data(), int32_t(rs.index_value.size())};
    tr.iso = f.iso.data();
    tr.niso = int32_t(f.iso.size());
    tr.region_n = rs.region_n.data();
    tr.depth = rs.depth;
    tr.eps = 1e-4f * m_l_mean;
    tr.clip = f.clip;
    auto leave = [&](Vec3 d, float) { return env.radiance.rgb ? env.radiance(d) * env.intensity : f.background; };
    const MeshPathEstimator<decltype(tr), decltype(leave)> est{&tr, eye, leave};
    SampleCount n;
    render_ea_frame(f.stop, f.width, f.height, f.threads, img, stats, image_tiles(camera, est, f.seed, f.threads, n));
    total.samples = n.samples;
  });
  finish_stats(stats, t0, total, f, img);
}

}  // namespace optivol
