// 1D transfer function in physical units (survey §2.1): piecewise linear in the
// scalar value and clamped outside the control points. tau is the extinction
// coefficient per world unit; colour is either the particle colour c (eq. 2,
// source term tau*c) or the premultiplied C (eq. 3), each linear in the value.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "optivol/optics/optical.h"

namespace optivol {

// One piece: q(v) = q0 + (v - x0) dq for tau and the three colour channels.
// Relative to the left breakpoint so that steep pieces (near-steps) stay
// accurate and q(x0) is exactly the breakpoint's value.
struct TfPiece {
  float x0;
  float tau0, dtau;
  float r0, dr, g0, dg, b0, db;
};

// Plain-data view: exact evaluation in O(1) expected time through a bin table
// that gives the piece at each bin's start; a short forward scan covers bins
// holding a breakpoint, so the bins never approximate the function.
struct TransferFunctionView {
  const float* x = nullptr;        // n breakpoints, non-decreasing
  const TfPiece* piece = nullptr;  // n + 1 pieces; piece k covers [x[k-1], x[k])
  const int32_t* bin = nullptr;    // nbins entries
  // With at most kLanePieces pieces, their nine coefficients (TfPiece's
  // fields in order) as nine rows of kLanePieces floats, lane k piece k
  // (lanes past piece n repeat it): the packet kernel's classification picks
  // each lane's piece from registers (render/packet_grid.h). Else nullptr.
  static constexpr int32_t kLanePieces = 16;
  const float* piece_lanes = nullptr;
  int32_t n = 0;
  int32_t nbins = 0;
  int32_t scan = 1;  // most breakpoints any bin holds: the fixed scan length
  float x0 = 0, inv_w = 0;
  bool premultiplied = false;

  // Bin of a value v >= x0; monotone in v, which is all the table relies on.
  OPTIVOL_HD OPTIVOL_INLINE int32_t bin_of(float v) const {
    const float fb = (v - x0) * inv_w;
    return fb < float(nbins - 1) ? int32_t(fb) : nbins - 1;
  }

  OPTIVOL_HD OPTIVOL_INLINE int32_t piece_index(float v) const {
    if (!(v >= x0)) return 0;  // also catches NaN
    int32_t k = bin[bin_of(v)];
    // A fixed number of branch-free steps (x[n] = +inf stops them at n): data-
    // dependent loop exits would be mispredicted at every breakpoint crossing.
    k += x[k] <= v ? 1 : 0;
    for (int32_t i = 1; i < scan; ++i) k += x[k] <= v ? 1 : 0;
    return k;
  }

  // The TF's colour channel at v as given: c (particle) or C (premultiplied).
  OPTIVOL_HD OPTIVOL_INLINE Rgb color(float v) const {
    const TfPiece& p = piece[piece_index(v)];
    const float d = v - p.x0;
    return Rgb(p.r0 + d * p.dr, p.g0 + d * p.dg, p.b0 + d * p.db);
  }

  // tau's least and largest values over [lo, hi], and the largest colour
  // channel there: each piece is linear, so its extremes over the part of
  // [lo, hi] it covers are at that part's ends (the pieces from lo's to
  // hi's, so the cost is the breakpoints inside). Empty space where tau_hi
  // is 0 and, for a premultiplied colour, color_hi too (TransferFunction::
  // is_zero's test; a particle colour's source tau c vanishes with tau).
  OPTIVOL_HD OPTIVOL_INLINE void bounds(float lo, float hi, float& tau_lo, float& tau_hi, float& color_hi) const {
    const int32_t a = piece_index(lo), b = piece_index(hi);
    tau_lo = 3.0e38f, tau_hi = 0.0f, color_hi = 0.0f;
    for (int32_t j = a; j <= b; ++j) {
      const TfPiece& p = piece[j];
      const float ends[2] = {j == a ? lo : x[j - 1], j == b ? hi : x[j]};
      for (float v : ends) {
        const float d = v - p.x0, t = p.tau0 + d * p.dtau;
        tau_lo = t < tau_lo ? t : tau_lo;
        tau_hi = t > tau_hi ? t : tau_hi;
        const float c[3] = {std::fabs(p.r0 + d * p.dr), std::fabs(p.g0 + d * p.dg), std::fabs(p.b0 + d * p.db)};
        for (float ci : c) color_hi = ci > color_hi ? ci : color_hi;
      }
    }
  }
  OPTIVOL_HD OPTIVOL_INLINE bool zero_over(float lo, float hi) const {
    float tl, th, ch;
    bounds(lo, hi, tl, th, ch);
    return th == 0.0f && (!premultiplied || ch == 0.0f);
  }

