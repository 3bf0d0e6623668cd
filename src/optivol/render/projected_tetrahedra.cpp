// Projected tetrahedra (survey §2.3; Shirley & Tuchman 1990, Wylie et al.
// 2002), in software, with exact per-fragment integration.
//
// 1. Visibility order. MPVONC (Williams 1992): across every interior face the
//    tet on the eye's side of the face's plane is in front. That orders the
//    cells of a convex mesh. For non-convex meshes (and for the non-empty
//    region that empty-space skipping leaves) the cells a ray meets after
//    leaving the mesh through a gap share no face with those before it:
//    every pixel's ray is intersected with the region's boundary faces, and
//    each exit followed by an entry adds "exit tet in front of entry tet". With
//    both kinds of relation every pair of cells consecutive along any pixel's
//    ray is ordered, so the topological order composites every pixel
//    correctly. Kahn's algorithm sorts; tets left over lie on visibility
//    cycles, which are reported as an error rather than mis-composited.
// 2. Each tet's projection is classified (class 1: one vertex inside the
//    triangle of the other three, 3 triangles; class 2: two projected edges
//    cross, 4 triangles; degenerate projections give fewer) and the thick
//    vertex gets its front and back points (depth and scalar), the silhouette
//    vertices a zero thickness.
// 3. Triangles are rasterized on a 1/4096-pixel integer grid with the top-left
//    rule (exact edge functions: shared edges are never covered twice or
//    missed). Per fragment, the front and back depth and scalar are
//    interpolated perspective-correctly (each is affine on the tet's front
//    or back face), giving the same segment (length, f_front, f_back) the ray
//    caster finds, integrated by the same scheme and composited back to front.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/error.h"
#include "optivol/render/mesh_renderer.h"
#include "optivol/util/interrupt.h"
#include "optivol/util/progress.h"

