#include "optivol/render/film.h"

#include <cmath>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/error.h"
#include "optivol/render/passes.h"

namespace optivol {

template <int N>
void BasicFilm<N>::add_image(const Image& img, int threads) {
  parallel_for(size_t(m_h), threads, [&](size_t y) {
    for (int x = 0; x < m_w; ++x) {
      const float* p = img.pixel(x, int(y));
      Value v;
      for (int c = 0; c < 3; ++c) v[c] = p[c];
      if constexpr (N == 4) v[3] = 1.0f - p[3];
      add(x, int(y), v);
    }
  });
}

EaStop decode_ea_stop(const RenderOptions& o) {
  constexpr int kMax = 65536;
  if (o.samples < 1 || o.samples > kMax) fail("samples", "samples per pixel must be in [1, 65536]");
  if (!(o.time_limit >= 0) || !std::isfinite(o.time_limit)) fail("time_limit", "must be finite and >= 0 seconds");
  if (!(o.target_error >= 0) || !std::isfinite(o.target_error)) fail("target_error", "must be finite and >= 0");
  EaStop r;
  const bool open_ended = o.time_limit > 0 || o.target_error > 0;
  r.progressive = open_ended || o.error_image;
  r.error_image = o.error_image;
  r.stop.max_samples = open_ended && o.samples <= 1 ? kMax : o.samples;
  r.stop.time_limit = o.time_limit;
  r.stop.target_error = o.target_error;
  r.stop.progress = o.progress;
  return r;
}

template class BasicFilm<3>;
template class BasicFilm<4>;

}  // namespace optivol