  OPTIVOL_HD OPTIVOL_INLINE Optical operator()(float v) const {
    const TfPiece& p = piece[piece_index(v)];
    const float d = v - p.x0;
    Optical o;
    o.tau = p.tau0 + d * p.dtau;
    const Rgb col(p.r0 + d * p.dr, p.g0 + d * p.dg, p.b0 + d * p.db);
    o.C = premultiplied ? col : col * o.tau;
    return o;
  }
};

struct TfPoint {
  float value;
  float r, g, b;
  float tau;
  bool operator==(const TfPoint&) const = default;
};

// Host owner.
struct ComponentSpec;
// The TF file's declared keys (util/params.h; `optivol help tf`).
const ComponentSpec& tf_params();

class TransferFunction {
 public:
  TransferFunction() = default;
  // Points must be sorted by value (equal values make a step); throws otherwise.
  TransferFunction(std::vector<TfPoint> points, bool premultiplied, const std::string& source = "transfer function");

  TransferFunctionView view() const;
  const std::vector<TfPoint>& points() const { return m_points; }
  bool premultiplied() const { return m_premultiplied; }
  // True when tau = 0 and C = 0 over all of [lo, hi] (exact: each piece is
  // linear, so checking the ends and the breakpoints inside suffices; the
  // breakpoints by a prefix count, so the cost does not grow with the TF's
  // points). Used to mark empty space.
  bool is_zero(float lo, float hi) const;
  // The largest tau over [lo, hi] (exact: tau is piecewise linear, so its
  // maximum is at an end or a breakpoint inside). The majorant of a region
  // whose interpolated values stay within [lo, hi].
  float max_tau(float lo, float hi) const;
  // The smallest tau over [lo, hi] (the same argument): a region's minorant,
  // the control extinction of residual ratio tracking (integrate/tracking.h).
  float min_tau(float lo, float hi) const;
  // The optional emission TF ("emission": [[v, r, g, b], ...]): radiance Le
  // per unit optical depth (source tau Le) for the scattering estimators;
  // its colour channel holds Le (tau unused). Null when none was given.
  const TransferFunction* emission() const { return m_emission.get(); }
  void set_emission(std::shared_ptr<const TransferFunction> e) { m_emission = std::move(e); }
  // The optional per-channel extinction (points [v, r, g, b, tau_r, tau_g,
  // tau_b]): its colour channel holds (tau_r, tau_g, tau_b); this TF's own tau
  // is then their maximum at each breakpoint (a majorant). Null when grey.
  const TransferFunction* extinction() const { return m_extinction.get(); }
  // Channel c of a per-channel TF as a grey TF: at each point the colour
  // c_c in channel c (0 in the others) and tau_c. Needs extinction() on the
  // same values (as the loader builds it); an Error otherwise.
  TransferFunction channel(int c) const;
  void set_extinction(std::shared_ptr<const TransferFunction> e) { m_extinction = std::move(e); }
  // The same TF on the stored axis of a rescaled volume, whose values are
  // slope * s + intercept (slope > 0): each point at (value - intercept) /
  // slope, the emission and per-channel TFs too.
  TransferFunction on_stored_axis(double slope, double intercept) const;
  // The distance over which an opacity a and tau correspond, a = 1 - e^{-tau u}:
  // the tf_unit_distance the TF was loaded with (ParaView's opacities are per
  // that distance), 1 by default. The projections (render/projection.h) show
  // the projected value with this opacity.
  float unit_distance() const { return m_unit; }
  void set_unit_distance(float u) { m_unit = u; }
  // Evaluates at v (host convenience, same code as the kernels).
  Optical operator()(float v) const { return view()(v); }

