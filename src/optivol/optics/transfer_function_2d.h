// Two-dimensional transfer functions (survey §3.1; Levoy 1988, Kindlmann &
// Durkin 1998, Kniss et al. 2002): optical properties indexed by the value
// v and the gradient magnitude g = |grad f| (world units), so that the
// boundaries between materials, where g peaks, can be picked apart from
// their interiors of the same value. A TF is a list of primitives in the
// (v, g) plane, each with its colour c and extinction tau (per world unit);
// where they overlap their particles mix: tau = sum tau_i w_i,
// C = sum tau_i w_i c_i, w_i the primitive's weight at (v, g):
//  - rectangle [v0, v1] x [g0, g1]: w = 1 inside;
//  - triangle (three (v, g) vertices): w = 1 inside;
//  - gaussian, centre (cv, cg) and widths (sv, sg): w = exp(-q/2),
//    q = ((v - cv)/sv)^2 + ((g - cg)/sg)^2, cut to 0 beyond q = 9 (3 sigma) so
//    that its support in v is bounded and empty space can be skipped.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "optivol/core/vec.h"
#include "optivol/optics/optical.h"
#include "optivol/optics/transfer_function.h"

namespace optivol {

enum class Tf2dShape : uint8_t { Rectangle, Triangle, Gaussian };

struct Tf2dPrimitive {
  Tf2dShape shape = Tf2dShape::Rectangle;
  // rectangle: a = (v0, g0), b = (v1, g1); gaussian: a = centre, b = sigma;
  // triangle: a, b, c the vertices.
  float a[2] = {0, 0}, b[2] = {0, 0}, c[2] = {0, 0};
  Rgb color;
  float tau = 0;
  float v_lo = 0, v_hi = 0;  // support in v
  bool operator==(const Tf2dPrimitive&) const = default;

  OPTIVOL_HD OPTIVOL_INLINE float weight(float v, float g) const {
    if (!(v >= v_lo && v <= v_hi)) return 0.0f;
    switch (shape) {
      case Tf2dShape::Rectangle: return g >= a[1] && g <= b[1] ? 1.0f : 0.0f;
      case Tf2dShape::Triangle: {
        auto edge = [&](const float* p, const float* q) {
          return (q[0] - p[0]) * (g - p[1]) - (q[1] - p[1]) * (v - p[0]);
        };
        const float e0 = edge(a, b), e1 = edge(b, c), e2 = edge(c, a);
        return (e0 >= 0 && e1 >= 0 && e2 >= 0) || (e0 <= 0 && e1 <= 0 && e2 <= 0) ? 1.0f : 0.0f;
      }
      case Tf2dShape::Gaussian: {
        const float dv = (v - a[0]) / b[0], dg = (g - a[1]) / b[1], q = dv * dv + dg * dg;
        return q <= 9.0f ? std::exp(-0.5f * q) : 0.0f;
      }
    }
    return 0.0f;
  }
};

// A separable 2D TF, VTK's and 3D Slicer's scalar opacity times gradient
// opacity: the opacity per unit distance u is alpha(v, g) = a(v) b(g), the
// colour c(v), so tau = -ln(1 - alpha) / u (alpha below 1) and C = tau c.
// a and c are one piecewise-linear function of v (a in its tau channel, c
// in its colour: their breakpoints merged, so both are exact), b one of g
// (in its tau channel); both clamped outside their points, as VTK's.
struct Tf2dSeparable {
  TransferFunctionView value;     // c(v) in the colour, a(v) in tau
  TransferFunctionView gradient;  // b(g) in tau
  float inv_unit = 1;             // 1 / u

