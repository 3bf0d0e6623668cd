// Cell-traversal ray casting of tetrahedral meshes (render/mesh_renderer.h)
// against independent computations: the continuous integral along each ray
// by long-double quadrature, chords by ray-box and brute-force ray-triangle
// intersection, and the grid renderer on a tetrahedralized grid.
#include "optivol/render/mesh_renderer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>

#include "optivol/error.h"
#include "optivol/field/tetrahedralize.h"
#include "optivol/io/formats.h"
#include "optivol/render/grid_renderer.h"
#include "test_util.h"

namespace optivol {
namespace {

using test::unit_volume;

RenderOptions mesh_options(int w, int h, const std::string& scheme) {
  RenderOptions o = test::exact_options(w, h);
  o.scheme = scheme;
  return o;
}

// A mesh over [0,1]^3 (n cells per axis, Kuhn split) with a linear point field.
std::shared_ptr<TetMesh> linear_cube(int n, GridSplit split = GridSplit::Kuhn6) {
  auto v = unit_volume(n + 1, [](float x, float y, float z) { return 0.2f + 0.3f * x + 0.25f * y + 0.2f * z; });
  return tetrahedralize(*v, split, "lin");
}
float linear_field(Vec3 p) { return 0.2f + 0.3f * p.x + 0.25f * p.y + 0.2f * p.z; }

// The TF as plain points, evaluated in long double (independent of the
// TransferFunctionView's pieces and bins).
struct RefTf {
  std::vector<TfPoint> p;
  bool premultiplied;
  void at(long double v, long double& tau, long double col[3]) const {
    if (v <= p.front().value) return set(p.front(), tau, col);
    if (v >= p.back().value) return set(p.back(), tau, col);
    size_t k = 1;
    while (p[k].value < v) ++k;
    const TfPoint &a = p[k - 1], &b = p[k];
    const long double w = (v - a.value) / ((long double)b.value - a.value);
    tau = a.tau + w * (b.tau - a.tau);
    col[0] = a.r + w * (b.r - a.r);
    col[1] = a.g + w * (b.g - a.g);
    col[2] = a.b + w * (b.b - a.b);
  }
  static void set(const TfPoint& q, long double& tau, long double col[3]) {
    tau = q.tau;
    col[0] = q.r, col[1] = q.g, col[2] = q.b;
  }
};

// The emission-absorption integral along a chord of length L on which the
// scalar goes linearly from fa to fb: cut at the TF breakpoints (where the
// integrand has kinks), the optical depth by the trapezoid rule on fine steps
// (exact for tau linear on each), the emission by the midpoint rule on the
// same steps, refined until it is far below the tolerances used here.
struct RefResult {
  long double L[3], T;
};
RefResult reference_chord(const RefTf& tf, long double fa, long double fb, long double L) {
  RefResult r{{0, 0, 0}, 1};
  if (L <= 0) return r;
  std::vector<long double> cuts = {0, 1};
  for (const TfPoint& q : tf.p) {
    const long double x = (q.value - fa) / (fb - fa);
    if (fb != fa && x > 0 && x < 1) cuts.push_back(x);
  }
  std::sort(cuts.begin(), cuts.end());
  long double depth = 0;
  for (size_t c = 0; c + 1 < cuts.size(); ++c) {
    const int n = 4000;
    const long double x0 = cuts[c], h = (cuts[c + 1] - cuts[c]) / n;
    for (int i = 0; i < n; ++i) {
      long double ta, tm, tb, ca[3], cm[3], cb[3];
      tf.at(fa + (fb - fa) * (x0 + i * h), ta, ca);
      tf.at(fa + (fb - fa) * (x0 + (i + 0.5L) * h), tm, cm);
      tf.at(fa + (fb - fa) * (x0 + (i + 1) * h), tb, cb);
      // Source at the midpoint, attenuated by the depth to it (trapezoid on
      // the linear tau from the step's front to its midpoint).
      const long double d_mid = depth + 0.25L * (ta + tm) * h * L;
      for (int k = 0; k < 3; ++k) r.L[k] += (tf.premultiplied ? cm[k] : tm * cm[k]) * expl(-d_mid) * h * L;
      depth += 0.5L * (ta + tb) * h * L;
    }
  }
  r.T = expl(-depth);
  return r;
}

bool box_chord(const Ray& r, Vec3 lo, Vec3 hi, double& t0, double& t1) {
  t0 = 0, t1 = 1e30;
  for (int a = 0; a < 3; ++a) {
    const double inv = 1.0 / double(r.d[a]);
    double ta = (double(lo[a]) - r.o[a]) * inv, tb = (double(hi[a]) - r.o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 < t1;
}

TransferFunction kinked_tf(bool premultiplied) {
  return TransferFunction({{0.25f, 0.1f, 0.2f, 0.9f, 0.5f},
                           {0.4f, 0.9f, 0.5f, 0.1f, 6.0f},
                           {0.55f, 0.2f, 0.9f, 0.3f, 1.0f},
                           {0.7f, 1.0f, 0.3f, 0.6f, 9.0f},
                           {0.85f, 0.5f, 0.5f, 0.5f, 2.0f}},
                          premultiplied);
}

Camera cube_camera() {
  Camera c;
  c.position = Vec3(2.1f, 1.7f, -1.6f);
  c.focal_point = Vec3(0.5f, 0.5f, 0.5f);
  c.view_up = Vec3(0, 1, 0);
  c.view_angle = 28;
  return c;
}

// Max over pixels of |rendered - reference| (RGB and alpha) for the linear
// field on the unit cube, the reference per pixel from reference_chord.
double error_against_reference(const Image& img, const TransferFunction& tf, const Camera& cam) {
  const CameraView v = cam.view();
  const RefTf ref{tf.points(), tf.premultiplied()};
  double worst = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const Ray r = v.ray(x, y, img.width, img.height);
      double t0, t1;
      RefResult e{{0, 0, 0}, 1};
      if (box_chord(r, Vec3(0), Vec3(1), t0, t1))
        e = reference_chord(ref, linear_field(r.at(float(t0))), linear_field(r.at(float(t1))), t1 - t0);
      const float* p = img.pixel(x, y);
      for (int k = 0; k < 3; ++k) worst = std::max(worst, std::fabs(double(p[k]) - double(e.L[k])));
      worst = std::max(worst, std::fabs(double(p[3]) - double(1 - e.T)));
    }
  return worst;
}

TEST(MeshRenderer, LinearSchemeIsExactForALinearFieldAndPiecewiseLinearTf) {
  // Williams–Max with the TF cut at its breakpoints is exact on every tet;
  // what remains is float rounding over ~10 segments and ~5 pieces each
  // (1e-6), and the reference's own midpoint error (h^2 / 24 on 4000 steps:
  // 1e-9). Both colour conventions.
  const MeshRenderer r(linear_cube(3));
  for (bool pre : {false, true}) {
    const TransferFunction tf = kinked_tf(pre);
    const Image img = r.render(tf, cube_camera(), mesh_options(20, 20, "linear"));
    EXPECT_LT(error_against_reference(img, tf, cube_camera()), 1e-5) << pre;
  }
}

// The renderer with the batch (the default) and without it (simd off: the
// per-segment estimator) gives the same image bit for bit, on a curved field
// whose TF has breakpoints crossed inside tets and early termination on.
TEST(MeshRenderer, BatchedLinearSchemeGivesTheSameImage) {
  auto vol = unit_volume(17, [](float x, float y, float z) {
    return 0.5f + 0.25f * std::sin(6 * x) * std::cos(5 * y) + 0.2f * std::sin(4 * z + x);
  });
  const MeshRenderer r(tetrahedralize(*vol, GridSplit::Kuhn6));
  for (bool pre : {false, true}) {
    const TransferFunction tf({{0.0f, 0, 0, 0, 0},
                               {0.3f, 0.9f, 0.4f, 0.1f, 4.0f},
                               {0.45f, 0.2f, 0.8f, 0.3f, 30.0f},
                               {0.5f, 0.3f, 0.2f, 0.9f, 2.0f},
                               {0.7f, 1.0f, 1.0f, 1.0f, 60.0f},
                               {1.0f, 0.1f, 0.5f, 0.2f, 10.0f}},
                              pre);
    RenderOptions o = mesh_options(48, 48, "linear");
    o.ert_threshold = 0.02f;
    const Image batched = r.render(tf, test::oblique_camera(), o);
    o.simd = false;
    const Image one_by_one = r.render(tf, test::oblique_camera(), o);
    EXPECT_EQ(test::max_abs_diff(batched, one_by_one), 0.0) << pre;
    int opaque = 0;
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 48; ++x) opaque += batched.pixel(x, y)[3] > 0.98f;
    EXPECT_GT(opaque, 100) << "early termination must be exercised";
  }
}

TEST(MeshRenderer, OtherSchemesConvergeToTheExactIntegralAtTheirOrders) {
  const MeshRenderer r(linear_cube(3));
  const TransferFunction tf = kinked_tf(false);
  const Camera cam = cube_camera();
  auto err = [&](RenderOptions o) { return error_against_reference(r.render(tf, cam, o), tf, cam); };
  // Sub-stepped Iteration B is second order and Iteration A first order in
  // the sub-step (the TF's kinks inside a sub-step cost O(h^2) per kink,
  // no worse): halving h divides the error by about 4 and 2.
  RenderOptions o = mesh_options(16, 16, "exact");
  o.step = 0.02f;
  const double e1 = err(o);
  o.step = 0.01f;
  const double e2 = err(o);
  EXPECT_GT(e1 / e2, 3.0) << e1 << " " << e2;
  EXPECT_LT(e2, 2e-3);
  o.scheme = "riemann";
  o.step = 0.01f;
  const double r1 = err(o);
  o.step = 0.005f;
  const double r2 = err(o);
  EXPECT_GT(r1 / r2, 1.6) << r1 << " " << r2;
  EXPECT_LT(r2, 0.05);
  // Gauss–Legendre: not exact across TF kinks inside a segment, but its error
  // falls as n grows.
  o.scheme = "gauss";
  o.gauss_points = 2;
  const double g2 = err(o);
  o.gauss_points = 8;
  const double g8 = err(o);
  EXPECT_LT(g8, 0.5 * g2) << g2 << " " << g8;
  EXPECT_LT(g8, 2e-2);
  // constant: second order in the segment length where the TF is smooth (one
  // piece here), so refining the mesh (cells 1/3 -> 1/6) divides its error by
  // about 4.
  const TransferFunction smooth({{0.2f, 0.1f, 0.3f, 0.9f, 0.5f}, {0.95f, 0.9f, 0.6f, 0.1f, 4.0f}}, false);
  const MeshRenderer fine(linear_cube(6));
  o = mesh_options(16, 16, "constant");
  const double c3 = error_against_reference(r.render(smooth, cam, o), smooth, cam);
  const double c6 = error_against_reference(fine.render(smooth, cam, o), smooth, cam);
  EXPECT_GT(c3 / c6, 3.0) << c3 << " " << c6;
}

TEST(MeshRenderer, GaussIsExactForSmoothIntegrandsAtHighOrder) {
  // One linear TF piece over the whole field range: the integrand C(s)
  // exp(-phi(s)) is smooth (entire) on each segment, and 8-point Gauss on
  // segments of optical depth below 2 is exact to float rounding.
  const MeshRenderer r(linear_cube(3));
  const TransferFunction tf({{0.2f, 0.1f, 0.3f, 0.9f, 0.5f}, {0.95f, 0.9f, 0.6f, 0.1f, 4.0f}}, false);
  RenderOptions o = mesh_options(16, 16, "gauss");
  o.gauss_points = 8;
  EXPECT_LT(error_against_reference(r.render(tf, cube_camera(), o), tf, cube_camera()), 1e-5);
  o.gauss_points = 1;  // the midpoint rule: visibly worse
  EXPECT_GT(error_against_reference(r.render(tf, cube_camera(), o), tf, cube_camera()), 1e-4);
}

TEST(MeshRenderer, PreintegrationConvergesToLinearAsTheTableGrows) {
  // The table interpolates (E, T) bilinearly in the scalars and linearly in
  // the length, and the incremental build adds one interpolation per layer:
  // the error against the exact scheme falls with the table size.
  const MeshRenderer r(linear_cube(3));
  const TransferFunction tf = kinked_tf(false);
  const Camera cam = cube_camera();
  const Image exact = r.render(tf, cam, mesh_options(16, 16, "linear"));
  double prev = 1e30;
  for (int n : {16, 64, 256}) {
    RenderOptions o = mesh_options(16, 16, "preintegrated");
    o.preint_size = n;
    o.preint_lengths = n / 2;
    const double e = test::max_abs_diff(r.render(tf, cam, o), exact);
    EXPECT_LT(e, 0.6 * prev) << n;
    prev = e;
  }
  EXPECT_LT(prev, 5e-3);
}

TEST(MeshRenderer, TetrahedralizedGridMatchesTheGridRenderer) {
  // A linear field sampled on a 9^3 grid: trilinear interpolation and the
  // tets' linear interpolation both reproduce it exactly, so the grid
  // renderer's image converges to the mesh renderer's as its step shrinks
  // (Iteration B on the grid is second order: the difference falls ~4x when
  // the step halves).
  auto vol = unit_volume(9, [](float x, float y, float z) { return 0.2f + 0.3f * x + 0.25f * y + 0.2f * z; });
  const TransferFunction tf = kinked_tf(false);
  const Camera cam = cube_camera();
  for (GridSplit split : {GridSplit::Kuhn6, GridSplit::Alternating5}) {
    const MeshRenderer mr(tetrahedralize(*vol, split));
    const Image mesh_img = mr.render(tf, cam, mesh_options(24, 24, "linear"));
    const GridRenderer gr(vol);
    RenderOptions o = test::exact_options(24, 24);
    o.step = 0.01f;
    const double d1 = test::max_abs_diff(gr.render(tf, cam, o), mesh_img);
    o.step = 0.005f;
    const double d2 = test::max_abs_diff(gr.render(tf, cam, o), mesh_img);
    EXPECT_GT(d1 / d2, 3.0) << d1 << " " << d2;
    EXPECT_LT(d2, 5e-4);
  }
}

// ---- Robustness: vertices, edges, orientation, non-convex meshes, holes ----

// A lattice of unit cells over [0, n]^3 with integer coordinates, Kuhn-split,
// keeping the cells `keep(i, j, k)` accepts; constant field 1.
struct LatticeMesh {
  std::shared_ptr<TetMesh> mesh;
  std::vector<std::array<int, 3>> cells;
};
LatticeMesh lattice(int n, const std::function<bool(int, int, int)>& keep, bool flip_some = false) {
  LatticeMesh L;
  L.mesh = std::make_shared<TetMesh>("lattice");
  TetMesh& m = *L.mesh;
  auto id = [n](int i, int j, int k) { return int32_t(i + (n + 1) * (j + (n + 1) * k)); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) m.points.push_back(Vec3(float(i), float(j), float(k)));
  std::mt19937 rng(3);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        if (!keep(i, j, k)) continue;
        L.cells.push_back({i, j, k});
        int32_t c[8];
        for (int b = 0; b < 8; ++b) c[b] = id(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
        static const int path[6][2] = {{1, 3}, {1, 5}, {2, 3}, {2, 6}, {4, 5}, {4, 6}};
        for (const auto& p : path) {
          std::array<int32_t, 4> t{c[0], c[p[0]], c[p[1]], c[7]};
          if (flip_some && (rng() & 1)) std::swap(t[1], t[2]);  // the other orientation
          m.add_tetrahedron(t);
        }
      }
  m.fields.push_back({"one", false, std::vector<float>(m.points.size(), 1.0f)});
  m.finalize();
  return L;
}

// tau = 1 everywhere, particle colour 1: T = exp(-chord), E = 1 - T.
TransferFunction unit_tau_tf() { return TransferFunction({{0.0f, 1, 1, 1, 1.0f}, {2.0f, 1, 1, 1, 1.0f}}, false); }

double chord_through_cells(const Ray& r, const std::vector<std::array<int, 3>>& cells) {
  double total = 0;
  for (const auto& c : cells) {
    double t0, t1;
    const Vec3 lo{float(c[0]), float(c[1]), float(c[2])};
    if (box_chord(r, lo, lo + Vec3(1), t0, t1)) total += t1 - t0;
  }
  return total;
}

// Every pixel's optical depth -ln T equals its chord through the kept cells.
void expect_chords(const MeshRenderer& mr, const LatticeMesh& L, const Camera& cam, int w, int h, double tol) {
  RenderStats st;
  const Image img = mr.render(unit_tau_tf(), cam, mesh_options(w, h, "linear"), &st);
  EXPECT_EQ(st.aborted_rays, 0u);
  EXPECT_EQ(st.ties, 0u);  // exact signs: every sign pattern is one a line gives
  const CameraView v = cam.view();
  int bad = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double want = chord_through_cells(v.ray(x, y, w, h), L.cells);
      const double got = -std::log(1.0 - double(img.pixel(x, y)[3]));
      if (std::fabs(got - want) > tol) ++bad;
      EXPECT_NEAR(got, want, tol) << x << " " << y;
      if (bad > 5) return;
    }
}

TEST(MeshRenderer, RaysAlongEdgesAndThroughVerticesNeitherSkipNorDoubleCount) {
  // Orthographic rays along +z through the lattice points (i, j): every ray
  // runs along mesh edges and through vertices, the worst case for exit-face
  // choice. Pixel centres land exactly on integers (4 pixels, scale 2,
  // centred at 1.5: binary-exact). Interior lines must see the full chord 3;
  // lines on the boundary may legitimately see 0 or 3, but nothing else.
  const LatticeMesh L = lattice(3, [](int, int, int) { return true; });
  const MeshRenderer mr(L.mesh);
  Camera cam;
  cam.position = Vec3(1.5f, 1.5f, -2.0f);
  cam.focal_point = Vec3(1.5f, 1.5f, 0.0f);
  cam.view_up = Vec3(0, 1, 0);
  cam.parallel_scale = 2.0f;
  RenderStats st;
  const Image img = mr.render(unit_tau_tf(), cam, mesh_options(4, 4, "linear"), &st);
  EXPECT_EQ(st.aborted_rays, 0u);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) {
      const double depth = -std::log(1.0 - double(img.pixel(x, y)[3]));
      const bool interior = x > 0 && x < 3 && y > 0 && y < 3;
      if (interior)
        EXPECT_NEAR(depth, 3.0, 1e-5) << x << " " << y;
      else
        EXPECT_TRUE(std::fabs(depth) < 1e-5 || std::fabs(depth - 3.0) < 1e-5) << x << " " << y << " " << depth;
    }
  // Rays along the main diagonal (1,1,1) through lattice points: each runs
  // along the edge all six Kuhn tets of a cell share. Chord through the cube
  // of side 3 from (0,0,0)+(u,v,0)-offsets, checked against ray-box.
  Camera diag;
  diag.position = Vec3(-1, -1, -1);
  diag.focal_point = Vec3(1.5f, 1.5f, 1.5f);
  diag.view_up = Vec3(0, 0, 1);
  diag.parallel_scale = 1.2f;
  expect_chords(mr, L, diag, 33, 33, 2e-5);
}