 private:
  template <class Pick>
  float tau_over(float lo, float hi, Pick pick) const;
  std::vector<TfPoint> m_points;
  bool m_premultiplied = false;
  std::vector<float> m_x;
  std::vector<TfPiece> m_pieces;
  std::vector<float> m_piece_lanes;  // TransferFunctionView::piece_lanes (empty: too many pieces)
  std::vector<int32_t> m_bins;
  std::vector<int32_t> m_nonzero_before;  // prefix count of non-zero breakpoints (is_zero)
  float m_x0 = 0, m_inv_w = 0;
  int32_t m_scan = 1;
  float m_unit = 1;
  std::shared_ptr<const TransferFunction> m_emission, m_extinction;
};

// How a TF file is read: the unit distance of ParaView's opacities, and for
// ParaView colour-map files the preset (files with several maps: the one
// of that "Name"), the opacity of a colour-only preset as (value, opacity)
// points in the data's values, and whether the preset's points are
// rescaled onto the data's range [range_lo, range_hi] (ParaView's "rescale
// to data range").
struct TfLoadOptions {
  float unit_distance = 1;
  std::string preset;
  std::vector<std::array<float, 2>> opacity;
  bool rescale = false;
  float range_lo = 0, range_hi = 1;
};

// Reads a TF file: optivol's {"points": [[v, r, g, b, tau], ...] (or
// [v, r, g, b, tau_r, tau_g, tau_b] per point), "color":
// "particle"|"premultiplied"} or ParaView's colormap JSON (RGBPoints + Points),
// whose opacity a per `unit_distance` becomes tau = -ln(1 - a) / unit_distance.
TransferFunction load_transfer_function(const std::string& path, float unit_distance = 1.0f);
// The same from JSON text already read (`source` names it in errors).
TransferFunction parse_transfer_function(const std::string& json_text, const std::string& source,
                                         float unit_distance = 1.0f);
// The same with the ParaView options (TfLoadOptions).
TransferFunction load_transfer_function(const std::string& path, const TfLoadOptions& options);
TransferFunction parse_transfer_function(const std::string& json_text, const std::string& source,
                                         const TfLoadOptions& options);

// A 3D Slicer volume-rendering preset (a .vp file, vtkMRMLVolumePropertyNode's
// storage): its colour and scalar opacity as a TF (opacity per unit_distance
// to tau, as ParaView's), its gradient opacity folded in where constant, or
// with it, where it varies, the separable 2D TF a(v) b(|grad f|) (tf2d,
// which replaces tf), and its shading constants (VTK's: shade flag, ambient,
// diffuse, specular, specular power).
class TransferFunction2D;
struct SlicerPreset {
  TransferFunction tf;
  std::shared_ptr<const TransferFunction2D> tf2d;  // null: the gradient opacity is constant
  bool shade = false;
  float ambient = 0, diffuse = 1, specular = 0, specular_power = 1;
};
SlicerPreset load_slicer_preset(const std::string& path, float unit_distance = 1.0f);
// The separable 2D TF of a scalar opacity ("v a" pairs), a gradient opacity
// ("g b" pairs) and a colour function ("v r g b"), VTK's piecewise-linear
// functions, opacities per unit_distance.
std::shared_ptr<const TransferFunction2D> separable_slicer_tf(const std::vector<double>& opacity,
                                                              const std::vector<double>& gradient,
                                                              const std::vector<double>& colour, float unit_distance,
                                                              const std::string& source);
SlicerPreset parse_slicer_preset(const std::string& text, const std::string& source, float unit_distance = 1.0f);

}  // namespace optivol
