#include "optivol/scene/params.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/io/header_text.h"
#include "optivol/light/shading_params.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/render.h"
#include "optivol/render/render_params.h"

namespace optivol {

namespace {
using nlohmann::json;
using ListForm = ParamSpec::ListForm;

// The scene keys: data, TF, camera, image; the rest are declared by the
// code that reads them.
template <class Options, class T>
ParamSpec opt(ParamSpec p, const char* flag, T Options::*member) {
  return member_param(std::move(p), flag, member);
}
ParamSpec cli(ParamSpec p, const char* flag, ListForm list = ListForm::Numbers) {
  return reader_param(std::move(p), flag, list);
}

void append_render_keys(ComponentSpec& render) {
  for (ParamSpec& p : render.params) p.group = "scene: data, TF, camera, image";
  for (auto part :
       {estimator_params, film_params, integration_params, shading_params, surface_params, refraction_params})
    for (ParamSpec& p : part()) render.params.push_back(std::move(p));
}

std::vector<ComponentSpec> make_components() {
  using P = ParamSpec;
  std::vector<ComponentSpec> c;
  c.push_back(
      {"render",
       "Scene file keys (optivol render SCENE.json); command-line flags override them. Relative paths are "
       "relative to the scene file.",
       {
           cli(P{"volume", ParamType::Paths, "(required)",
                 "volume file: a grid (.json raw sidecar, .nrrd/.nhdr, .nii/.nii.gz, .mha/.mhd, .vti, .vtk) or a "
                 "mesh (.vtu, .vtk UNSTRUCTURED_GRID, .ex2/.exo, .dx) or a sparse grid (.vdb, .nvdb); see 'optivol "
                 "formats'; a DICOM folder, or a list of DICOM files (one series, any order: --volume DIR/*.dcm; "
                 "in a scene, an array)"},
               "--volume"),
           cli(P{"world",
                 ParamType::Choice,
                 "ras",
                 "grids: the world frame of positions (camera, lights, crops): ras (3D Slicer's; files in LPS, "
                 "as DICOM, MetaImage and NRRD's left-posterior-superior, are converted), lps (RAS files "
                 "converted), or index (sample (i, j, k) at (i, j, k)); files without an anatomical frame keep "
                 "their coordinates under ras and lps",
                 -1e300,
                 1e300,
                 {"ras", "lps", "index"}},
               "--world"),
           cli(P{"series", ParamType::String, "(the only one)",
                 "DICOM: the SeriesInstanceUID to read from a folder that holds several (the error lists them)"},
               "--series"),
           opt(P{"field", ParamType::String, "(the first)",
                 "the field to render: meshes a point or cell field, VTK volume files (.vti, .pvti, .vtm, .vtkhdf, "
                 ".nc) a point array; NAME:0, NAME:x (a component) or NAME:magnitude for vectors; OpenVDB and "
                 "NanoVDB files a float grid (default: 'density', else the only float grid)"},
               "--field", &ImageOptions::field),
           cli(P{"tf", ParamType::PathOrObject, "(required unless tf2d)",
                 "transfer function: a file or an inline object (see 'optivol help tf')"},
               "--tf"),
           cli(P{"tf2d", ParamType::PathOrObject, "(none)",
                 "a 2D transfer function in (value, gradient magnitude), replacing tf (meshes: sampled per segment): "
                 "{\"primitives\": "
                 "[{\"shape\": \"rectangle\", \"value\": [v0, v1], \"gradient\": [g0, g1], \"color\": [r, g, b], "
                 "\"tau\": t}, triangle with \"vertices\", gaussian with \"center\" and \"sigma\" (cut at 3 sigma)]}"},
               "--tf2d"),
           cli(P{"tf_unit_distance", ParamType::Number, "1",
                 "unit distance u converting ParaView opacity a to tau = -ln(1-a)/u", 1e-12, 1e12},
               "--tf-unit-distance"),
           cli(P{"tf_preset", ParamType::String, "(the only one)",
                 "ParaView colour-map files holding several maps (ParaView's and vtk.js's preset lists): the "
                 "one of this Name"},
               "--tf-preset"),
           listed(items(cli(P{"tf_opacity", ParamType::Array, "(the preset's Points)",
                              "the opacity of a colour-only ParaView preset: [value, opacity] points in the data's "
                              "values (--tf-opacity v:a,v:a), piecewise linear"},
                            "--tf-opacity", ParamSpec::ListForm::Pairs),
                        256,
                        [](const json& e) -> std::string {
                          return e.is_array() && e.size() == 2 && e[0].is_number() && e[1].is_number() &&
                                         e[1].get<double>() >= 0 && e[1].get<double>() <= 1
                                     ? ""
                                     : "entries must be [value, opacity] pairs, opacity in [0, 1]";
                        }),
                  ParamSpec::ListForm::Pairs),
           cli(P{"tf_rescale", ParamType::Bool, "false",
                 "map a ParaView preset's points onto the data's value range (ParaView's rescale to data range)"},
               "--tf-rescale"),
           cli(P{"camera", ParamType::PathOrObject, "(framing the volume)",
                 "camera: a file or an inline object (see 'optivol help camera')"},
               "--camera"),
           options_param<ImageOptions>(
               P{"size", ParamType::Size, "[512, 512]", "image width and height in pixels", 1, 65536}, "--size",
               [](ImageOptions& o, const json& v) {
                 o.width = v[0].get<int>();
                 o.height = v[1].get<int>();
               }),
           opt(P{"background", ParamType::Vec3, "[0, 0, 0]", "background radiance B (linear RGB) of survey eq. 2", 0,
                 1e30},
               "--background", &ImageOptions::background),
           cli(P{"output", ParamType::String, "(none)", "output image (.png, .pfm, .exr); -o overrides"},
               "-o,--output"),

       }});
  // The other render keys are declared by the code that reads them.
  append_render_keys(c.back());
  c.push_back(
      {"camera",
       "Camera object or file (VTK conventions). Perspective unless parallel_scale > 0.",
       {
           P{"position", ParamType::Vec3, "(framing)", "eye position"},
           P{"focal_point", ParamType::Vec3, "(volume centre)", "point looked at"},
           P{"view_up", ParamType::Vec3, "[0, 1, 0]", "up direction (not parallel to the view direction)"},
           P{"view_angle", ParamType::Number, "30", "vertical field of view in degrees (perspective)", 1e-6, 179.999},
           P{"parallel_scale", ParamType::Number, "0", "half the view height in world units; > 0 selects orthographic",
             0, 1e30},
       }});
  c.push_back(tf_params());
  c.push_back(raw_params());
  c.push_back(
      {"riemann",
       "survey §2.2 Iteration A: E += T tau c ds, T *= exp(-tau ds), sampled at the segment front; first order.",
       {}});
  c.push_back({"exact",
               "survey §2.3 Iteration B: E += T c (1 - exp(-tau ds)), T *= exp(-tau ds) with the segment's mean tau "
               "and C; exact for piecewise-constant media.",
               {}});
  c.push_back({"constant",
               "meshes, survey §2.3: Iteration B on each tet segment with the mean of its end optical properties.",
               {}});
  c.push_back({"linear",
               "meshes, survey §2.4: the Williams-Max closed form for tau and colour linear along the segment, the "
               "segment cut at the TF breakpoints: exact for linear tets and a piecewise-linear TF.",
               {}});
  c.push_back({"preintegrated",
               "meshes, survey §2.5: the Roettger-Kraus-Ertl table of (E, T) by front scalar, back scalar and length, "
               "built incrementally (Weiler et al.); size from preint_size and preint_lengths.",
               {}});
  c.push_back({"gauss",
               "meshes, survey §2.5: gauss_points-point Gauss-Legendre quadrature of the emission along each segment, "
               "with the optical depth to each node by the same rule.",
               {}});
  c.push_back({"taylor",
               "survey §2.2 eq. 4: alpha = min(tau ds, 1), E += T c alpha, T *= 1 - alpha, as texture-slicing hardware "
               "composites.",
               {}});
  return c;
}
}  // namespace

// The render keys by the part of the renderer that reads them, in this order;
// within a group, in declaration order.
const std::vector<ComponentSpec>& components() {
  static const std::vector<ComponentSpec> c = [] { return make_components(); }();
  return c;
}

const ComponentSpec* find_component(const std::string& name) {
  for (const auto& c : components())
    if (c.name == name) return &c;
  return nullptr;
}

std::string help_text(const std::string& name) {
  if (name.empty()) {
    std::string s = "components (optivol help NAME):\n";
    for (const auto& c : components()) s += "  " + c.name + "\n";
    return s;
  }
  const ComponentSpec* c = find_component(name);
  if (!c) fail("", "unknown component '" + name + "' (try 'optivol help')");
  return format_help(*c);
}

nlohmann::json flag_value(const ParamSpec& p, const std::string& t, const std::string& flag) {
  using T = ParamType;
  const std::string where = "command line (" + flag + ")";
  auto floats = [&](const std::string& s, char sep, size_t n) {
    std::vector<float> out;
    for (double v : parse_number_list(s, sep, where)) out.push_back(float(v));
    if (out.size() != n) fail(where, "expected " + std::to_string(n) + " values, got '" + s + "'");
    return out;
  };
  auto integer = [&](const std::string& s) { return parse_integer(s, where); };
  nlohmann::json v;
  switch (p.type) {
    case T::Number: v = floats(t, ',', 1)[0]; break;
    case T::Integer: v = integer(t); break;
    case T::Vec3: {
      const auto f = floats(t, ',', 3);
      v = {f[0], f[1], f[2]};
      break;
    }
    case T::Size:
    case T::Dims: {
      const auto x = t.find('x');
      if (x == std::string::npos) fail(where, "expected WxH, got '" + t + "'");
      v = {integer(t.substr(0, x)), integer(t.substr(x + 1))};
      break;
    }
    case T::Array: {
      v = nlohmann::json::array();
      if (p.list == ParamSpec::ListForm::Pairs) {
        // VALUE:N pairs, comma-separated.
        size_t start = 0;
        while (start <= t.size()) {
          const size_t end = std::min(t.find(',', start), t.size());
          const auto q = floats(t.substr(start, end - start), ':', 2);
          v.push_back({q[0], q[1]});
          start = end + 1;
        }
      } else {
        const size_t n = size_t(std::count(t.begin(), t.end(), ',')) + 1;
        for (float x : floats(t, ',', n)) v.push_back(x);
      }
      break;
    }
    case T::PathOrObject: {
      // An inline object ('{...}', as the help says) or a path.
      const size_t first = t.find_first_not_of(" \t\n");
      if (first != std::string::npos && t[first] == '{') {
        v = parse_json(t, where);
      } else {
        v = t;
      }
      break;
    }
    default: v = t;
  }
  return v;
}

}  // namespace optivol