TEST(MeshRenderer, BothTetOrientationsGiveTheSameImage) {
  const LatticeMesh a = lattice(3, [](int, int, int) { return true; });
  const LatticeMesh b = lattice(
      3, [](int, int, int) { return true; }, true);
  ASSERT_GT(b.mesh->quality().negative, 0u);
  ASSERT_GT(b.mesh->quality().positive, a.mesh->quality().positive / 4);
  const MeshRenderer ra(a.mesh), rb(b.mesh);
  const Camera cam = [] {
    Camera c;
    c.position = Vec3(6.3f, 4.1f, -5.2f);
    c.focal_point = Vec3(1.5f, 1.5f, 1.5f);
    c.view_up = Vec3(0, 1, 0);
    return c;
  }();
  // The walk never reads the stored winding, so the paths are the same; only
  // the vertex order within boundary faces differs, which reorders the
  // float sums of the entry point (a few ulps of values below 1).
  EXPECT_LT(test::max_abs_diff(ra.render(unit_tau_tf(), cam, mesh_options(40, 40, "linear")),
                               rb.render(unit_tau_tf(), cam, mesh_options(40, 40, "linear"))),
            1e-5);
  expect_chords(rb, b, cam, 40, 40, 2e-5);
}

TEST(MeshRenderer, NonConvexMeshesAndHolesAreWalkedAcrossEveryComponent) {
  // A U (a notch cut from the top of a 4^3 block) seen from the side, so rays
  // leave one arm and re-enter the other; and a block with an interior
  // cavity, whose rays leave through the cavity's faces and re-enter.
  const LatticeMesh u = lattice(4, [](int i, int, int k) { return !(i >= 1 && i <= 2 && k >= 2); });
  const LatticeMesh hole = lattice(4, [](int i, int j, int k) { return !(i == 1 && j >= 1 && j <= 2 && k == 2); });
  ASSERT_GT(hole.mesh->boundary_faces(), size_t(12 * 16));  // the cavity's faces are boundary too
  Camera side;
  side.position = Vec3(-6.0f, 1.7f, 3.1f);
  side.focal_point = Vec3(2.0f, 2.1f, 2.4f);
  side.view_up = Vec3(0, 0, 1);
  side.view_angle = 40;
  for (const LatticeMesh* L : {&u, &hole}) {
    const MeshRenderer mr(L->mesh);
    RenderStats st;
    mr.render(unit_tau_tf(), side, mesh_options(32, 32, "linear"), &st);
    expect_chords(mr, *L, side, 32, 32, 2e-5);
  }
}

