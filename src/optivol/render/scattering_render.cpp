#include "optivol/render/scattering_render.h"

#include <cmath>

#include "optivol/error.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render/pick.h"
#include "optivol/render/render_params.h"

namespace optivol {

void decode_scattering(const RenderOptions& o, const CameraView& cam, const TransferFunction& tf, ScatteringFrame& f) {
  check_common_options(o);
  if (o.estimator == EstimatorKind::Emission) fail("estimator", "emission is not a scattering estimator");
  f.single = o.estimator == EstimatorKind::Single;
  if (tf.premultiplied())
    fail("tf",
         "the scattering estimators read the TF colour as the single-scattering albedo, and a premultiplied colour C "
         "(albedo C / tau) can exceed 1: give the TF with \"color\": \"particle\"");
  for (const TfPoint& p : tf.points())
    if (p.r > 1 || p.g > 1 || p.b > 1)
      fail("tf",
           "the TF colour is the single-scattering albedo in the scattering estimators: it must lie in [0, 1] "
           "(a point at value " +
               std::to_string(p.value) + " has a larger channel)");
  if (o.shading != ShadingChoice::None)
    fail("shading",
         "local shading belongs to the emission estimator; the scattering estimators light the medium "
         "with their phase function (key 'phase')");
  if (o.shadows)
    fail("shadows",
         "shadows belong to the emission estimator's local shading; the scattering estimators always "
         "attenuate light through the medium");
  if (!o.isovalues.empty()) fail("isovalues", "isosurfaces belong to the emission estimator");
  if (o.refraction != RefractionMode::None) fail("refraction", "refraction belongs to the emission estimator");
  if (o.tf2d || o.lighting_tf || o.presence != PresenceKind::None)
    fail(o.tf2d ? "tf2d" : (o.lighting_tf ? "lighting_tf" : "presence"),
         "the scattering estimators classify by the 1D TF only");
  if (o.max_depth < 0 || o.max_depth > 100000) fail("max_depth", "must be in [0, 100000]");
  f.stop = decode_stop(o, 1 << 24, "2^24");
  if (!(o.exposure >= 0) || !std::isfinite(o.exposure)) fail("exposure", "must be finite and >= 0");
  if (!(o.emission_scale >= 0) || !std::isfinite(o.emission_scale)) fail("emission_scale", "must be finite and >= 0");
  auto check_g = [](float g, const char* key) {
    if (!(g > -1 && g < 1)) fail(key, "an anisotropy must lie in (-1, 1)");
  };
  Phase& ph = f.su.phase;
  ph.kind = o.phase;
  if (ph.kind == PhaseKind::DoubleHG) {
    check_g(o.g1, "g1");
    check_g(o.g2, "g2");
    if (!(o.hg_weight >= 0 && o.hg_weight <= 1)) fail("hg_weight", "the first lobe's weight must lie in [0, 1]");
    ph.g = o.g1;
    ph.g2 = o.g2;
    ph.weight = o.hg_weight;
  } else {
    check_g(o.g, "g");
    ph.g = o.g;
  }
  f.su.max_depth = o.max_depth;
  f.su.sampling = o.light_sampling;
  // Lights: a headlight is a directional light along the view direction.
  const LightSet ls = make_light_set(o.lights, "lights");
  f.lights.clear();
  for (int i = 0; i < ls.n; ++i) {
    Light l = ls.light[i];
    if (l.kind == LightKind::Headlight) {
      l.kind = LightKind::Directional;
      l.v = cam.forward;
    }
    f.lights.push_back(l);
  }
  f.su.lights = f.lights.data();
  f.su.nlights = int32_t(f.lights.size());
  if (!o.environment.empty())
    f.env = std::make_shared<EnvMap>(EnvMap::load(o.environment, o.environment_intensity));
  else
    f.env = std::make_shared<EnvMap>(Rgb(o.background[0], o.background[1], o.background[2]));
  f.su.env = f.env->view();
  f.optics.tf = tf.view();
  f.optics.emission = tf.emission() ? tf.emission()->view() : TransferFunctionView{};
  f.optics.extinction = tf.extinction() ? tf.extinction()->view() : TransferFunctionView{};
  f.optics.emission_scale = o.emission_scale;
  f.width = o.width;
  f.height = o.height;
  f.threads = o.threads;
  f.seed = o.seed;
  f.exposure = o.exposure;
  f.error_image = o.error_image;
}

}  // namespace optivol
