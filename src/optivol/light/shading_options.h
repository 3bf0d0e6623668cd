// Shading options shared by the grid and mesh renderers: the source term's
// model, reflection parameters and lights decoded from RenderOptions, and
// the cache of tabulated BRDFs/BTDFs (a MERL file is read once per renderer).
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "optivol/light/shade.h"
#include "optivol/optics/brdf_table.h"
#include "optivol/render.h"

namespace optivol {

// Throws optivol::Error naming the bad option. Tables are not filled in.
ShadingSetup decode_shading(const RenderOptions& o);
// Surface presence; width 0 in the options becomes default_width (a grid's
// spacing, a mesh's mean edge). g_ref stays 0 when not given (resolved per
// frame from the largest gradient magnitude).
Presence decode_presence(const RenderOptions& o, float default_width);
// Refraction (light/refraction.h): none, continuous (the index TF as
// [value, n] points) or snell (the isovalues' regions' indices); checked
// against the options it excludes. Renderer-specific checks stay with each.
struct RefractionSetup {
  RefractionMode mode = RefractionMode::None;
  int depth = 6;
  std::vector<float> index_value, index_n, region_n;
};
RefractionSetup decode_refraction(const RenderOptions& o);
// The lighting TF's pairing with the shading model and isosurfaces.
void check_lighting_tf(const RenderOptions& o, const ShadingSetup& s);
// The sampled terms of a grid's samples (light/shade.h SurfaceTerms) from
// the options: presence (resolved by the caller), the 2D TF and the
// lighting TF, whose distance defaults to `min_spacing` (world units).
void bind_sampled_terms(SurfaceTerms& t, const RenderOptions& o, const Presence& presence, float min_spacing);

class ShadingCache {
 public:
  // The table of `source` (brdf_table.h's tabulate) for these options.
  std::shared_ptr<const BrdfTable> get(const std::string& source, bool transmission, const BrdfParams& p,
                                       const RenderOptions& o) const;
  // Fills s.table (and s.btdf) when s.model is BrdfTable, and s.env when an
  // environment map is given; `keep` and `env` hold them for the frame.
  void bind(ShadingSetup& s, const RenderOptions& o, std::shared_ptr<const BrdfTable> keep[2],
            std::shared_ptr<const Environment>& env) const;

 private:
  mutable std::mutex m_mutex;
  mutable std::map<std::string, std::shared_ptr<const BrdfTable>> m_tables;
  mutable std::string m_env_key;
  mutable std::shared_ptr<const Environment> m_env;
};

}  // namespace optivol