TEST(MeshRenderer, IsosurfacesSitAtTheExactCrossing) {
  // An opaque isosurface f = v on the linear field: the ray stops exactly at
  // the crossing, so alpha = 1 and the colour is the medium in front of it
  // plus T times the TF colour at v. With tau = 0 in front, the pixel is the
  // TF colour at v exactly.
  const MeshRenderer r(linear_cube(3));
  const TransferFunction tf({{0.0f, 0.2f, 0.4f, 0.8f, 0.0f}, {1.0f, 1.0f, 0.6f, 0.0f, 0.0f}}, false);
  RenderOptions o = mesh_options(12, 12, "linear");
  o.isovalues = {0.6f};
  const Image img = r.render(tf, cube_camera(), o);
  const CameraView v = cube_camera().view();
  int hits = 0;
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 12; ++x) {
      const Ray ray = v.ray(x, y, 12, 12);
      double t0, t1;
      if (!box_chord(ray, Vec3(0), Vec3(1), t0, t1)) continue;
      const float fa = linear_field(ray.at(float(t0))), fb = linear_field(ray.at(float(t1)));
      const float* p = img.pixel(x, y);
      if ((fa >= 0.6f) != (fb >= 0.6f)) {
        ++hits;
        EXPECT_NEAR(p[3], 1.0f, 1e-6);
        EXPECT_NEAR(p[0], 0.2f + 0.8f * 0.6f, 1e-5);
        EXPECT_NEAR(p[2], 0.8f - 0.8f * 0.6f, 1e-5);
      } else {
        EXPECT_EQ(p[3], 0.0f);
      }
    }
  EXPECT_GT(hits, 20);
  // Semi-transparent: alpha is the surface opacity where it is crossed once.
  o.iso_opacity = 0.35f;
  const Image half = r.render(tf, cube_camera(), o);
  float mx = 0;
  for (int i = 0; i < 144; ++i) mx = std::max(mx, half.rgba[size_t(i) * 4 + 3]);
  EXPECT_NEAR(mx, 0.35f, 1e-6);
}

