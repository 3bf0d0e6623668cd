// Per-channel extinction for the models that composite one grey tau (local
// shading and shadows, presence, silhouettes, the lighting TF, exact
// isosurfaces, refraction, pre-classification and pre-integration,
// projected tetrahedra). Every emission-side model is a per-channel
// transfer: channel c of the image depends on channel c of the colour, the
// lights and the background and on tau_c only (the shading multiplies each
// channel's source by that channel's reflected light; a shadow ray sees
// tau_c; an isosurface's opacity and a refracted path do not depend on the
// channel). So channel c of the image is channel c of the grey render of the
// TF's channel c (TransferFunction::channel: colour c_c, tau_c), and alpha,
// 1 - the mean of the channels' T, is the mean of the three renders' alphas.
// The three renders take the same sample streams (seeds and jitter), so the
// image is the per-channel image of one render, at three times the cost. The
// unshaded 1D TF keeps its one-pass per-channel kernels
// (render/chromatic_ea.h; MeshChromaticEstimator).
//
// Films: a fixed sample count is the same per channel; a time limit is split
// evenly; a target error stops each channel's passes on its own film. The
// error image and the RMS error are the channels' own.
#pragma once

#include <algorithm>
#include <cmath>
#include <memory>

#include "optivol/image.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render.h"

namespace optivol {

// grey(Image&, const TransferFunction&, const RenderOptions&, RenderStats*)
// renders one grey TF.
template <class Grey>
void render_channels(Image& img, const TransferFunction& tf, const RenderOptions& options, RenderStats* stats,
                     Grey&& grey) {
  RenderOptions o = options;
  if (o.time_limit > 0) o.time_limit /= 3;
  Image part, err;
  RenderStats st, total;
  // Channel c of `src` into `dst`, and a third of its alpha (the first
  // channel sizes `dst` and starts the sum).
  auto take = [](Image& dst, const Image& src, int c) {
    if (c == 0) dst = Image::uninitialized(src.width, src.height);
    const size_t n = size_t(src.width) * size_t(src.height);
    for (size_t i = 0; i < n; ++i) {
      dst.rgba[4 * i + size_t(c)] = src.rgba[4 * i + size_t(c)];
      dst.rgba[4 * i + 3] = (c == 0 ? 0.0f : dst.rgba[4 * i + 3]) + src.rgba[4 * i + 3] / 3.0f;
    }
  };
  for (int c = 0; c < 3; ++c) {
    const TransferFunction tc = tf.channel(c);
    grey(part, tc, o, stats ? &st : nullptr);
    take(img, part, c);
    img.samples_per_pixel = c == 0 ? part.samples_per_pixel : std::min(img.samples_per_pixel, part.samples_per_pixel);
    if (!stats) continue;
    total.seconds += st.seconds;
    total.samples += st.samples;
    total.rays += st.rays;
    total.ties += st.ties;
    total.aborted_rays += st.aborted_rays;
    total.gradient_bytes = std::max(total.gradient_bytes, st.gradient_bytes);
    total.gradient_seconds += st.gradient_seconds;
    total.empty_space_builds += st.empty_space_builds;
    total.empty_space_seconds += st.empty_space_seconds;
    total.culled_pixels += st.culled_pixels;
    total.non_finite += st.non_finite;
    total.samples_per_pixel = c == 0 ? st.samples_per_pixel : std::min(total.samples_per_pixel, st.samples_per_pixel);
    // Channel c's standard error from its render; alpha's the mean of the
    // three (an upper bound on the mean's: the renders are correlated).
    if (st.error_image) take(err, *st.error_image, c);
  }
  if (!stats) return;
  if (!err.rgba.empty()) {
    double acc = 0;
    const size_t n = size_t(err.width) * size_t(err.height);
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) acc += double(err.rgba[4 * i + size_t(c)]) * double(err.rgba[4 * i + size_t(c)]);
    total.std_error = n ? std::sqrt(acc / (3.0 * double(n))) : 0.0;
    img.std_error = float(total.std_error);
    total.error_image = std::make_shared<Image>(std::move(err));
  }
  *stats = total;
}

}  // namespace optivol
