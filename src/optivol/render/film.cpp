#include "optivol/render/film.h"

#include <cmath>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/error.h"
#include "optivol/render/passes.h"
#include "optivol/render/render_params.h"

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

StopRules decode_stop(const FilmOptions& o, int max_samples, const char* max_text) {
  if (o.samples < 1 || o.samples > max_samples)
    fail("samples", std::string("samples per pixel must be in [1, ") + max_text + "]");
  if (!(o.time_limit >= 0) || !std::isfinite(o.time_limit)) fail("time_limit", "must be finite and >= 0 seconds");
  if (!(o.target_error >= 0) || !std::isfinite(o.target_error)) fail("target_error", "must be finite and >= 0");
  StopRules r;
  r.max_samples = open_ended(o) && o.samples <= 1 ? max_samples : o.samples;
  r.time_limit = o.time_limit;
  r.target_error = o.target_error;
  r.progress = o.progress;
  return r;
}

EaStop decode_ea_stop(const FilmOptions& o) {
  EaStop r;
  r.stop = decode_stop(o, 65536, "65536");
  r.progressive = open_ended(o) || o.error_image;
  r.error_image = o.error_image;
  return r;
}

template class BasicFilm<3>;
template class BasicFilm<4>;

}  // namespace optivol