// ---- Real meshes ----

// Chord of a ray through a closed triangulated surface: all crossings in
// double precision (Möller–Trumbore), sorted, paired.
double brute_force_chord(const Ray& r, const std::vector<Vec3>& points, const std::vector<BoundaryFace>& faces) {
  std::vector<double> ts;
  const double o[3] = {r.o.x, r.o.y, r.o.z}, d[3] = {r.d.x, r.d.y, r.d.z};
  for (const BoundaryFace& f : faces) {
    double p[3][3];
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) p[k][a] = points[size_t(f.v[k])][a];
    double e1[3], e2[3], s[3], h[3], q[3];
    for (int a = 0; a < 3; ++a) e1[a] = p[1][a] - p[0][a], e2[a] = p[2][a] - p[0][a], s[a] = o[a] - p[0][a];
    h[0] = d[1] * e2[2] - d[2] * e2[1], h[1] = d[2] * e2[0] - d[0] * e2[2], h[2] = d[0] * e2[1] - d[1] * e2[0];
    const double det = e1[0] * h[0] + e1[1] * h[1] + e1[2] * h[2];
    if (std::fabs(det) < 1e-300) continue;
    const double u = (s[0] * h[0] + s[1] * h[1] + s[2] * h[2]) / det;
    q[0] = s[1] * e1[2] - s[2] * e1[1], q[1] = s[2] * e1[0] - s[0] * e1[2], q[2] = s[0] * e1[1] - s[1] * e1[0];
    const double v = (d[0] * q[0] + d[1] * q[1] + d[2] * q[2]) / det;
    if (u < 0 || v < 0 || u + v > 1) continue;
    const double t = (e2[0] * q[0] + e2[1] * q[1] + e2[2] * q[2]) / det;
    if (t > 0) ts.push_back(t);
  }
  std::sort(ts.begin(), ts.end());
  double c = 0;
  for (size_t i = 0; i + 1 < ts.size(); i += 2) c += ts[i + 1] - ts[i];
  return c;
}