namespace optivol {

namespace {

constexpr int kPtTile = 32;
// Sub-pixel grid of the rasterizer: 1/4096 pixel; with screen positions
// clamped to +-1e5 pixels the edge functions stay below 2^60 in int64.
constexpr int64_t kSub = 4096;

struct ScreenVertex {
  double x, y;     // pixel-centre coordinates: pixel (i, j) has its centre at (i, j)
  int64_t ix, iy;  // snapped to the sub-pixel grid
  float z;         // view depth (perspective) or distance along the view axis
};

// One corner of a Shirley–Tuchman triangle: the screen position and the
// front and back (depth, scalar) of the tet along the ray through it.
struct StCorner {
  int64_t ix, iy;
  double x, y;
  float zf, ff, zb, fb;
};

// A triangle and the tet it was split from (its shading reads the tet's gradient).
struct StTriangle {
  std::array<StCorner, 3> c;
  int32_t tet;
  const StCorner& operator[](size_t i) const { return c[i]; }
};

struct Relation {
  int32_t before, after;  // `before` is composited first (it is behind)
  bool operator<(const Relation& o) const { return before != o.before ? before < o.before : after < o.after; }
  bool operator==(const Relation& o) const { return before == o.before && after == o.after; }
};

// Orientation of d relative to the plane (a, b, c): sign of (b-a) x (c-a) . (d-a), in double.
double orient(Vec3 a, Vec3 b, Vec3 c, Vec3 d) {
  const double ux = double(b.x) - a.x, uy = double(b.y) - a.y, uz = double(b.z) - a.z;
  const double vx = double(c.x) - a.x, vy = double(c.y) - a.y, vz = double(c.z) - a.z;
  const double wx = double(d.x) - a.x, wy = double(d.y) - a.y, wz = double(d.z) - a.z;
  return (uy * vz - uz * vy) * wx + (uz * vx - ux * vz) * wy + (ux * vy - uy * vx) * wz;
}

int64_t edge_fn(int64_t ax, int64_t ay, int64_t bx, int64_t by, int64_t px, int64_t py) {
  return (bx - ax) * (py - ay) - (by - ay) * (px - ax);
}

int64_t floor_div(int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
int64_t ceil_div(int64_t a, int64_t b) { return -floor_div(-a, b); }

// Top-left rule for a counter-clockwise triangle in y-down pixel space.
bool top_left(int64_t ax, int64_t ay, int64_t bx, int64_t by) {
  const int64_t dx = bx - ax, dy = by - ay;
  return (dy < 0) || (dy == 0 && dx > 0);
}

}  // namespace

void MeshRenderer::render_projected(Image& img, const MeshFrame& f, const CameraView& cam, const TetMeshView& walk,
                                    const MeshOptics& optics, const MeshShading& shading, RenderStats* stats) const {
  const auto t0 = std::chrono::steady_clock::now();
  const int W = f.width, H = f.height;
  const size_t np = m_positions.size(), nt = m_tets.size();
  const float aspect = float(W) / float(H);
  const MeshPoint* pts = walk.points;
  const uint8_t* inactive = walk.inactive;

  // Screen positions of all points.
  std::vector<ScreenVertex> sv(np);
  bool behind = false;
  for (size_t i = 0; i < np; ++i) {
    const Vec3 rel = m_positions[i] - cam.position;
    const float z = dot(rel, cam.forward), x = dot(rel, cam.right), y = dot(rel, cam.up);
    double xn, yn;
    if (cam.orthographic) {
      xn = double(x) / (double(cam.parallel_scale) * aspect);
      yn = double(y) / double(cam.parallel_scale);
    } else {
      if (!(z > 0.0f)) behind = true;
      xn = double(x) / (double(z) * cam.tan_half * aspect);
      yn = double(y) / (double(z) * cam.tan_half);
    }
    ScreenVertex& s = sv[i];
    s.x = (xn + 1.0) * 0.5 * W - 0.5;
    s.y = (1.0 - yn) * 0.5 * H - 0.5;
    s.ix = int64_t(std::llround(std::clamp(s.x, -1e5, 1e5) * double(kSub)));
    s.iy = int64_t(std::llround(std::clamp(s.y, -1e5, 1e5) * double(kSub)));
    s.z = z;
  }
  if (behind)
    fail(m_mesh->source(), "projected tetrahedra need the whole mesh in front of the camera (use method raycast)");

  auto active = [&](int32_t t) { return !(inactive && inactive[t]); };

  // 1. Relations: MPVONC across interior faces.
  std::vector<Relation> rel;
  rel.reserve(nt * 2);
  const Vec3 eye = cam.position;
  for (size_t t = 0; t < nt; ++t) {
    if (!active(int32_t(t))) continue;
    const TetRecord& r = m_tets[t];
    for (int i = 0; i < 4; ++i) {
      const int32_t u = r.nb[i];
      if (u < int32_t(t) || !active(u)) continue;  // each face once, from the smaller id
      Vec3 fv[3];
      for (int j = 0, k = 0; j < 4; ++j)
        if (j != i) fv[k++] = m_positions[size_t(r.v[j])];
      const double s_apex = orient(fv[0], fv[1], fv[2], m_positions[size_t(r.v[i])]);
      const double s_eye =
          cam.orthographic ? -orient(fv[0], fv[1], fv[2], fv[0] + cam.forward) : orient(fv[0], fv[1], fv[2], eye);
      if (s_eye == 0.0) continue;  // seen edge-on: no pixel sees both through it
      // The eye on t's side: t is in front, u behind (drawn first).
      if ((s_apex > 0) == (s_eye > 0))
        rel.push_back({u, int32_t(t)});
      else
        rel.push_back({int32_t(t), u});
    }
  }
  // ... and across gaps, from every pixel's crossings of the region's boundary.
  {
    std::vector<std::vector<Relation>> per_row(static_cast<size_t>(H));
    parallel_for(size_t(H), f.threads, [&](size_t y) {
      std::vector<std::pair<float, int32_t>> hits;  // (t, +-(tet + 1)): + entering, - leaving
      for (int x = 0; x < W; ++x) {
        const Ray ray = cam.ray(x, int(y), W, H);
        hits.clear();
        boundary_crossings(walk, ray, [&](float t, int32_t tet, bool entering) {
          hits.push_back({t, entering ? tet + 1 : -(tet + 1)});
        });
        if (hits.size() < 4) continue;  // one entry and one exit: no gap
        std::sort(hits.begin(), hits.end());
        for (size_t k = 0; k + 1 < hits.size(); ++k)
          if (hits[k].second < 0 && hits[k + 1].second > 0)
            per_row[y].push_back({hits[k + 1].second - 1, -hits[k].second - 1});
      }
      std::sort(per_row[y].begin(), per_row[y].end());
      per_row[y].erase(std::unique(per_row[y].begin(), per_row[y].end()), per_row[y].end());
    });
    for (auto& v : per_row) rel.insert(rel.end(), v.begin(), v.end());
  }
  std::sort(rel.begin(), rel.end());
  rel.erase(std::unique(rel.begin(), rel.end()), rel.end());

  // Kahn's algorithm: `before` tets first.
  std::vector<int32_t> indeg(nt, 0), first(nt + 1, 0);
  for (const Relation& r : rel) ++indeg[size_t(r.after)], ++first[size_t(r.before) + 1];
  for (size_t t = 0; t < nt; ++t) first[t + 1] += first[t];
  std::vector<int32_t> order;
  order.reserve(nt);
  size_t n_active = 0;
  for (size_t t = 0; t < nt; ++t)
    if (active(int32_t(t))) {
      ++n_active;
      if (indeg[t] == 0) order.push_back(int32_t(t));
    }
  for (size_t k = 0; k < order.size(); ++k) {
    const int32_t t = order[k];
    for (int32_t e = first[size_t(t)]; e < first[size_t(t) + 1]; ++e) {
      const int32_t u = rel[size_t(e)].after;
      if (--indeg[size_t(u)] == 0) order.push_back(u);
    }
  }
  if (order.size() != n_active)
    fail(m_mesh->source(), "visibility cycle: " + std::to_string(n_active - order.size()) +
                               " tets cannot be ordered back to front from this viewpoint (use method raycast)");

  // 2. Shirley–Tuchman triangles, binned to tiles in visibility order.
  const int tx = (W + kPtTile - 1) / kPtTile, ty = (H + kPtTile - 1) / kPtTile;
  std::vector<std::vector<StTriangle>> bins(size_t(tx) * size_t(ty));
  const Vec3 F = cam.forward;
  size_t triangles = 0;
  const ClipRegion& clip = f.clip;
  for (const int32_t t : order) {
    const TetRecord& r = m_tets[size_t(t)];
    // A tet wholly outside one of the clip region's planes gives no fragment.
    bool cut_away = false;
    for (int32_t c = 0; c < clip.n && !cut_away; ++c) {
      cut_away = true;
      for (int k = 0; k < 4 && cut_away; ++k)
        cut_away = dot(clip.normal[c], m_positions[size_t(r.v[k])]) + clip.d[c] < 0.0f;
    }
    if (cut_away) continue;
    const ScreenVertex* s[4];
    Vec3 P[4];
    float fv[4];
    for (int k = 0; k < 4; ++k) {
      s[k] = &sv[size_t(r.v[k])];
      P[k] = m_positions[size_t(r.v[k])];
      fv[k] = walk.cell_scalar ? walk.cell_scalar[t] : pts[size_t(r.v[k])].f;
    }
    auto corner = [&](int k) { return StCorner{s[k]->ix, s[k]->iy, s[k]->x, s[k]->y, s[k]->z, fv[k], s[k]->z, fv[k]}; };
    auto o2 = [&](int a, int b, int c) { return edge_fn(s[a]->ix, s[a]->iy, s[b]->ix, s[b]->iy, s[c]->ix, s[c]->iy); };
    // Depth along the view axis of the point where the ray through screen
    // point `on` (which lies on segment a-b in projection, at screen fraction
    // sigma) meets the 3D segment: perspective-correct parameter.
    auto along = [&](int a, int b, double sigma, float& z, float& fval) {
      double lam = sigma;
      if (!cam.orthographic) {
        const double za = s[a]->z, zb = s[b]->z;
        lam = sigma * za / ((1 - sigma) * zb + sigma * za);
      }
      z = float(double(s[a]->z) + lam * (double(s[b]->z) - s[a]->z));
      fval = float(double(fv[a]) + lam * (double(fv[b]) - fv[a]));
    };
    std::array<StCorner, 3> tris[4];
    int ntri = 0;
    // Class 1: a vertex inside (or on) the triangle of the other three.
    int inner = -1;
    for (int k = 0; k < 4 && inner < 0; ++k) {
      int o[3], m = 0;
      for (int j = 0; j < 4; ++j)
        if (j != k) o[m++] = j;
      const int64_t area = o2(o[0], o[1], o[2]);
      if (area == 0) continue;
      const int64_t e0 = o2(o[0], o[1], k), e1 = o2(o[1], o[2], k), e2 = o2(o[2], o[0], k);
      if (area > 0 ? (e0 >= 0 && e1 >= 0 && e2 >= 0) : (e0 <= 0 && e1 <= 0 && e2 <= 0)) inner = k;
    }
    if (inner >= 0) {
      int o[3], m = 0;
      for (int j = 0; j < 4; ++j)
        if (j != inner) o[m++] = j;
      // The ray through the inner vertex V meets the opposite face at Q.
      const Vec3 V = P[inner];
      const Vec3 dir = cam.orthographic ? F : V - eye;
      const Vec3 A = P[o[0]], B = P[o[1]], C = P[o[2]];
      const Vec3 n = cross(B - A, C - A);
      const float denom = dot(n, dir);
      StCorner thick = corner(inner);
      if (denom != 0.0f) {
        const float lam = dot(n, A - V) / denom;
        const Vec3 Q = V + dir * lam;
        // Barycentric scalar of Q in ABC.
        const float area = dot(n, n);
        const float wa = dot(cross(B - Q, C - Q), n) / area, wb = dot(cross(C - Q, A - Q), n) / area;
        const float fq = wa * fv[o[0]] + wb * fv[o[1]] + (1 - wa - wb) * fv[o[2]];
        const float zq = cam.orthographic ? s[inner]->z + lam * dot(dir, F) : dot(Q - eye, F);
        if (zq >= s[inner]->z)
          thick.zb = zq, thick.fb = fq;
        else
          thick.zf = zq, thick.ff = fq, thick.zb = s[inner]->z, thick.fb = fv[inner];
      }
      for (int e = 0; e < 3; ++e) tris[ntri++] = {thick, corner(o[e]), corner(o[(e + 1) % 3])};
    } else {
      // Class 2: the two opposite edges whose projections cross.
      static const int pairs[3][4] = {{0, 1, 2, 3}, {0, 2, 1, 3}, {0, 3, 1, 2}};
      for (const auto& pr : pairs) {
        const int a = pr[0], b = pr[1], c = pr[2], d = pr[3];
        const double dab_c = double(o2(a, b, c)), dab_d = double(o2(a, b, d));
        const double dcd_a = double(o2(c, d, a)), dcd_b = double(o2(c, d, b));
        if (!((dab_c > 0 && dab_d < 0) || (dab_c < 0 && dab_d > 0))) continue;
        if (!((dcd_a > 0 && dcd_b < 0) || (dcd_a < 0 && dcd_b > 0))) continue;
        // The crossing from the unsnapped positions (snapping decides
        // coverage only): fractions along a-b and c-d.
        auto o2d = [&](int p, int q, int r) {
          return (s[q]->x - s[p]->x) * (s[r]->y - s[p]->y) - (s[q]->y - s[p]->y) * (s[r]->x - s[p]->x);
        };
        const double ea = o2d(c, d, a), eb = o2d(c, d, b), ec = o2d(a, b, c), ed = o2d(a, b, d);
        const double sab = ea != eb ? std::clamp(ea / (ea - eb), 0.0, 1.0) : 0.5;
        const double scd = ec != ed ? std::clamp(ec / (ec - ed), 0.0, 1.0) : 0.5;
        StCorner x;
        x.x = s[a]->x + sab * (s[b]->x - s[a]->x);
        x.y = s[a]->y + sab * (s[b]->y - s[a]->y);
        x.ix = int64_t(std::llround(std::clamp(x.x, -1e5, 1e5) * double(kSub)));
        x.iy = int64_t(std::llround(std::clamp(x.y, -1e5, 1e5) * double(kSub)));
        float z1, f1, z2, f2;
        along(a, b, sab, z1, f1);
        along(c, d, scd, z2, f2);
        if (z1 <= z2)
          x.zf = z1, x.ff = f1, x.zb = z2, x.fb = f2;
        else
          x.zf = z2, x.ff = f2, x.zb = z1, x.fb = f1;
        // Around the crossing in cyclic order a, c, b, d.
        const int ring[4] = {a, c, b, d};
        for (int e = 0; e < 4; ++e) tris[ntri++] = {x, corner(ring[e]), corner(ring[(e + 1) % 4])};
        break;
      }
    }
    for (int k = 0; k < ntri; ++k) {
      auto& tri = tris[k];
      const int64_t area = edge_fn(tri[0].ix, tri[0].iy, tri[1].ix, tri[1].iy, tri[2].ix, tri[2].iy);
      if (area == 0) continue;
      if (area < 0) std::swap(tri[1], tri[2]);  // one winding for the fill rule
      const int64_t lo_x = std::min({tri[0].ix, tri[1].ix, tri[2].ix}),
                    hi_x = std::max({tri[0].ix, tri[1].ix, tri[2].ix});
      const int64_t lo_y = std::min({tri[0].iy, tri[1].iy, tri[2].iy}),
                    hi_y = std::max({tri[0].iy, tri[1].iy, tri[2].iy});
      const int64_t px0 = std::max<int64_t>(0, ceil_div(lo_x, kSub));
      const int64_t px1 = std::min<int64_t>(W - 1, floor_div(hi_x, kSub));
      const int64_t py0 = std::max<int64_t>(0, ceil_div(lo_y, kSub));
      const int64_t py1 = std::min<int64_t>(H - 1, floor_div(hi_y, kSub));
      if (px0 > px1 || py0 > py1) continue;  // covers no pixel centre
      const int x0 = int(px0) / kPtTile, x1 = int(px1) / kPtTile, y0 = int(py0) / kPtTile, y1 = int(py1) / kPtTile;
      for (int by = y0; by <= y1; ++by)
        for (int bx = x0; bx <= x1; ++bx) bins[size_t(by) * size_t(tx) + size_t(bx)].push_back({tri, t});
      ++triangles;
    }
  }

  // 3. Rasterize each tile's triangles in order; composite back to front.
  if (img.width != W || img.height != H) img = Image::uninitialized(W, H);
  img.samples_per_pixel = 1;
  img.std_error = -1;
  std::vector<uint64_t> tile_frags(bins.size(), 0);
  const bool lit = shading.terms.lit || shading.terms.shading.silhouette > 0.0f || shading.sampled;
  Progress progress(bins.size(), f.stop.stop.progress);
  with_mesh_scheme(f.scheme, [&](auto tag) {
    constexpr MeshScheme S = decltype(tag)::value;
    parallel_for(bins.size(), f.threads, [&](size_t b) {
      if (interrupted()) return;  // util/interrupt.h: no new tile
      const int bx0 = int(b % size_t(tx)) * kPtTile, by0 = int(b / size_t(tx)) * kPtTile;
      const int bx1 = std::min(bx0 + kPtTile, W), by1 = std::min(by0 + kPtTile, H);
      std::vector<Accum> acc(size_t(kPtTile) * kPtTile);
      // Distance along each pixel's ray per unit of view depth (once per
      // pixel, not per fragment).
      std::vector<double> per_z(size_t(kPtTile) * kPtTile, 1.0);
      if (!cam.orthographic)
        for (int y = by0; y < by1; ++y)
          for (int x = bx0; x < bx1; ++x)
            per_z[size_t(y - by0) * kPtTile + size_t(x - bx0)] = 1.0 / double(dot(cam.ray(x, y, W, H).d, F));
      // The clip region's interval of each pixel's ray (none: c1 < every t).
      std::vector<std::array<float, 2>> cut;
      if (clip.active()) {
        cut.assign(size_t(kPtTile) * kPtTile, {0.0f, 3.0e38f});
        for (int y = by0; y < by1; ++y)
          for (int x = bx0; x < bx1; ++x) {
            auto& c = cut[size_t(y - by0) * kPtTile + size_t(x - bx0)];
            if (!clip_ray(clip, cam.ray(x, y, W, H), c[0], c[1])) c = {3.0e38f, -3.0e38f};
          }
      }
      for (Accum& a : acc) a.L = f.background;
      uint64_t frags = 0;
      for (const auto& tri : bins[b]) {
        const StCorner &A = tri[0], &B = tri[1], &C = tri[2];
        const double inv_area = 1.0 / ((B.x - A.x) * (C.y - A.y) - (B.y - A.y) * (C.x - A.x));
        const bool tl0 = top_left(B.ix, B.iy, C.ix, C.iy), tl1 = top_left(C.ix, C.iy, A.ix, A.iy),
                   tl2 = top_left(A.ix, A.iy, B.ix, B.iy);
        // Pixel bounds from the snapped corners (the coverage test's own geometry).
        const int x0 = std::max(bx0, int(ceil_div(std::min({A.ix, B.ix, C.ix}), kSub)));
        const int x1 = std::min(bx1 - 1, int(floor_div(std::max({A.ix, B.ix, C.ix}), kSub)));
        const int y0 = std::max(by0, int(ceil_div(std::min({A.iy, B.iy, C.iy}), kSub)));
        const int y1 = std::min(by1 - 1, int(floor_div(std::max({A.iy, B.iy, C.iy}), kSub)));
        for (int y = y0; y <= y1; ++y)
          for (int x = x0; x <= x1; ++x) {
            const int64_t px = int64_t(x) * kSub, py = int64_t(y) * kSub;
            const int64_t w0 = edge_fn(B.ix, B.iy, C.ix, C.iy, px, py);
            const int64_t w1 = edge_fn(C.ix, C.iy, A.ix, A.iy, px, py);
            const int64_t w2 = edge_fn(A.ix, A.iy, B.ix, B.iy, px, py);
            if (w0 < 0 || w1 < 0 || w2 < 0) continue;
            if ((w0 == 0 && !tl0) || (w1 == 0 && !tl1) || (w2 == 0 && !tl2)) continue;
            // Weights from the unsnapped corners: snapping decides coverage only.
            const double X = x, Y = y;
            const double l0 = ((C.x - B.x) * (Y - B.y) - (C.y - B.y) * (X - B.x)) * inv_area;
            const double l1 = ((A.x - C.x) * (Y - C.y) - (A.y - C.y) * (X - C.x)) * inv_area;
            const double l2 = 1.0 - l0 - l1;
            double zf, zb, ff, fb;
            if (cam.orthographic) {
              zf = l0 * A.zf + l1 * B.zf + l2 * C.zf;
              zb = l0 * A.zb + l1 * B.zb + l2 * C.zb;
              ff = l0 * A.ff + l1 * B.ff + l2 * C.ff;
              fb = l0 * A.fb + l1 * B.fb + l2 * C.fb;
            } else {
              // Perspective-correct: 1/z and f/z are affine in screen space on a plane.
              const double qf = l0 / A.zf + l1 / B.zf + l2 / C.zf, qb = l0 / A.zb + l1 / B.zb + l2 / C.zb;
              zf = 1.0 / qf;
              zb = 1.0 / qb;
              ff = (l0 * A.ff / A.zf + l1 * B.ff / B.zf + l2 * C.ff / C.zf) * zf;
              fb = (l0 * A.fb / A.zb + l1 * B.fb / B.zb + l2 * C.fb / C.zb) * zb;
            }
            const size_t pix = size_t(y - by0) * kPtTile + size_t(x - bx0);
            float D = float(std::max(0.0, (zb - zf) * per_z[pix]));
            // The ray caster's segment: ray parameters from the depths
            // (perspective: along the normalized ray; orthographic: the
            // view depth from the image plane).
            float ta = float(zf * per_z[pix]);
            if (!cut.empty()) {
              // Cut to the clip region, the end values interpolated (f is
              // linear along the ray in a tet): the ray caster's cut.
              const float c0 = cut[pix][0], c1 = cut[pix][1], tb = ta + D;
              if (!(ta < c1) || !(tb > c0)) continue;
              if (ta < c0 || tb > c1) {
                const float a = std::fmax(ta, c0), b = std::fmin(tb, c1);
                const double wa = D > 0 ? (a - ta) / D : 0, wb = D > 0 ? (b - ta) / D : 0;
                const double fa = ff + (fb - ff) * wa, fbb = ff + (fb - ff) * wb;
                ff = fa;
                fb = fbb;
                ta = a;
                D = std::fmax(0.0f, b - a);
              }
            }
            Accum seg;
            OpticalCache oc;
            if (lit) {
              shading.segment<S>(optics, cam.ray(x, y, W, H), tri.tet, ta, ta + D, float(ff), float(fb), seg, oc);
            } else {
              mesh_segment_iso<S>(optics, D, float(ff), float(fb), seg, oc);
            }
            Accum& a = acc[pix];
            composite_in_front(a, {seg.L, seg.T});  // back to front: this fragment is in front
            ++frags;
          }
      }
      for (int y = by0; y < by1; ++y)
        for (int x = bx0; x < bx1; ++x) {
          const Accum& a = acc[size_t(y - by0) * kPtTile + size_t(x - bx0)];
          mesh_detail::put(img, x, y, a.L, a.T);
        }
      tile_frags[b] = frags;
      progress.add(1);
    });
  });
  if (interrupted()) img.samples_per_pixel = 0;  // not a whole frame
  uint64_t frags = 0;
  for (uint64_t n : tile_frags) frags += n;
  mesh_detail::frame_stats(stats, t0, frags, W, H);
  (void)triangles;
}

}  // namespace optivol
