#include "optivol/optics/transfer_function.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "optivol/error.h"
#include "optivol/optics/color_space.h"
#include "optivol/optics/transfer_function_2d.h"
#include "optivol/util/mapped_file.h"
#include "optivol/util/params.h"

namespace optivol {

namespace {
// Bins grow (up to 2^16) until no bin holds more than two breakpoints, so the
// scan in piece_index is short; a step (two equal breakpoints) counts as two.
constexpr int kMinBins = 1024, kMaxBins = 65536;

TfPiece constant_piece(const TfPoint& p) { return {p.value, p.tau, 0, p.r, 0, p.g, 0, p.b, 0}; }

TfPiece linear_piece(const TfPoint& p, const TfPoint& q) {
  const double dx = double(q.value) - double(p.value);
  auto slope = [&](float yp, float yq) { return float((double(yq) - double(yp)) / dx); };
  return {p.value, p.tau, slope(p.tau, q.tau), p.r, slope(p.r, q.r), p.g, slope(p.g, q.g), p.b, slope(p.b, q.b)};
}
}  // namespace

TransferFunction TransferFunction::on_stored_axis(double slope, double intercept) const {
  if (!(slope > 0)) fail("tf", "a TF folds onto a rescaled volume's stored axis only for a positive slope");
  auto map = [&](const TransferFunction& t) {
    std::vector<TfPoint> pts = t.m_points;
    for (TfPoint& p : pts) p.value = float((double(p.value) - intercept) / slope);
    return TransferFunction(std::move(pts), t.m_premultiplied);
  };
  TransferFunction out = map(*this);
  if (m_emission) out.m_emission = std::make_shared<const TransferFunction>(map(*m_emission));
  if (m_extinction) out.m_extinction = std::make_shared<const TransferFunction>(map(*m_extinction));
  out.m_unit = m_unit;
  return out;
}

TransferFunction TransferFunction::channel(int c) const {
  if (!m_extinction || m_extinction->points().size() != m_points.size())
    fail("tf", "a TF channel needs per-channel tau on the TF's own points");
  std::vector<TfPoint> pts = m_points;
  const std::vector<TfPoint>& taus = m_extinction->points();
  for (size_t i = 0; i < pts.size(); ++i) {
    if (taus[i].value != pts[i].value) fail("tf", "a TF channel needs per-channel tau on the TF's own points");
    const float col[3] = {pts[i].r, pts[i].g, pts[i].b}, tau[3] = {taus[i].r, taus[i].g, taus[i].b};
    pts[i].r = c == 0 ? col[0] : 0.0f;
    pts[i].g = c == 1 ? col[1] : 0.0f;
    pts[i].b = c == 2 ? col[2] : 0.0f;
    pts[i].tau = tau[c];
  }
  return TransferFunction(std::move(pts), m_premultiplied);
}

TransferFunction::TransferFunction(std::vector<TfPoint> points, bool premultiplied, const std::string& source)
    : m_points(std::move(points)), m_premultiplied(premultiplied) {
  if (m_points.empty()) fail(source, "a transfer function needs at least one point");
  for (size_t i = 0; i < m_points.size(); ++i) {
    const TfPoint& p = m_points[i];
    for (float f : {p.value, p.r, p.g, p.b, p.tau})
      if (!std::isfinite(f)) fail(source, "point " + std::to_string(i) + " has a non-finite entry");
    if (p.tau < 0) fail(source, "point " + std::to_string(i) + ": tau must be >= 0 (it is an extinction coefficient)");
    if (p.r < 0 || p.g < 0 || p.b < 0) fail(source, "point " + std::to_string(i) + ": colour must be >= 0");
    if (i > 0 && p.value < m_points[i - 1].value)
      fail(source, "points must be sorted by value (point " + std::to_string(i) + ")");
  }
  const size_t n = m_points.size();
  m_x.resize(n);
  for (size_t i = 0; i < n; ++i) m_x[i] = m_points[i].value;
  m_pieces.resize(n + 1);
  m_pieces[0] = constant_piece(m_points[0]);
  m_pieces[n] = constant_piece(m_points[n - 1]);
  for (size_t k = 1; k < n; ++k)
    m_pieces[k] = m_x[k] > m_x[k - 1] ? linear_piece(m_points[k - 1], m_points[k]) : constant_piece(m_points[k]);
  // m_nonzero_before[j]: breakpoints among 0..j-1 with tau != 0 (or, when
  // premultiplied, a colour != 0) -- both sides of a step are points of their
  // own, so each is counted (is_zero).
  m_nonzero_before.assign(n + 1, 0);
  for (size_t i = 0; i < n; ++i) {
    const TfPoint& p = m_points[i];
    const bool nz = p.tau != 0 || (m_premultiplied && (p.r != 0 || p.g != 0 || p.b != 0));
    m_nonzero_before[i + 1] = m_nonzero_before[i] + (nz ? 1 : 0);
  }
  if (m_pieces.size() <= size_t(TransferFunctionView::kLanePieces)) {
    constexpr int32_t L = TransferFunctionView::kLanePieces, fields = sizeof(TfPiece) / sizeof(float);
    static_assert(fields == 9);
    m_piece_lanes.resize(size_t(fields * L));
    for (int32_t k = 0; k < L; ++k) {
      const TfPiece& q = m_pieces[std::min(size_t(k), n)];
      const float f[fields] = {q.x0, q.tau0, q.dtau, q.r0, q.dr, q.g0, q.dg, q.b0, q.db};
      for (int32_t i = 0; i < fields; ++i) m_piece_lanes[size_t(i * L + k)] = f[i];
    }
  }
  m_x0 = m_x[0];
  const float range = m_x[n - 1] - m_x[0];
  m_x.push_back(INFINITY);  // sentinel x[n] for the branch-free scan
  for (int bins = kMinBins;; bins *= 2) {
    m_inv_w = range > 0 ? float(bins) / range : 0.0f;
    m_bins.assign(range > 0 ? bins : 1, 0);
    // bin[b] = number of breakpoints whose bin is below b. bin_of is monotone,
    // so every such breakpoint is < any v in bin b: the stored piece never lies
    // beyond v, and the scan in piece_index finds the exact piece.
    const TransferFunctionView v = view();
    std::vector<int32_t> per_bin(m_bins.size(), 0);
    for (size_t i = 0; i < n; ++i) ++per_bin[v.bin_of(m_x[i])];
    int32_t acc = 0;
    m_scan = 1;
    for (size_t b = 0; b < m_bins.size(); ++b) {
      m_bins[b] = acc;
      acc += per_bin[b];
      m_scan = std::max(m_scan, per_bin[b]);
    }
    if (m_scan <= 2 || bins >= kMaxBins || range <= 0) break;
  }
}

TransferFunctionView TransferFunction::view() const {
  TransferFunctionView v;
  v.x = m_x.data();
  v.piece = m_pieces.data();
  v.bin = m_bins.data();
  v.piece_lanes = m_piece_lanes.empty() ? nullptr : m_piece_lanes.data();
  v.n = int32_t(m_x.size()) - 1;  // without the sentinel
  v.scan = m_scan;
  v.nbins = int32_t(m_bins.size());
  v.x0 = m_x0;
  v.inv_w = m_inv_w;
  v.premultiplied = m_premultiplied;
  return v;
}

bool TransferFunction::is_zero(float lo, float hi) const {
  auto zero = [](const Optical& o) { return o.tau == 0 && o.C.x == 0 && o.C.y == 0 && o.C.z == 0; };
  const TransferFunctionView v = view();
  if (!zero(v(lo)) || !zero(v(hi))) return false;
  if (!(hi > lo)) return true;
  // The breakpoints strictly inside (lo, hi) are a..b-1: piece_index counts
  // those <= its argument (the bin table: O(1)), and those equal to hi are
  // stepped back over (at most the two sides of a step). The prefix count of
  // non-zero breakpoints answers for all of them at once.
  const int32_t a = v.piece_index(lo);
  int32_t b = v.piece_index(hi);
  while (b > a && m_x[size_t(b - 1)] >= hi) --b;
  return b <= a || m_nonzero_before[size_t(b)] == m_nonzero_before[size_t(a)];
}

// tau's extreme over [lo, hi] by `pick` (fmin or fmax): tau is piecewise
// linear, so it lies at an end or a breakpoint inside.
template <class Pick>
float TransferFunction::tau_over(float lo, float hi, Pick pick) const {
  const TransferFunctionView v = view();
  float m = pick(v(lo).tau, v(hi).tau);
  for (const TfPoint& p : m_points)
    if (p.value > lo && p.value < hi) m = pick(m, p.tau);
  return m;
}

float TransferFunction::min_tau(float lo, float hi) const {
  return tau_over(lo, hi, [](float a, float b) { return std::fmin(a, b); });
}

float TransferFunction::max_tau(float lo, float hi) const {
  return tau_over(lo, hi, [](float a, float b) { return std::fmax(a, b); });
}

namespace {
using nlohmann::json;

float number(const json& j, const std::string& source, const std::string& key) {
  if (!j.is_number()) fail(source, "'" + key + "' must be a number");
  return j.get<float>();
}

TransferFunction parse_native(const json& j, const std::string& source) {
  bool premul = false;
  // Keys, types and choices against the declared parameters ('optivol help tf').
  validate_params(j, tf_params(), [&](const std::string&) { return source; });
  if (j.contains("color")) {
    const json& c = j["color"];
    if (!c.is_string() || (c != "particle" && c != "premultiplied"))
      fail(source, "'color' must be \"particle\" or \"premultiplied\"");
    premul = c == "premultiplied";
  }
  const json& pts = j["points"];
  if (!pts.is_array() || pts.empty())
    fail(source,
         "'points' must be a non-empty array of [value, r, g, b, tau] or [value, r, g, b, tau_r, tau_g, tau_b]");
  // Grey [v, r, g, b, tau] or per-channel [v, r, g, b, tau_r, tau_g, tau_b],
  // the same form for every point.
  const size_t width = pts[0].is_array() ? pts[0].size() : 0;
  if (width != 5 && width != 7)
    fail(source, "'points[0]' must be [value, r, g, b, tau] or [value, r, g, b, tau_r, tau_g, tau_b]");
  if (width == 7 && premul)
    fail(source, "per-channel tau needs the particle colour: a premultiplied C = tau c has no single tau to divide by");
  std::vector<TfPoint> points, taus;
  for (size_t i = 0; i < pts.size(); ++i) {
    const std::string key = "points[" + std::to_string(i) + "]";
    if (!pts[i].is_array() || pts[i].size() != width)
      fail(source, "'" + key + "' must have " + std::to_string(width) + " numbers like points[0] (" +
                       (width == 5 ? "[value, r, g, b, tau]" : "[value, r, g, b, tau_r, tau_g, tau_b]") + ")");
    TfPoint p{};
    p.value = number(pts[i][0], source, key + "[0]");
    p.r = number(pts[i][1], source, key + "[1]");
    p.g = number(pts[i][2], source, key + "[2]");
    p.b = number(pts[i][3], source, key + "[3]");
    p.tau = number(pts[i][4], source, key + "[4]");
    if (width == 7) {
      TfPoint t{p.value, p.tau, number(pts[i][5], source, key + "[5]"), number(pts[i][6], source, key + "[6]"), 0};
      for (float c : {t.r, t.g, t.b})
        if (!(c >= 0) || !std::isfinite(c)) fail(source, "'" + key + "': tau must be finite and >= 0");
      // The grey tau is the largest channel's: the piecewise-linear
      // interpolation of the maxima bounds the maximum of the interpolations,
      // so the grey TF's max_tau stays a majorant and is_zero stays exact.
      p.tau = std::fmax(t.r, std::fmax(t.g, t.b));
      taus.push_back(t);
    }
    points.push_back(p);
  }
  TransferFunction tf(std::move(points), premul, source);
  if (width == 7)
    tf.set_extinction(std::make_shared<TransferFunction>(std::move(taus), false, source + " (per-channel tau)"));
  if (j.contains("emission")) {
    const json& e = j["emission"];
    if (!e.is_array() || e.empty()) fail(source, "'emission' must be a non-empty array of [value, r, g, b]");
    std::vector<TfPoint> ep;
    for (size_t i = 0; i < e.size(); ++i) {
      const std::string key = "emission[" + std::to_string(i) + "]";
      if (!e[i].is_array() || e[i].size() != 4) fail(source, "'" + key + "' must be [value, r, g, b]");
      TfPoint p{};
      p.value = number(e[i][0], source, key + "[0]");
      p.r = number(e[i][1], source, key + "[1]");
      p.g = number(e[i][2], source, key + "[2]");
      p.b = number(e[i][3], source, key + "[3]");
      ep.push_back(p);
    }
    tf.set_emission(std::make_shared<TransferFunction>(std::move(ep), false, source + " (emission)"));
  }
  return tf;
}

// ParaView colormap JSON (a map, or an array of them picked by "Name"):
// "RGBPoints" [x, r, g, b, ...] interpolated in its "ColorSpace" (RGB, HSV,
// Lab/CIELAB, Diverging: optics/color_space.h; absent: RGB), opacity
// "Points" [x, a, midpoint, sharpness, ...] or, for colour-only presets,
// the caller's (value, opacity) points. Colour and opacity are piecewise
// linear on their own breakpoints (the other colour spaces are resampled
// into kSpaceSteps RGB pieces per interval); we take the union of
// breakpoints, so colour and tau = -ln(1 - a)/u are exact at each.
constexpr int kSpaceSteps = 8;
constexpr double kSpaceTolerance = 2e-4;

TransferFunction parse_paraview(const json& j, const std::string& source, const TfLoadOptions& lo) {
  const float unit_distance = lo.unit_distance;
  const json& rgb = j["RGBPoints"];
  if (!rgb.is_array() || rgb.empty() || rgb.size() % 4 != 0)
    fail(source, "'RGBPoints' must be a flat array of x, r, g, b quadruples");
  const std::string name = j.contains("Name") && j["Name"].is_string() ? j["Name"].get<std::string>() : "";
  const std::string where = name.empty() ? source : source + " (preset '" + name + "')";
  const bool external = !lo.opacity.empty();
  if (!j.contains("Points") && !external)
    fail(where,
         "is a colour-only preset (no opacity 'Points'): give its opacity as (value, opacity) points "
         "(scene key tf_opacity, --tf-opacity v:a,v:a)");
  const ColorSpace space = j.contains("ColorSpace") && j["ColorSpace"].is_string()
                               ? parse_color_space(j["ColorSpace"].get<std::string>(), where)
                               : ColorSpace::RGB;
  struct P2 {
    float x, y[3];
  };
  std::vector<P2> col, alpha;
  for (size_t i = 0; i < rgb.size(); i += 4) {
    const P2 p{number(rgb[i], source, "RGBPoints"),
               {number(rgb[i + 1], source, "RGBPoints"), number(rgb[i + 2], source, "RGBPoints"),
                number(rgb[i + 3], source, "RGBPoints")}};
    // A point at the value of the one before replaces it, as ParaView's
    // vtkColorTransferFunction::AddRGBPoint does (two presets of vtk.js's
    // list repeat a value).
    if (!col.empty() && col.back().x == p.x)
      col.back() = p;
    else
      col.push_back(p);
  }
  if (external) {
    for (const auto& p : lo.opacity) {
      if (!(p[1] >= 0 && p[1] <= 1)) fail("tf_opacity", "opacities must lie in [0, 1]");
      alpha.push_back({p[0], {p[1], 0, 0}});
    }
  } else {
    const json& op = j["Points"];
    if (!op.is_array() || op.empty() || op.size() % 4 != 0)
      fail(where, "'Points' must be a flat array of x, opacity, midpoint, sharpness quadruples");
    for (size_t i = 0; i < op.size(); i += 4) {
      const float mid = number(op[i + 2], source, "Points"), sharp = number(op[i + 3], source, "Points");
      if (std::fabs(mid - 0.5f) > 1e-6f || std::fabs(sharp) > 1e-6f)
        fail(where, "opacity point " + std::to_string(i / 4) +
                        " has midpoint/sharpness other than 0.5/0; only piecewise-linear opacity is supported");
      const float a = number(op[i + 1], source, "Points");
      if (a < 0 || a > 1) fail(where, "opacity point " + std::to_string(i / 4) + " is outside [0, 1]");
      alpha.push_back({number(op[i], source, "Points"), {a, 0, 0}});
    }
  }
  for (const auto* f : {&col, &alpha})
    for (size_t k = 1; k < f->size(); ++k)
      if ((*f)[k].x < (*f)[k - 1].x) fail(where, "ParaView points must be sorted by value");
  // Rescaled to the data's range (ParaView's "rescale to data range"): the
  // preset's own points mapped linearly onto [lo, hi]; the caller's opacity
  // is in the data's values already.
  if (lo.rescale) {
    if (!(lo.range_lo < lo.range_hi)) fail(where, "cannot rescale to an empty data range");
    auto rescale = [&](std::vector<P2>& f) {
      const float a = f.front().x, b = f.back().x;
      for (P2& p : f)
        p.x = b > a ? float(lo.range_lo + (double(p.x) - a) / (double(b) - a) * (lo.range_hi - lo.range_lo))
                    : lo.range_lo;
    };
    rescale(col);
    if (!external) rescale(alpha);
  }
  // The colour in its space, resampled into RGB pieces: each interval cut
  // into kSpaceSteps pieces, each piece halved while its midpoint's colour
  // is more than kSpaceTolerance from the chord (at most 2^8 times).
  if (space != ColorSpace::RGB) {
    std::vector<P2> fine;
    for (size_t k = 0; k + 1 < col.size(); ++k) {
      const P2 &a = col[k], &b = col[k + 1];
      const Rgb64 ca{a.y[0], a.y[1], a.y[2]}, cb{b.y[0], b.y[1], b.y[2]};
      auto emit = [&](double s, const Rgb64& c) {
        fine.push_back({float(a.x + s * (double(b.x) - a.x)), {float(c.r), float(c.g), float(c.b)}});
      };
      auto split = [&](auto&& self, double s0, Rgb64 c0, double s1, Rgb64 c1, int depth) -> void {
        const double sm = 0.5 * (s0 + s1);
        const Rgb64 cm = interpolate_color(space, ca, cb, sm);
        const double e = std::max({std::fabs(cm.r - 0.5 * (c0.r + c1.r)), std::fabs(cm.g - 0.5 * (c0.g + c1.g)),
                                   std::fabs(cm.b - 0.5 * (c0.b + c1.b))});
        if (depth < 8 && e > kSpaceTolerance) {
          self(self, s0, c0, sm, cm, depth + 1);
          self(self, sm, cm, s1, c1, depth + 1);
        } else {
          emit(s0, c0);
        }
      };
      if (!(b.x > a.x)) {
        fine.push_back(a);
        continue;
      }
      Rgb64 c0 = ca;
      for (int i = 0; i < kSpaceSteps; ++i) {
        const double s0 = double(i) / kSpaceSteps, s1 = double(i + 1) / kSpaceSteps;
        const Rgb64 c1 = interpolate_color(space, ca, cb, s1);
        split(split, s0, c0, s1, c1, 0);
        c0 = c1;
      }
    }
    fine.push_back(col.back());
    col = std::move(fine);
  }
  // Opacity is linear between its points, tau = -ln(1 - a)/u is not: each
  // interval is halved while the opacity of tau's chord at its midpoint is
  // more than kSpaceTolerance from the linear opacity (at most 2^10 times),
  // so the TF's piecewise-linear tau gives ParaView's opacity.
  {
    std::vector<P2> fine;
    auto tau_of = [](double a) { return -std::log1p(-std::min(a, 0.999999)); };
    auto split = [&](auto&& self, double x0, double a0, double x1, double a1, int depth) -> void {
      const double am = 0.5 * (a0 + a1), chord = 1 - std::exp(-0.5 * (tau_of(a0) + tau_of(a1)));
      if (depth < 10 && std::fabs(chord - am) > kSpaceTolerance && x1 > x0) {
        self(self, x0, a0, 0.5 * (x0 + x1), am, depth + 1);
        self(self, 0.5 * (x0 + x1), am, x1, a1, depth + 1);
      } else {
        fine.push_back({float(x0), {float(a0), 0, 0}});
      }
    };
    for (size_t k = 0; k + 1 < alpha.size(); ++k)
      split(split, alpha[k].x, alpha[k].y[0], alpha[k + 1].x, alpha[k + 1].y[0], 0);
    fine.push_back(alpha.back());
    alpha = std::move(fine);
  }
  // The piecewise-linear functions at sorted x (a walk, not a search).
  auto sampler = [](const std::vector<P2>& f) {
    return [&f, k = size_t(1)](float x, float out[3]) mutable {
      if (x <= f.front().x || f.size() == 1) {
        for (int ch = 0; ch < 3; ++ch) out[ch] = f.front().y[ch];
        return;
      }
      if (x >= f.back().x) {
        for (int ch = 0; ch < 3; ++ch) out[ch] = f.back().y[ch];
        return;
      }
      while (k + 1 < f.size() && x > f[k].x) ++k;
      const float w = (x - f[k - 1].x) / (f[k].x - f[k - 1].x);
      for (int ch = 0; ch < 3; ++ch) out[ch] = f[k - 1].y[ch] + w * (f[k].y[ch] - f[k - 1].y[ch]);
    };
  };
  std::vector<float> xs;
  for (const auto& p : col) xs.push_back(p.x);
  for (const auto& p : alpha) xs.push_back(p.x);
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  std::vector<TfPoint> points;
  auto colour_at = sampler(col), alpha_at = sampler(alpha);
  for (float x : xs) {
    float c[3], al[3];
    colour_at(x, c);
    alpha_at(x, al);
    const float a = std::min(al[0], 0.999999f);
    points.push_back({x, c[0], c[1], c[2], float(-std::log1p(-double(a)) / unit_distance)});
  }
  return TransferFunction(std::move(points), false, where);
}

// The map of a ParaView file: the one named `preset`, or the only one.
const json& pick_preset(const json& j, const std::string& source, const std::string& preset) {
  if (!j.is_array()) {
    if (!preset.empty() && !(j.contains("Name") && j["Name"] == preset))
      fail(source, "holds one colour map, not one named '" + preset + "'");
    return j;
  }
  std::vector<std::string> names;
  const json* found = nullptr;
  for (const json& m : j) {
    if (!m.is_object()) fail(source, "a ParaView colormap file must be an array of objects");
    const std::string n = m.contains("Name") && m["Name"].is_string() ? m["Name"].get<std::string>() : "";
    if (m.contains("RGBPoints")) names.push_back(n);
    // A name may be repeated (vtk.js lists "Blues" as an indexed and as a
    // continuous map): the first with RGBPoints.
    if (!preset.empty() && n == preset && (!found || (!found->contains("RGBPoints") && m.contains("RGBPoints"))))
      found = &m;
  }
  if (found) {
    if (!found->contains("RGBPoints"))
      fail(source, "preset '" + preset + "' has no RGBPoints (indexed or annotated maps are not transfer functions)");
    return *found;
  }
  if (preset.empty() && j.size() == 1) return j[0];
  std::string list;
  for (size_t i = 0; i < names.size() && i < 12; ++i) list += (i ? ", '" : "'") + names[i] + "'";
  if (names.size() > 12) list += ", ... (" + std::to_string(names.size()) + " in all)";
  if (preset.empty())
    fail(source, "holds " + std::to_string(j.size()) +
                     " colour maps; choose one by name (scene key tf_preset, "
                     "--tf-preset NAME): " +
                     list);
  fail(source, "has no colour map named '" + preset + "'; it holds " + list);
}
}  // namespace

TransferFunction parse_transfer_function(const std::string& text, const std::string& source, float unit_distance) {
  TfLoadOptions o;
  o.unit_distance = unit_distance;
  return parse_transfer_function(text, source, o);
}

TransferFunction parse_transfer_function(const std::string& text, const std::string& source, const TfLoadOptions& o) {
  json j = parse_json(text, source);
  const float unit_distance = o.unit_distance;
  if (!(unit_distance > 0) || !std::isfinite(unit_distance)) fail(source, "unit distance must be positive");
  if (j.is_array() || (!o.preset.empty() && j.contains("RGBPoints"))) j = pick_preset(j, source, o.preset);
  if (!j.is_object()) fail(source, "a transfer function must be a JSON object");
  if (!j.contains("RGBPoints") && !j.contains("points"))
    fail(source, "not a transfer function: expected 'points' (optivol) or 'RGBPoints' (ParaView)");
  if (!j.contains("RGBPoints") && (!o.preset.empty() || !o.opacity.empty() || o.rescale))
    fail(source, "tf_preset, tf_opacity and tf_rescale apply to ParaView colour maps (RGBPoints)");
  TransferFunction tf = j.contains("RGBPoints") ? parse_paraview(j, source, o) : parse_native(j, source);
  tf.set_unit_distance(unit_distance);
  return tf;
}

TransferFunction load_transfer_function(const std::string& path, float unit_distance) {
  return parse_transfer_function(read_text_file(path), path, unit_distance);
}

TransferFunction load_transfer_function(const std::string& path, const TfLoadOptions& o) {
  return parse_transfer_function(read_text_file(path), path, o);
}

namespace {
// A piecewise-linear function through points (x[i], y[i][c]) (x
// non-decreasing), clamped outside, at x from the left (right = false) or
// the right. A point at the x of the one before replaces it, as VTK's
// vtkPiecewiseFunction::AddPoint and vtkColorTransferFunction::AddRGBPoint
// do (so a Slicer function has no steps).
struct Polyline {
  std::vector<double> x;
  std::vector<std::vector<double>> y;
  void add(double xi, std::vector<double> yi) {
    if (!x.empty() && x.back() == xi) {
      y.back() = std::move(yi);
      return;
    }
    x.push_back(xi);
    y.push_back(std::move(yi));
  }
  std::vector<double> at(double t, bool right) const {
    const size_t n = x.size();
    if (t < x[0] || (t == x[0] && !right)) return y[0];
    if (t > x[n - 1] || (t == x[n - 1] && right)) return y[n - 1];
    // The segment [x[i], x[i+1]] holding t (from the side asked).
    size_t i = 0;
    while (i + 1 < n && (right ? x[i + 1] <= t : x[i + 1] < t)) ++i;
    if (i + 1 >= n) return y[n - 1];
    const double w = x[i + 1] > x[i] ? (t - x[i]) / (x[i + 1] - x[i]) : 1.0;
    std::vector<double> r(y[i].size());
    for (size_t c = 0; c < r.size(); ++c) r[c] = y[i][c] + w * (y[i + 1][c] - y[i][c]);
    return r;
  }
};

// The TF points of the functions `fns` sampled at the union of their
// breakpoints (both sides of any step): exact, as each is linear between
// them. make(x, values of fns concatenated) gives a point.
template <class Make>
std::vector<TfPoint> merged_points(const std::vector<const Polyline*>& fns, Make&& make) {
  std::vector<double> xs;
  for (const Polyline* f : fns) xs.insert(xs.end(), f->x.begin(), f->x.end());
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  std::vector<TfPoint> pts;
  for (double t : xs)
    for (bool right : {false, true}) {
      std::vector<double> v;
      for (const Polyline* f : fns) {
        const auto y = f->at(t, right);
        v.insert(v.end(), y.begin(), y.end());
      }
      const TfPoint p = make(t, v);
      if (right && pts.back() == p) continue;  // no step here
      pts.push_back(p);
    }
  return pts;
}
}  // namespace

std::shared_ptr<const TransferFunction2D> separable_slicer_tf(const std::vector<double>& opacity,
                                                              const std::vector<double>& gradient,
                                                              const std::vector<double>& colour, float unit_distance,
                                                              const std::string& source) {
  for (const auto* f : {&opacity, &gradient})
    for (size_t i = 2; i < f->size(); i += 2)
      if ((*f)[i] < (*f)[i - 2]) fail(source, "the points of its functions must be sorted by value");
  for (size_t i = 4; i < colour.size(); i += 4)
    if (colour[i] < colour[i - 4]) fail(source, "the points of its functions must be sorted by value");
  Polyline a, b, c;
  for (size_t i = 0; i < opacity.size(); i += 2) a.add(opacity[i], {opacity[i + 1]});
  for (size_t i = 0; i < gradient.size(); i += 2) b.add(gradient[i], {gradient[i + 1]});
  for (size_t i = 0; i < colour.size(); i += 4) c.add(colour[i], {colour[i + 1], colour[i + 2], colour[i + 3]});
  auto clamp01 = [](double x) { return float(std::min(1.0, std::max(0.0, x))); };
  const std::vector<TfPoint> vp = merged_points({&c, &a}, [&](double t, const std::vector<double>& v) {
    return TfPoint{float(t), clamp01(v[0]), clamp01(v[1]), clamp01(v[2]), clamp01(v[3])};
  });
  const std::vector<TfPoint> gp = merged_points({&b}, [&](double t, const std::vector<double>& v) {
    return TfPoint{float(t), 0, 0, 0, clamp01(v[0])};
  });
  return std::make_shared<const TransferFunction2D>(
      std::make_shared<const TransferFunction>(vp, false, source + " (scalar opacity and colour)"),
      std::make_shared<const TransferFunction>(gp, false, source + " (gradient opacity)"), unit_distance, source);
}

SlicerPreset parse_slicer_preset(const std::string& text, const std::string& source, float unit_distance) {
  // vtkMRMLVolumePropertyStorageNode's .vp: interpolation type, shade,
  // diffuse, ambient, specular, specular power, then the scalar opacity, the
  // gradient opacity and the colour transfer function, each "N v v v ..."
  // with N the count of numbers after it.
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.find_first_not_of(" \t\r") != std::string::npos) lines.push_back(line);
  if (lines.size() < 9)
    fail(source, "a Slicer volume property (.vp) has 9 lines, this one " + std::to_string(lines.size()));
  auto numbers = [&](size_t l, const char* what) {
    std::istringstream ls(lines[l]);
    std::vector<double> v;
    for (double x; ls >> x;) {
      if (!std::isfinite(x)) fail(source, std::string(what) + ": not a finite number");
      v.push_back(x);
    }
    if (!ls.eof()) fail(source, std::string(what) + " (line " + std::to_string(l + 1) + ") is not a list of numbers");
    return v;
  };
  auto single = [&](size_t l, const char* what) {
    const auto v = numbers(l, what);
    if (v.size() != 1) fail(source, std::string(what) + " (line " + std::to_string(l + 1) + ") must be one number");
    return v[0];
  };
  auto function = [&](size_t l, const char* what, size_t stride) {
    auto v = numbers(l, what);
    if (v.empty() || v[0] != double(v.size() - 1) || (v.size() - 1) % stride != 0 || v.size() < 1 + stride)
      fail(source, std::string(what) + " (line " + std::to_string(l + 1) + ") must be a count and that many values, " +
                       std::to_string(stride) + " per point");
    v.erase(v.begin());
    return v;
  };
  SlicerPreset p;
  p.shade = single(1, "shade") != 0;
  p.diffuse = float(single(2, "diffuse"));
  p.ambient = float(single(3, "ambient"));
  p.specular = float(single(4, "specular"));
  p.specular_power = float(single(5, "specular power"));
  const auto opacity = function(6, "scalar opacity", 2);
  const auto gradient = function(7, "gradient opacity", 2);
  const auto colour = function(8, "colour transfer", 4);
  // The gradient opacity multiplies the scalar opacity; a constant one (every
  // preset Slicer and cornerstone ship) folds into it exactly, one that
  // varies makes the TF the separable 2D TF a(v) b(|grad f|) (optics/
  // transfer_function_2d.h).
  bool varies = false;
  for (size_t i = 3; i < gradient.size(); i += 2) varies = varies || gradient[i] != gradient[1];
  const double fold = varies ? 1.0 : gradient[1];
  if (varies) p.tf2d = separable_slicer_tf(opacity, gradient, colour, unit_distance, source);
  json pv = json::object();
  pv["Name"] = source;
  pv["RGBPoints"] = colour;
  json pts = json::array();
  for (size_t i = 0; i < opacity.size(); i += 2)
    for (double x : {opacity[i], std::min(1.0, std::max(0.0, opacity[i + 1] * fold)), 0.5, 0.0}) pts.push_back(x);
  pv["Points"] = pts;
  TfLoadOptions o;
  o.unit_distance = unit_distance;
  p.tf = parse_paraview(pv, source, o);
  p.tf.set_unit_distance(unit_distance);
  return p;
}