TEST(MeshRenderer, RealMeshesRenderWithoutHoles) {
  // Constant tau: every pixel's optical depth is tau times its chord through
  // the mesh, which a brute-force intersection with every boundary triangle
  // gives independently. A skipped tet or a missed re-entry shows as a pixel
  // whose depth falls short. The bound covers float positions relative to
  // double ones (1e-6 of the mesh size per crossing).
  for (const char* name : {"fire_ug.vtu", "disk_out_ref.ex2", "hyper.dx"}) {
    SCOPED_TRACE(name);
    const std::string path = test::data(name);
    ASSERT_TRUE(std::ifstream(path).good()) << "run scripts/fetch-data.sh";
    const auto mesh = read_mesh(path);
    const MeshRenderer mr(mesh);
    const Bbox b = mr.bounds();
    const float diag = length(b.hi - b.lo);
    const auto [lo, hi] = std::minmax_element(mesh->fields[0].values.begin(), mesh->fields[0].values.end());
    const TransferFunction tf({{*lo, 1, 1, 1, 1.0f / diag}, {std::max(*hi, *lo + 1), 1, 1, 1, 1.0f / diag}}, false);
    Camera cam;
    cam.focal_point = (b.lo + b.hi) * 0.5f;
    cam.position = cam.focal_point + Vec3(0.83f, -1.9f, 0.61f) * diag;
    cam.view_up = Vec3(0, 0, 1);
    cam.view_angle = 24;
    RenderStats st;
    const int n = 48;
    const Image img = mr.render(tf, cam, mesh_options(n, n, "linear"), &st);
    EXPECT_EQ(st.aborted_rays, 0u);
    const CameraView v = cam.view();
    int covered = 0, bad = 0;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double want = brute_force_chord(v.ray(x, y, n, n), mr.positions(), mr.bvh().faces);
        const double got = -std::log(1.0 - double(img.pixel(x, y)[3])) * diag;
        covered += want > 0;
        if (std::fabs(got - want) > 1e-4 * diag) ++bad;
      }
    EXPECT_GT(covered, n * n / 8);
    EXPECT_EQ(bad, 0);
  }
}

