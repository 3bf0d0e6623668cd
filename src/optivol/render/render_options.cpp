// The parts of RenderOptions by type, for the declared keys that fill them
// (util/params.h: a key's options_type names its component's part).
#include <typeinfo>

#include "optivol/render.h"

namespace optivol {

void* render_options_part(RenderOptions& o, const std::type_info& part) {
  if (part == typeid(ImageOptions)) return static_cast<ImageOptions*>(&o);
  if (part == typeid(FilmOptions)) return static_cast<FilmOptions*>(&o);
  if (part == typeid(IntegrationOptions)) return static_cast<IntegrationOptions*>(&o);
  if (part == typeid(ShadingOptions)) return static_cast<ShadingOptions*>(&o);
  if (part == typeid(SurfaceOptions)) return static_cast<SurfaceOptions*>(&o);
  if (part == typeid(RefractionOptions)) return static_cast<RefractionOptions*>(&o);
  if (part == typeid(EstimatorOptions)) return static_cast<EstimatorOptions*>(&o);
  return nullptr;
}

}  // namespace optivol
