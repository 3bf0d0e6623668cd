// Per-field data the mesh renderer derives on first use and caches: the
// world-unit gradients (per tet, or least-squares per point), Stewart's
// vicinity per point, and point queries for tests (render/mesh_renderer.h).
#include <algorithm>
#include <cmath>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/error.h"
#include "optivol/render/mesh_renderer.h"

namespace optivol {

const std::vector<Vec3>& MeshRenderer::gradients(const std::string& name, bool vertex) const {
  const FieldData& fd = field(name);
  if (!m_grad.g.empty() && m_grad.field == fd.name && m_grad.vertex == vertex) return m_grad.g;
  const size_t nt = m_tets.size(), np = m_positions.size();
  std::vector<Vec3> cell(nt);
  auto value = [&](int32_t v) { return double(fd.points[size_t(v)].f); };
  auto pos = [&](int32_t v) {
    const Vec3 p = m_positions[size_t(v)];
    return std::array<double, 3>{p.x, p.y, p.z};
  };
  if (!vertex) {
    // Solve [e1; e2; e3] g = (f1 - f0, f2 - f0, f3 - f0) by Cramer's rule.
    parallel_blocks(nt, 0, [&](size_t t) {
      const TetRecord& r = m_tets[t];
      const auto p0 = pos(r.v[0]);
      double e[3][3], d[3];
      for (int k = 0; k < 3; ++k) {
        const auto p = pos(r.v[k + 1]);
        for (int a = 0; a < 3; ++a) e[k][a] = p[size_t(a)] - p0[size_t(a)];
        d[k] = value(r.v[k + 1]) - value(r.v[0]);
      }
      auto det3 = [](const double m[3][3]) {
        return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
               m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
      };
      const double D = det3(e);
      Vec3 g;
      if (D != 0)
        for (int a = 0; a < 3; ++a) {
          double m[3][3];
          for (int k = 0; k < 3; ++k)
            for (int b = 0; b < 3; ++b) m[k][b] = b == a ? d[k] : e[k][b];
          g[a] = float(det3(m) / D);
        }
      cell[t] = g;
    });
    m_grad.g = std::move(cell);
  } else {
    // Per point: minimize sum (f_b - f_a - g . (x_b - x_a))^2 over the edges
    // of its tets (each edge once per tet holding it): 3x3 normal equations.
    std::vector<std::array<double, 9>> A(np, std::array<double, 9>{});
    std::vector<std::array<double, 3>> B(np, std::array<double, 3>{});
    static const int edge[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    for (size_t t = 0; t < nt; ++t) {
      const TetRecord& r = m_tets[t];
      for (const auto& e : edge) {
        const int32_t a = r.v[e[0]], b = r.v[e[1]];
        const auto pa = pos(a), pb = pos(b);
        const double d[3] = {pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]}, df = value(b) - value(a);
        for (int32_t v : {a, b})
          for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) A[size_t(v)][size_t(3 * i + j)] += d[i] * d[j];
            B[size_t(v)][size_t(i)] += d[i] * df;
          }
      }
    }
    m_grad.g.assign(np, Vec3());
    parallel_blocks(np, 0, [&](size_t v) {
      const auto& m = A[v];
      const double c00 = m[4] * m[8] - m[5] * m[7], c01 = m[5] * m[6] - m[3] * m[8], c02 = m[3] * m[7] - m[4] * m[6];
      const double det = m[0] * c00 + m[1] * c01 + m[2] * c02;
      if (!(std::fabs(det) > 0)) return;
      const double inv[9] = {c00 / det, (m[2] * m[7] - m[1] * m[8]) / det, (m[1] * m[5] - m[2] * m[4]) / det,
                             c01 / det, (m[0] * m[8] - m[2] * m[6]) / det, (m[2] * m[3] - m[0] * m[5]) / det,
                             c02 / det, (m[1] * m[6] - m[0] * m[7]) / det, (m[0] * m[4] - m[1] * m[3]) / det};
      Vec3 g;
      for (int i = 0; i < 3; ++i)
        g[i] = float(inv[3 * i] * B[v][0] + inv[3 * i + 1] * B[v][1] + inv[3 * i + 2] * B[v][2]);
      m_grad.g[v] = g;
    });
  }
  m_grad.field = fd.name;
  m_grad.vertex = vertex;
  return m_grad.g;
}

const std::vector<float>& MeshRenderer::vicinity(const std::string& name, int radius) const {
  const FieldData& fd = field(name);
  if (fd.per_cell) fail("shading", "vicinity shading needs a point field (a cell field has no per-point value)");
  if (m_vicinity.field == fd.name && m_vicinity.radius == radius) return m_vicinity.v;
  const size_t np = m_positions.size();
  // A tet of each point: the walk to its samples starts there.
  std::vector<int32_t> home(np, -1);
  for (size_t t = 0; t < m_tets.size(); ++t)
    for (int32_t v : m_tets[t].v) home[size_t(v)] = int32_t(t);
  const MeshLocator loc{m_tets.data(), fd.points.data()};
  const float h = m_l_mean, tie = 1e-6f * (fd.hi - fd.lo);
  std::vector<float> out(np, 1.0f);
  parallel_blocks(np, 0, [&](size_t i) {
    if (home[i] < 0) return;  // a point of no tet: nothing occludes it
    const Vec3 p = m_positions[i];
    const float v = fd.points[i].f;
    int open = 0;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (!dx && !dy && !dz) continue;
          const Vec3 d = Vec3(float(dx), float(dy), float(dz)) * h;
          int32_t t = home[i];
          bool hit = false;
          for (int m = 1; m <= radius && !hit; ++m) {
            float f;
            if (!loc.value(p + d * float(m), t, f)) break;  // left the mesh (as the grid's edge)
            hit = f > v + tie;
          }
          open += hit ? 0 : 1;
        }
    out[i] = float(open) / 26.0f;
  });
  m_vicinity = {fd.name, radius, std::move(out)};
  return m_vicinity.v;
}

bool MeshRenderer::value_at(const std::string& name, Vec3 p, float& f) const {
  const FieldData& fd = field(name);
  if (fd.per_cell) fail(m_mesh->source(), "value_at reads a point field");
  int32_t t = 0;
  return MeshLocator{m_tets.data(), fd.points.data()}.value(p, t, f);
}

}  // namespace optivol