TEST(MeshRenderer, OptionsAreValidatedForMeshes) {
  const MeshRenderer r(linear_cube(1));
  const TransferFunction tf = kinked_tf(false);
  auto fails_with = [&](RenderOptions o, const std::string& what) {
    try {
      r.render(tf, cube_camera(), o);
      ADD_FAILURE() << "expected an error about " << what;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  RenderOptions o = mesh_options(4, 4, "taylor");
  fails_with(o, "'taylor' is a grid scheme");
  o = mesh_options(4, 4, "linear");
  o.field = "pressure";
  fails_with(o, "no field 'pressure' (fields: lin)");
  o = mesh_options(4, 4, "linear");
  o.order = "back-to-front";
  fails_with(o, "front to back");
  o = mesh_options(4, 4, "gauss");
  o.gauss_points = 40;
  fails_with(o, "gauss_points");
}

}  // namespace
}  // namespace optivol

namespace optivol {
namespace {

TEST(MeshRenderer, EmptySpaceSkippingIsExact) {
  // Blobs on a tetrahedralized grid with a TF that is zero below 0.1: rays
  // walk only the tets where the TF is not zero, entering them through the
  // boundary of that region. The image must equal the full walk's to float
  // rounding, with far fewer segments; and an isosurface in the TF's empty
  // range must keep its tets.
  auto vol = test::unit_volume(17, test::blobs);
  const MeshRenderer r(tetrahedralize(*vol, GridSplit::Alternating5));
  const TransferFunction tf = test::blob_tf();
  const Camera cam = test::oblique_camera();
  RenderOptions o = mesh_options(48, 48, "linear");
  RenderStats skip, full;
  const Image a = r.render(tf, cam, o, &skip);
  o.empty_space_skipping = false;
  const Image b = r.render(tf, cam, o, &full);
  EXPECT_LT(test::max_abs_diff(a, b), 1e-5);
  EXPECT_LT(skip.samples, full.samples / 2);
  EXPECT_EQ(skip.aborted_rays, 0u);
  o.isovalues = {0.05f};  // where the TF is zero
  const Image c = r.render(tf, cam, o);
  o.empty_space_skipping = true;
  const Image d = r.render(tf, cam, o);
  EXPECT_LT(test::max_abs_diff(c, d), 1e-5);
  EXPECT_GT(test::max_abs_diff(a, d), 0.1);  // the surface is there
}

}  // namespace
}  // namespace optivol