  OPTIVOL_HD OPTIVOL_INLINE float channel(const TransferFunctionView& f, float x) const {
    const TfPiece& p = f.piece[f.piece_index(x)];
    return p.tau0 + (x - p.x0) * p.dtau;
  }
  OPTIVOL_HD OPTIVOL_INLINE Optical operator()(float v, float g) const {
    float alpha = channel(value, v) * channel(gradient, g);
    alpha = alpha < 0.0f ? 0.0f : (alpha > 0.999999f ? 0.999999f : alpha);
    Optical o;
    o.tau = -std::log1p(-alpha) * inv_unit;
    o.C = value.color(v) * o.tau;
    return o;
  }
};

struct TransferFunction2DView {
  const Tf2dPrimitive* prim = nullptr;
  int32_t n = 0;
  bool separable = false;  // sep replaces the primitives
  Tf2dSeparable sep;
  // True when tau = 0 for every value in [lo, hi] and every gradient (as
  // TransferFunction2D::is_zero): the separable kind where a(v) vanishes,
  // else where no primitive with tau > 0 reaches the range.
  OPTIVOL_HD bool zero_over(float lo, float hi) const {
    if (separable) {
      float tl, th, ch;
      sep.value.bounds(lo, hi, tl, th, ch);
      return th == 0.0f;
    }
    for (int32_t i = 0; i < n; ++i)
      if (prim[i].tau > 0 && prim[i].v_hi >= lo && prim[i].v_lo <= hi) return false;
    return true;
  }
  OPTIVOL_HD OPTIVOL_INLINE Optical operator()(float v, float g) const {
    if (separable) return sep(v, g);
    Optical o;
    for (int32_t i = 0; i < n; ++i) {
      const float w = prim[i].weight(v, g);
      if (w == 0.0f) continue;
      const float t = prim[i].tau * w;
      o.tau += t;
      o.C += prim[i].color * t;
    }
    return o;
  }
};

class TransferFunction2D {
 public:
  TransferFunction2D() = default;
  // Checks every primitive (finite, tau >= 0, colour >= 0, positive widths,
  // ordered rectangle bounds, a non-degenerate triangle); throws naming `source`.
  TransferFunction2D(std::vector<Tf2dPrimitive> prims, const std::string& source);
  // The separable kind (Tf2dSeparable): `value`'s points carry c(v) and the
  // opacity a(v) per unit distance `unit` in tau's place, `gradient`'s the
  // factor b(g) in tau's place; opacities in [0, 1]. Throws naming `source`.
  TransferFunction2D(std::shared_ptr<const TransferFunction> value, std::shared_ptr<const TransferFunction> gradient,
                     float unit, const std::string& source);
  TransferFunction2DView view() const;
  const std::vector<Tf2dPrimitive>& primitives() const { return m_prims; }
  bool separable() const { return m_value != nullptr; }
  // True when tau = C = 0 for every v in [lo, hi] and every g.
  bool is_zero(float lo, float hi) const;
  Optical operator()(float v, float g) const { return view()(v, g); }
  // Every number the TF depends on, as bytes (the caches' keys).
  std::string content_key() const;

 private:
  std::vector<Tf2dPrimitive> m_prims;
  std::shared_ptr<const TransferFunction> m_value, m_gradient;
  float m_unit = 1;
};

// Reads {"primitives": [{"shape": "rectangle", "value": [v0, v1], "gradient":
// [g0, g1], "color": [r, g, b], "tau": t}, {"shape": "triangle", "vertices":
// [[v, g], [v, g], [v, g]], ...}, {"shape": "gaussian", "center": [v, g],
// "sigma": [sv, sg], ...}]}; `source` names the file in errors.
TransferFunction2D parse_transfer_function_2d(const std::string& json_text, const std::string& source);
TransferFunction2D load_transfer_function_2d(const std::string& path);
// Lum & Ma's lighting transfer function (light/shade.h): the same shapes in
// the plane of (f_low, f_high), the smaller and larger of the two values
// sampled along the gradient at +-distance, each with "diffuse" and
// "specular" weights instead of colour and tau; {"distance": d,
// "primitives": [...]}. Stored as unit-tau primitives of colour
// (diffuse, specular, 0).
TransferFunction2D parse_lighting_transfer_function(const std::string& text, const std::string& source,
                                                    float& distance);

}  // namespace optivol
