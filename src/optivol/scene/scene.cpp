#include "optivol/scene/scene.h"

#include <algorithm>
#include <cmath>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/io/header_text.h"
#include "optivol/light/lights.h"
#include "optivol/scene/params.h"
#include "optivol/util/mapped_file.h"

namespace optivol {

using nlohmann::json;

Camera frame_box(const Bbox& box, float view_angle) {
  const Vec3 c = (box.lo + box.hi) * 0.5f;
  const float r = 0.5f * length(box.hi - box.lo);
  const float dist = r / std::sin(view_angle * 3.14159265f / 360.0f);
  Camera cam;
  cam.focal_point = c;
  cam.position = c + Vec3(0, -dist, 0);
  cam.view_up = Vec3(0, 0, 1);
  cam.view_angle = view_angle;
  return cam;
}

namespace {
json parse_json_file(const std::string& path) { return parse_json(read_text_file(path), path); }

Vec3 vec3(const json& a) { return Vec3(a[0].get<float>(), a[1].get<float>(), a[2].get<float>()); }
}  // namespace

Camera parse_camera(const json& j, const Camera& base, const std::string& source) {
  validate_params(j, *find_component("camera"), [&](const std::string&) { return source; });
  Camera c = base;
  if (j.contains("position")) c.position = vec3(j["position"]);
  if (j.contains("focal_point")) c.focal_point = vec3(j["focal_point"]);
  if (j.contains("view_up")) c.view_up = vec3(j["view_up"]);
  if (j.contains("view_angle")) c.view_angle = j["view_angle"].get<float>();
  if (j.contains("parallel_scale")) c.parallel_scale = j["parallel_scale"].get<float>();
  c.view(source);  // validates the frame now, naming the source
  return c;
}

Bbox scene_bounds(const Scene& s) {
  if (s.volume) return s.volume->geometry().world_bounds();
  if (s.sparse) return s.sparse->info().world_bounds();
  Vec3 lo(3e38f), hi(-3e38f);
  for (const Vec3& p : s.mesh->points) lo = vmin(lo, p), hi = vmax(hi, p);
  return {lo, hi};
}

Scene load_scene(const SceneInput& in) {
  json merged = json::object();
  std::map<std::string, std::string> origin;
  if (!in.path.empty()) {
    merged = parse_json_file(in.path);
    if (!merged.is_object()) fail(in.path, "a scene file must be a JSON object");
    for (auto it = merged.begin(); it != merged.end(); ++it) origin[it.key()] = in.path;
  }
  for (auto it = in.overrides.begin(); it != in.overrides.end(); ++it) {
    merged[it.key()] = it.value();
    auto o = in.override_origin.find(it.key());
    origin[it.key()] = o != in.override_origin.end() ? "command line (" + o->second + ")" : "command line";
  }
  auto where = [&](const std::string& key) {
    auto it = origin.find(key);
    return it == origin.end() ? (in.path.empty() ? std::string("command line") : in.path) : it->second;
  };
  validate_params(merged, *find_component("render"), where);
  // Inline objects are checked too before any file is read, so that a typo
  // fails at once rather than after loading a large volume.
  if (merged.contains("camera") && merged["camera"].is_object())
    validate_params(merged["camera"], *find_component("camera"),
                    [&](const std::string&) { return where("camera") + ": key 'camera'"; });
  // Paths in the scene file are relative to it; paths from flags to the working directory.
  auto resolve = [&](const std::string& key, const std::string& p) {
    if (p.empty()) fail(where(key), "key '" + key + "': an empty path");
    return where(key) == in.path ? sibling_path(in.path, p) : p;
  };

  Scene s;
  if (!merged.contains("volume")) fail(where("volume"), "no volume given (key 'volume' or --volume)");
  std::vector<std::string> vpaths;
  if (merged["volume"].is_string())
    vpaths.push_back(resolve("volume", merged["volume"].get<std::string>()));
  else
    for (const json& p : merged["volume"]) vpaths.push_back(resolve("volume", p.get<std::string>()));
  const std::string& vpath = vpaths.front();
  VolumeReadOptions ro;
  if (merged.contains("world")) ro.world = parse_world_frame(merged["world"].get<std::string>(), where("world"));
  if (merged.contains("series")) ro.series = merged["series"].get<std::string>();
  if (merged.contains("field")) ro.field = merged["field"].get<std::string>();
  if (vpaths.size() > 1)
    s.volume = read_volume(vpaths, ro);  // the images of one DICOM series
  else if (is_mesh_file(vpath))
    s.mesh = read_mesh(vpath);
  else if (is_sparse_file(vpath))
    s.sparse = read_sparse(vpath, ro);
  else
    s.volume = read_volume(vpath, ro);

  if (merged.contains("tf2d")) {
    const json& t2 = merged["tf2d"];
    s.options.tf2d = std::make_shared<TransferFunction2D>(
        t2.is_string() ? load_transfer_function_2d(resolve("tf2d", t2.get<std::string>()))
                       : parse_transfer_function_2d(t2.dump(), where("tf2d") + ": key 'tf2d'"));
  }
  if (merged.contains("lighting_tf")) {
    const json& lj = merged["lighting_tf"];
    std::string text, src;
    if (lj.is_string()) {
      src = resolve("lighting_tf", lj.get<std::string>());
      text = read_text_file(src);
    } else {
      text = lj.dump();
      src = where("lighting_tf") + ": key 'lighting_tf'";
    }
    float d = 0;
    s.options.lighting_tf = std::make_shared<TransferFunction2D>(parse_lighting_transfer_function(text, src, d));
    s.options.lighting_tf_distance = d;
  }
  if (!merged.contains("tf") && !merged.contains("tf2d"))
    fail(where("tf"), "no transfer function given (key 'tf' or --tf, or 'tf2d' / --tf2d)");
  TfLoadOptions tl;
  tl.unit_distance = merged.contains("tf_unit_distance") ? merged["tf_unit_distance"].get<float>() : 1.0f;
  if (merged.contains("tf_preset")) tl.preset = merged["tf_preset"].get<std::string>();
  if (merged.contains("tf_opacity"))
    for (const json& p : merged["tf_opacity"]) tl.opacity.push_back({p[0].get<float>(), p[1].get<float>()});
  tl.rescale = merged.contains("tf_rescale") && merged["tf_rescale"].get<bool>();
  if (tl.rescale) {
    // The data's value range: the volume's values, or the mesh field's.
    if (s.volume) {
      tl.range_lo = s.volume->value_min(), tl.range_hi = s.volume->value_max();
    } else if (s.sparse) {
      tl.range_lo = s.sparse->info().value_min, tl.range_hi = s.sparse->info().value_max;
    } else {
      const std::string name = merged.contains("field") ? merged["field"].get<std::string>() : "";
      const MeshField* f = nullptr;
      for (const MeshField& m : s.mesh->fields)
        if (name.empty() || m.name == name) {
          f = &m;
          break;
        }
      if (!f || f->values.empty()) fail(where("tf_rescale"), "the mesh has no field '" + name + "' to rescale to");
      const auto [lo, hi] = std::minmax_element(f->values.begin(), f->values.end());
      tl.range_lo = *lo, tl.range_hi = *hi;
    }
  }
  if (merged.contains("tf") && merged["tf"].is_string() && merged["tf"].get<std::string>().ends_with(".vp")) {
    // A 3D Slicer preset: its TF, and its shading as defaults of the shading
    // keys not given (VTK's ambient, diffuse, specular and power as
    // Blinn-Phong's glow, kd, ks and shininess; kd + ks scaled down to 1
    // where the preset's exceed it, as optivol's model conserves energy).
    const std::string path = resolve("tf", merged["tf"].get<std::string>());
    if (!tl.preset.empty() || !tl.opacity.empty() || tl.rescale)
      fail(where("tf"), "tf_preset, tf_opacity and tf_rescale apply to ParaView colour maps, not a Slicer .vp preset");
    const SlicerPreset sp = load_slicer_preset(path, tl.unit_distance);
    s.tf = sp.tf;
    if (sp.tf2d) {
      // A gradient opacity that varies: the separable 2D TF replaces the TF.
      if (s.options.tf2d)
        fail(where("tf2d"), "tf2d and a Slicer preset with a varying gradient opacity both give a 2D TF");
      s.options.tf2d = sp.tf2d;
    }
    const float sum = sp.diffuse + sp.specular, scale = sum > 1 ? 1 / sum : 1;
    const std::pair<const char*, json> defaults[] = {{"shading", sp.shade ? "blinn-phong" : "none"},
                                                     {"kd", sp.diffuse * scale},
                                                     {"ks", sp.specular * scale},
                                                     {"shininess", sp.specular_power},
                                                     {"glow", sp.ambient}};
    for (const auto& [key, value] : defaults)
      if (!merged.contains(key) && (sp.shade || std::string(key) == "shading")) {
        merged[key] = value;
        origin[key] = path + " (Slicer preset)";
      }
  } else if (merged.contains("tf")) {
    const json& tfj = merged["tf"];
    if (tfj.is_string())
      s.tf = load_transfer_function(resolve("tf", tfj.get<std::string>()), tl);
    else
      s.tf = parse_transfer_function(tfj.dump(), where("tf") + ": key 'tf'", tl);
  } else {
    s.tf = TransferFunction({{0, 0, 0, 0, 0}}, false);  // unused: the 2D TF classifies
  }

  s.camera = frame_box(scene_bounds(s));
  if (merged.contains("camera")) {
    const json& cj = merged["camera"];
    if (cj.is_string()) {
      const std::string p = resolve("camera", cj.get<std::string>());
      s.camera = parse_camera(parse_json_file(p), s.camera, p);
    } else {
      s.camera = parse_camera(cj, s.camera, where("camera") + ": key 'camera'");
    }
  }

  RenderOptions& o = s.options;
  // Every key declared with its component's options (util/params.h) fills
  // that part of RenderOptions, its paths resolved first; the files to load
  // (volume, TFs, camera, output) are read above and below.
  for (const ParamSpec& p : find_component("render")->params) {
    if (!p.assign || !merged.contains(p.name)) continue;
    void* part = render_options_part(o, *p.options_type);
    if (!part) fail(where(p.name), "key '" + p.name + "': its options are not a part of RenderOptions (a bug)");
    json v = merged[p.name];
    if (p.path && v.is_string()) {
      const std::string text = v.get<std::string>();
      if (p.path_prefix.empty())
        v = resolve(p.name, text);
      else if (text.rfind(p.path_prefix, 0) == 0)
        v = p.path_prefix + resolve(p.name, text.substr(p.path_prefix.size()));
    }
    p.assign(part, v);
  }
  // Keys that apply to one kind of data only are errors on the other.
  auto only = [&](const char* key, bool ok, const char* kind) {
    if (merged.contains(key) && !ok) fail(where(key), std::string("key '") + key + "' applies to " + kind + " only");
  };
  const bool mesh = s.mesh != nullptr;
  only("method", mesh, "meshes");
  // Shading, presence, the 2D and lighting TFs and refraction apply to both;
  // meshes have no gradient volume to store.
  for (const char* k : {"gradient_storage", "classify", "interpolation", "order", "jitter"}) only(k, !mesh, "grids");
  if (o.estimator == EstimatorKind::Emission || is_projection(o.estimator))
    for (const char* k :
         {"max_depth", "exposure", "phase", "g1", "g2", "hg_weight", "emission_scale", "light_sampling"})
      only(k, false, "the path and single estimators");
  if (merged.contains("output")) s.output = resolve("output", merged["output"].get<std::string>());
  return s;
}

}  // namespace optivol