namespace optivol {
namespace {

// ---- Projected tetrahedra ----

// Per-pixel difference statistics between two images (RGB and alpha).
struct Diff {
  double max = 0, mean = 0;
  size_t over = 0;  // pixels with a channel off by more than 1e-3
};
Diff diff(const Image& a, const Image& b) {
  Diff d;
  const size_t n = size_t(a.width) * size_t(a.height);
  for (size_t i = 0; i < n; ++i) {
    double m = 0;
    for (int c = 0; c < 4; ++c) m = std::max(m, std::fabs(double(a.rgba[i * 4 + c]) - double(b.rgba[i * 4 + c])));
    d.max = std::max(d.max, m);
    d.mean += m / double(n);
    d.over += m > 1e-3;
  }
  return d;
}

TEST(ProjectedTetrahedra, EqualsTheRayCasterOnConvexAndNonConvexMeshes) {
  // Same segments, same scheme: the images agree to float rounding (the
  // per-fragment depth and scalar are interpolated perspective-correctly,
  // which is exact on each tet face, but rounds differently from the walk's
  // barycentric weights), 1e-4 here. Meshes: the linear cube (perspective,
  // kinked TF), a U and a block with a cavity (rays leave and re-enter).
  const TransferFunction kinked = kinked_tf(false);
  RenderOptions o = mesh_options(40, 40, "linear");
  RenderOptions p = o;
  p.method = "projected";
  {
    const MeshRenderer r(linear_cube(3));
    const Diff d = diff(r.render(kinked, cube_camera(), o), r.render(kinked, cube_camera(), p));
    EXPECT_LT(d.max, 1e-4);
  }
  Camera side;
  side.position = Vec3(-6.0f, 1.7f, 3.1f);
  side.focal_point = Vec3(2.0f, 2.1f, 2.4f);
  side.view_up = Vec3(0, 0, 1);
  side.view_angle = 40;
  const LatticeMesh u = lattice(4, [](int i, int, int k) { return !(i >= 1 && i <= 2 && k >= 2); });
  const LatticeMesh hole = lattice(4, [](int i, int j, int k) { return !(i == 1 && j >= 1 && j <= 2 && k == 2); });
  const TransferFunction tau({{0.0f, 0.9f, 0.5f, 0.2f, 0.4f}, {2.0f, 0.9f, 0.5f, 0.2f, 0.4f}}, false);
  for (const LatticeMesh* L : {&u, &hole}) {
    const MeshRenderer r(L->mesh);
    const Diff d = diff(r.render(tau, side, o), r.render(tau, side, p));
    EXPECT_LT(d.max, 1e-4);
  }
}

TEST(ProjectedTetrahedra, EqualsTheRayCasterOnARealNonConvexMesh) {
  // disk_out_ref (a hole where the disk is) with its temperature TF. The
  // rasterizer snaps vertices to 1/4096 pixel, so a pixel centre within
  // 1/8192 pixel of a silhouette edge may be covered differently from the ray
  // caster's exact predicates, taking or missing one tet's whole chord:
  // allow 0.01% of pixels above 1e-3 and a mean difference below 1e-5.
  const std::string path = test::data("disk_out_ref.ex2");
  ASSERT_TRUE(std::ifstream(path).good()) << "run scripts/fetch-data.sh";
  const MeshRenderer r(read_mesh(path));
  const TransferFunction tf =
      load_transfer_function(std::string(OPTIVOL_SOURCE_DIR) + "/scenes/tf/disk-temperature.json");
  Camera cam;
  cam.position = Vec3(34, -30, 14);
  cam.focal_point = Vec3(0, 0, 0.5f);
  cam.view_up = Vec3(0, 0, 1);
  RenderOptions o = mesh_options(160, 160, "linear");
  o.field = "Temp";
  RenderOptions p = o;
  p.method = "projected";
  const Diff d = diff(r.render(tf, cam, o), r.render(tf, cam, p));
  EXPECT_LT(d.mean, 1e-5);
  EXPECT_LE(d.over, size_t(160 * 160 / 10000 + 1));
}

TEST(ProjectedTetrahedra, VisibilityCyclesAreReported) {
  // Three thin sticks in a pinwheel: each lies over the next where they
  // cross, so no back-to-front order exists. The projected method must say
  // so; the ray caster, which needs no order, renders them.
  auto m = std::make_shared<TetMesh>("pinwheel");
  const float r = 0.5f, L = 1.5f, w = 0.2f;
  for (int k = 0; k < 3; ++k) {
    const float th = 2.0943951f * float(k);
    const Vec3 d(std::cos(th), std::sin(th), 0), n(-std::sin(th), std::cos(th), 0);
    const Vec3 c = n * r;
    const Vec3 a = c - d * L + Vec3(0, 0, -1), b = c + d * L + Vec3(0, 0, 1);  // z from -1 to 1 along the stick
    const int32_t base = int32_t(m->points.size());
    m->points.push_back(a + n * w);
    m->points.push_back(a - n * w);
    m->points.push_back(b + Vec3(0, 0, w));
    m->points.push_back(b - Vec3(0, 0, w));
    m->add_tetrahedron({base, base + 1, base + 2, base + 3});
  }
  m->fields.push_back({"one", false, std::vector<float>(m->points.size(), 1.0f)});
  m->finalize();
  const MeshRenderer mr(m);
  Camera top;
  top.position = Vec3(0, 0, 5);
  top.focal_point = Vec3(0, 0, 0);
  top.view_up = Vec3(0, 1, 0);
  top.parallel_scale = 2.0f;
  RenderOptions o = mesh_options(160, 160, "linear");
  const Image img = mr.render(unit_tau_tf(), top, o);
  double alpha = 0;
  for (int i = 0; i < 160 * 160; ++i) alpha += img.rgba[size_t(i) * 4 + 3];
  EXPECT_GT(alpha, 50.0);
  o.method = "projected";
  try {
    mr.render(unit_tau_tf(), top, o);
    ADD_FAILURE() << "expected a visibility cycle";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("visibility cycle"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace optivol

namespace optivol {
namespace {

TEST(MeshRenderer, ZeroVolumeTetsAreReportedAndWalkedThrough) {
  // Two square pyramids on the quad (a, b, c, d) in z = 0, the upper one cut
  // along the diagonal ac, the lower one along bd, glued by the flat tet
  // (a, b, c, d): a conforming mesh with one zero-volume cell. Rays cross the
  // flat tet with a zero-length segment; every chord must match brute-force
  // intersection with the boundary, and the quality count must report it.
  auto m = std::make_shared<TetMesh>("sliver");
  m->points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0), Vec3(0.5f, 0.5f, 1), Vec3(0.5f, 0.5f, -1)};
  m->add_tetrahedron({0, 1, 2, 4});  // upper pyramid, diagonal 0-2
  m->add_tetrahedron({0, 2, 3, 4});
  m->add_tetrahedron({0, 1, 3, 5});  // lower pyramid, diagonal 1-3
  m->add_tetrahedron({1, 2, 3, 5});
  m->add_tetrahedron({0, 1, 2, 3});  // flat
  m->fields.push_back({"one", false, std::vector<float>(m->points.size(), 1.0f)});
  m->finalize();
  EXPECT_EQ(m->quality().degenerate, 1u);
  EXPECT_EQ(m->boundary_faces(), 8u);
  const MeshRenderer mr(m);
  Camera cam;
  cam.position = Vec3(1.9f, -2.3f, 2.7f);
  cam.focal_point = Vec3(0.5f, 0.5f, 0);
  cam.view_up = Vec3(0, 0, 1);
  cam.view_angle = 40;
  const int n = 40;
  RenderStats st;
  const Image img = mr.render(unit_tau_tf(), cam, mesh_options(n, n, "linear"), &st);
  EXPECT_EQ(st.aborted_rays, 0u);
  const CameraView v = cam.view();
  int covered = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const double want = brute_force_chord(v.ray(x, y, n, n), mr.positions(), mr.bvh().faces);
      const double got = -std::log(1.0 - double(img.pixel(x, y)[3]));
      covered += want > 0;
      EXPECT_NEAR(got, want, 1e-5) << x << " " << y;
    }
  EXPECT_GT(covered, 100);
}

}  // namespace
}  // namespace optivol

namespace optivol {
namespace {

TEST(MeshRenderer, PerspectiveCameraInsideTheMesh) {
  // The eye inside a U-shaped block: every ray starts in the eye's tet, its
  // first segment clipped at the eye, and leaves and re-enters through the
  // notch. The chord is measured from the eye (t >= 0) through the cells.
  const LatticeMesh u = lattice(4, [](int i, int, int k) { return !(i >= 1 && i <= 2 && k >= 2); });
  const MeshRenderer mr(u.mesh);
  Camera cam;
  cam.position = Vec3(0.37f, 2.21f, 3.13f);  // in the left arm
  cam.focal_point = Vec3(3.5f, 1.9f, 2.6f);
  cam.view_up = Vec3(0, 0, 1);
  cam.view_angle = 100;
  expect_chords(mr, u, cam, 36, 36, 2e-5);
}

// A ray that starts on a face of its tet and lies in that face's plane: the
// walk's exact predicates decide as for a symbolically perturbed line, which
// may pass beside the start tet, through its neighbour. The eye sits on a
// Kuhn diagonal plane x - i = y - j of its cell, looking along +z: the
// pixels with i + j = 7 (binary-exact centres) see rays in that plane. Every
// chord from the eye must be the ray-box distance (before the fallback to the
// line's first boundary entry, those rays saw nothing; the same held for
// shadow rays from samples on such planes, ChromaticEa.ShadowedShading...).
TEST(MeshRenderer, RaysFromAFaceInItsPlaneStartInTheMesh) {
  const LatticeMesh L = lattice(3, [](int, int, int) { return true; });
  const MeshRenderer mr(L.mesh);
  Camera cam;
  cam.position = Vec3(1.25f, 1.25f, 1.5f);
  cam.focal_point = Vec3(1.25f, 1.25f, 3.0f);
  cam.view_up = Vec3(0, 1, 0);
  cam.view_angle = 90;
  expect_chords(mr, L, cam, 8, 8, 2e-5);
}

}  // namespace
}  // namespace optivol
