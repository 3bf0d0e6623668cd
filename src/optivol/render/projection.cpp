#include "optivol/render/projection.h"

#include "optivol/error.h"
#include "optivol/render.h"

namespace optivol {

void check_projection_options(const RenderOptions& o, const TransferFunction& tf) {
  const std::string what = std::string("--estimator ") + o.estimator.name();
  auto refuse = [&](const char* key, const char* part) {
    fail(key, std::string(part) + " does not apply to " + what +
                  " (a projection shows one value per ray through the TF's colour and opacity)");
  };
  if (o.shading != ShadingChoice::None) refuse("shading", "shading");
  if (o.shadows) refuse("shadows", "shadows");
  if (o.silhouette > 0) refuse("silhouette", "silhouette enhancement");
  if (o.lighting_tf) refuse("lighting_tf", "a lighting TF");
  if (o.tf2d) refuse("tf2d", "a 2D TF");
  if (o.presence != PresenceKind::None) refuse("presence", "surface presence");
  if (!o.isovalues.empty()) refuse("iso", "isosurfaces");
  if (o.refraction != RefractionMode::None) refuse("refraction", "refraction");
  if (o.classify != Classification::Post) refuse("classify", "pre-classification");
  if (tf.extinction()) refuse("tf", "per-channel tau");
}

ProjectionSetup projection_setup(const RenderOptions& o, const TransferFunction& tf, float dt) {
  ProjectionSetup s;
  s.kind = o.estimator;
  s.dt = dt;
  s.unit_distance = tf.unit_distance();
  s.jitter = o.jitter;
  s.background = Rgb(o.background[0], o.background[1], o.background[2]);
  s.tf = tf.view();
  return s;
}

}  // namespace optivol
