// The optical properties at a point for the scattering estimators (survey
// §4, eq. 5–6; DESIGN.md §2): extinction sigma_t per world unit, the single-
// scattering albedo a (sigma_s = a sigma_t, sigma_a = (1 - a) sigma_t) and the
// emitted radiance Le per unit optical depth (source sigma_t Le), each per
// channel. The phase function is the medium's (optics/phase_function.h).
//
// Built from the TF as Cycles' Principled Volume reads its inputs: tau is the
// extinction (grey, or per channel from the TF's extinction table), the TF colour the albedo per channel (so it must
// lie in [0, 1]; premultiplied TFs, whose C / tau can exceed 1, are refused on the host), and the optional emission TF
// gives Le.
#pragma once

#include "optivol/optics/transfer_function.h"
#include "optivol/spectrum/spectrum.h"

namespace optivol {

template <class S>
struct OpticalProperties {
  S sigma_t;
  S albedo;
  S emission;  // Le: radiance per unit optical depth
};

struct ScatteringTfView {
  TransferFunctionView tf;
  TransferFunctionView emission;    // emission.n == 0: none
  TransferFunctionView extinction;  // per-channel tau in its colour; extinction.n == 0: grey tau
  float emission_scale = 1;

  OPTIVOL_HD OPTIVOL_INLINE OpticalProperties<RgbSpectrum> operator()(float v) const {
    const TfPiece& p = tf.piece[tf.piece_index(v)];
    const float d = v - p.x0;
    OpticalProperties<RgbSpectrum> o;
    o.sigma_t = extinction.n > 0 ? to_spectrum(extinction.color(v)) : RgbSpectrum(p.tau0 + d * p.dtau);
    o.albedo[0] = p.r0 + d * p.dr;
    o.albedo[1] = p.g0 + d * p.dg;
    o.albedo[2] = p.b0 + d * p.db;
    if (emission.n > 0) o.emission = to_spectrum(emission.color(v)) * emission_scale;
    return o;
  }
};

}  // namespace optivol