SlicerPreset load_slicer_preset(const std::string& path, float unit_distance) {
  return parse_slicer_preset(read_text_file(path), path, unit_distance);
}

const ComponentSpec& tf_params() {
  using P = ParamSpec;
  static const ComponentSpec spec = {
      "tf",
      "1D transfer function in physical units, piecewise linear in the value and clamped outside. "
      "Also accepted: ParaView colormap JSON (RGBPoints + Points), converted with tf_unit_distance.",
      {
          P{"points", ParamType::Array, "(required)",
            "[[value, r, g, b, tau], ...] sorted by value; tau is extinction per world unit"},
          P{"color",
            ParamType::Choice,
            "particle",
            "particle: (r,g,b) is c, source tau*c (eq. 2); premultiplied: (r,g,b) is C (eq. 3)",
            -1e300,
            1e300,
            {"particle", "premultiplied"}},
          P{"emission", ParamType::Array, "(none)",
            "scattering estimators (path, single): [[value, r, g, b], ...], the emitted radiance Le per "
            "unit optical depth (source tau Le, so it scales with density like the emission-absorption "
            "source), piecewise linear in the value; times emission_scale"},
          P{"name", ParamType::String, "", "free text"},
          P{"doc", ParamType::String, "", "free text"},
      }};
  return spec;
}

}  // namespace optivol
