// optivol command-line tool: render, info, tf auto, help, formats.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/io/header_text.h"
#include "optivol/optics/tf_auto.h"
#include "optivol/render/grid_renderer.h"
#include "optivol/render/mesh_renderer.h"
#include "optivol/scene/params.h"
#include "optivol/scene/scene.h"
#include "optivol/util/atomic_file.h"

namespace {

using optivol::fail;

std::vector<float> parse_floats(const std::string& s, char sep, size_t n, const std::string& flag) {
  std::vector<float> out;
  for (double v : optivol::parse_number_list(s, sep, "command line (" + flag + ")")) out.push_back(float(v));
  if (out.size() != n)
    fail("command line (" + flag + ")", "expected " + std::to_string(n) + " values, got '" + s + "'");
  return out;
}

int cmd_info_mesh(const std::string& path) {
  const auto m = optivol::read_mesh(path);
  std::printf("file:           %s\n", path.c_str());
  std::printf("points:         %zu\n", m->points.size());
  std::printf("input cells:    %zu (%zu without volume skipped)\n", m->input_cells() + m->skipped_cells(),
              m->skipped_cells());
  std::printf("tetrahedra:     %zu\n", m->tets.size());
  std::printf("boundary faces: %zu\n", m->boundary_faces());
  const auto& q = m->quality();
  std::printf("orientation:    %zu positive, %zu negative, %zu degenerate (zero volume)\n", q.positive, q.negative,
              q.degenerate);
  optivol::Vec3 lo(1e30f), hi(-1e30f);
  for (const auto& p : m->points) {
    lo = optivol::vmin(lo, p);
    hi = optivol::vmax(hi, p);
  }
  std::printf("bounds:         [%g, %g] x [%g, %g] x [%g, %g]\n", lo.x, hi.x, lo.y, hi.y, lo.z, hi.z);
  std::printf("fields:\n");
  for (const auto& f : m->fields) {
    float a = 1e30f, b = -1e30f;
    for (float v : f.values) {
      a = std::min(a, v);
      b = std::max(b, v);
    }
    std::printf("  %-20s per %-5s range %g .. %g\n", f.name.c_str(), f.per_cell ? "cell" : "point", a, b);
  }
  return 0;
}

int cmd_info(const std::string& path) {
  if (optivol::is_mesh_file(path)) return cmd_info_mesh(path);
  auto v = optivol::read_volume(path);
  const auto& g = v->geometry();
  std::printf("file:     %s\n", path.c_str());
  std::printf("dims:     %lld x %lld x %lld (%zu samples)\n", (long long)g.dims[0], (long long)g.dims[1],
              (long long)g.dims[2], v->sample_count());
  std::printf("spacing:  %g %g %g\n", g.spacing.x, g.spacing.y, g.spacing.z);
  std::printf("origin:   %g %g %g\n", g.origin.x, g.origin.y, g.origin.z);
  const auto b = v->bounds();
  std::printf("bounds:   [%g, %g] x [%g, %g] x [%g, %g]\n", b.lo.x, b.hi.x, b.lo.y, b.hi.y, b.lo.z, b.hi.z);
  std::printf("type:     %s\n", optivol::dtype_name(v->dtype()));
  std::printf("range:    %g .. %g\n", v->value_min(), v->value_max());
  constexpr int kBins = 16;
  std::vector<size_t> hist(kBins, 0);
  const float lo = v->value_min(), hi = v->value_max(), w = hi > lo ? (hi - lo) / kBins : 1.0f;
  for (size_t i = 0; i < v->sample_count(); ++i) {
    int b = int((v->value_at(i) - lo) / w);
    hist[b < 0 ? 0 : (b >= kBins ? kBins - 1 : b)]++;
  }
  size_t mx = 1;
  for (size_t h : hist) mx = h > mx ? h : mx;
  std::printf("histogram (log scale):\n");
  for (int i = 0; i < kBins; ++i) {
    const int bar = hist[i] ? int(1 + 49.0 * std::log1p(double(hist[i])) / std::log1p(double(mx))) : 0;
    std::printf("  %12g .. %-12g %10zu %s\n", lo + i * w, lo + (i + 1) * w, hist[i],
                std::string(size_t(bar), '#').c_str());
  }
  return 0;
}

int cmd_formats() {
  const auto& r = optivol::FormatRegistry::instance();
  std::printf("volume formats:\n");
  for (const auto& f : r.volume_formats()) {
    std::string ext;
    for (const auto& e : f.extensions) ext += (ext.empty() ? "" : " ") + e;
    std::printf("  %-11s %-18s %s\n", f.name.c_str(), ext.c_str(), f.description.c_str());
  }
  std::printf("mesh formats:\n");
  for (const auto& f : r.mesh_formats()) {
    std::string ext;
    for (const auto& e : f.extensions) ext += (ext.empty() ? "" : " ") + e;
    std::printf("  %-13s %-16s %s\n", f.name.c_str(), ext.c_str(), f.description.c_str());
  }
  std::printf("image formats:\n");
  for (const auto& f : r.image_formats()) {
    std::string ext;
    for (const auto& e : f.extensions) ext += (ext.empty() ? "" : " ") + e;
    std::printf("  %-11s %-18s %s\n", f.name.c_str(), ext.c_str(), f.description.c_str());
  }
  return 0;
}

// optivol tf auto: the Kindlmann–Durkin TF of a grid, and its histogram plot.
int cmd_tf_auto(const std::string& path, const std::string& out, const std::string& plot,
                const optivol::TfAutoOptions& o) {
  if (out.empty()) fail("command line", "no output TF given (-o TF.json)");
  if (!plot.empty()) optivol::FormatRegistry::instance().image_format_for(plot);  // check before the work
  const auto vol = optivol::read_volume(path);
  const optivol::TfAuto a = optivol::tf_auto(*vol, o, path);
  const std::string json = optivol::tf_auto_json(a, path);
  if (!plot.empty()) optivol::write_image(optivol::tf_auto_plot(a), plot);
  optivol::write_atomically(out, [&](const std::string& tmp) {
    std::ofstream f(tmp, std::ios::binary);
    f << json;
    if (!f.good()) fail(out, "cannot write the TF");
  });
  std::printf("{\"sigma\": %.6g, \"value_range\": [%.6g, %.6g], \"bins\": %d}\n", a.sigma, a.v_lo, a.v_hi, a.bins);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"optivol: volume rendering with the optical models of Max & Chen's survey"};
  app.require_subcommand(1);

  auto* render = app.add_subcommand("render", "render a volume to an image");
  std::string scene_path, volume, tf, camera, scheme, step, size, background, samples, seed, threads, classify,
      interpolation, order, ert, output, tf_unit, field, method, gauss_points, preint_size, preint_lengths, iso,
      iso_opacity;
  int repeat = 1;
  bool stats = false, quiet = false, shadows = false, no_jitter = false, no_skip = false, no_simd = false;
  render->add_option("scene", scene_path, "scene file (JSON); flags override its keys")->check(CLI::ExistingFile);
  render->add_option("--volume", volume, "volume file");
  render->add_option("--tf", tf, "transfer function file");
  render->add_option("--tf-unit-distance", tf_unit, "unit distance for ParaView opacity");
  render->add_option("--camera", camera, "camera file");
  render->add_option("--scheme", scheme,
                     "grids: riemann | exact | taylor; meshes: constant | linear | preintegrated | gauss | riemann | "
                     "exact");
  std::string silhouette, silhouette_exponent, vicinity_radius, lighting_tf;
  std::string environment, environment_intensity;
  std::string brdf_src, btdf_src, brdf_samples, layer_tau, kt;
  std::string presence, presence_value, presence_width, presence_gradient, tf2d;
  bool presence_opacity = false;
  std::string shading, gradient, gradient_storage, kd, ks, shininess, glow, microfacet, roughness, f0, g_aniso;
  std::vector<std::string> lights;
  render->add_option(
      "--shading", shading,
      "none | lambert | phong | blinn-phong | cook-torrance | brdf-table | gooch | vicinity | isotropic | hg | "
      "schlick | rayleigh | lambert-sphere");
  render->add_option("--light", lights,
                     "headlight | directional:DX,DY,DZ[:I] | point:X,Y,Z[:I]; repeat for several lights");
  render->add_option("--gradient", gradient,
                     "grids: central | forward | sobel | zucker-hummel | regression | bspline; meshes: cell | vertex");
  render->add_option("--gradient-storage", gradient_storage, "auto | precomputed | on-the-fly");
  render->add_option("--lighting-tf", lighting_tf, "Lum & Ma lighting transfer function file");
  render->add_option("--vicinity-radius", vicinity_radius, "shading vicinity: occluder search radius (samples)");
  render->add_option("--silhouette", silhouette, "silhouette enhancement strength k_ss");
  render->add_option("--silhouette-exponent", silhouette_exponent, "silhouette exponent k_se");
  render->add_option("--environment", environment, "lat-long PFM environment map lighting the samples");
  render->add_option("--environment-intensity", environment_intensity, "scale of the environment map");
  render->add_option("--brdf", brdf_src,
                     "brdf-table: lambert | phong | blinn-phong | cook-torrance | hanrahan-krueger | merl:PATH");
  render->add_option("--btdf", btdf_src, "brdf-table: none | lambert | hanrahan-krueger (light from behind)");
  render->add_option("--brdf-samples", brdf_samples, "brdf-table: theta samples (4x in phi)");
  render->add_option("--layer-tau", layer_tau, "hanrahan-krueger: optical thickness of the layer");
  render->add_option("--kt", kt, "btdf lambert: diffuse transmittance");
  render->add_option("--tf2d", tf2d, "2D transfer function file (value x gradient magnitude)");
  render->add_option("--presence", presence, "surface presence: none | iso | boundary (Levoy) | contour (Kraus)");
  render->add_option("--presence-value", presence_value, "presence iso: the isovalue");
  render->add_option("--presence-width", presence_width, "presence iso: shell half-thickness (world units)");
  render->add_option("--presence-gradient", presence_gradient, "presence boundary: gradient of full presence");
  render->add_flag("--presence-opacity", presence_opacity, "presence also scales the opacity");
  render->add_option("--kd", kd, "diffuse reflectance");
  render->add_option("--ks", ks, "specular reflectance");
  render->add_option("--shininess", shininess, "specular exponent");
  render->add_option("--glow", glow, "fraction of the unlit source term kept");
  render->add_flag("--shadows", shadows, "attenuate each light by the medium between the sample and it");
  render->add_option("--microfacet", microfacet, "cook-torrance: ggx | beckmann");
  render->add_option("--roughness", roughness, "cook-torrance: roughness alpha");
  render->add_option("--f0", f0, "cook-torrance: Fresnel reflectance at normal incidence");
  render->add_option("--g", g_aniso, "hg, schlick: phase-function anisotropy");
  render->add_option("--field", field, "meshes: point or cell field to render (default: the first)");
  render->add_option("--method", method, "meshes: raycast | projected");
  render->add_option("--gauss-points", gauss_points, "scheme gauss: nodes per segment (1-16)");
  render->add_option("--preint-size", preint_size, "scheme preintegrated: scalar samples per table axis");
  render->add_option("--preint-lengths", preint_lengths, "scheme preintegrated: length samples");
  render->add_option("--iso,--isovalue", iso,
                     "isosurfaces at these values, comma-separated (grids: exact surfaces of the trilinear "
                     "interpolant)");
  render->add_option("--iso-opacity", iso_opacity, "opacity of each isosurface (default 1)");
  std::string refraction, refraction_index, refraction_indices, refraction_depth;
  render->add_option("--refraction", refraction,
                     "none | continuous (rays bent by the index field, the ray equation) | snell (interfaces at "
                     "the isovalues, Fresnel weights)");
  render->add_option("--refraction-index", refraction_index,
                     "refraction continuous: the index TF, VALUE:N,VALUE:N,... ascending in value");
  render->add_option("--refraction-indices", refraction_indices,
                     "refraction snell: N0,N1,... the index below, between and above the isovalues");
  render->add_option("--refraction-depth", refraction_depth,
                     "refraction snell: interface events where both branches are followed (0-16, default 6)");
  std::string estimator, max_depth, time_limit, target_error, error_out, exposure, phase, g1, g2, hg_weight,
      emission_scale, light_sampling;
  render->add_option("--estimator", estimator,
                     "emission (emission-absorption, local models) | path (unbiased path tracer, survey eq. 5-6) | "
                     "single (shadowed single scattering)");
  render->add_option("--max-depth", max_depth, "path: most scattering events per path (default 64)");
  render->add_option("--time-limit", time_limit, "path, single: stop at the pass that crosses S seconds");
  render->add_option("--target-error", target_error,
                     "path, single: stop once the RMS over pixels of the standard error of the mean is <= E");
  render->add_option("--error-out", error_out, "path, single: write the standard-error image here");
  render->add_option("--exposure", exposure, "path, single: scale of the developed image");
  render->add_option("--phase", phase,
                     "path, single: isotropic | hg | schlick | rayleigh | lambert-sphere | double-hg");
  render->add_option("--g1", g1, "double-hg: first lobe's g");
  render->add_option("--g2", g2, "double-hg: second lobe's g");
  render->add_option("--hg-weight", hg_weight, "double-hg: first lobe's weight");
  render->add_option("--emission-scale", emission_scale, "path, single: scale of the TF's emission");
  render->add_option("--light-sampling", light_sampling, "path: mis | nee | phase");
  render->add_option("--step", step, "step in world units");
  render->add_option("--size", size, "WxH");
  render->add_option("--background", background, "R,G,B (linear)");
  render->add_option("--samples", samples, "samples per pixel");
  render->add_option("--seed", seed, "jitter seed");
  render->add_option("--threads", threads, "threads (0: all)");
  render->add_option("--classify", classify, "post | pre");
  render->add_option("--interpolation", interpolation, "trilinear | nearest | bspline | catmull-rom");
  render->add_option("--order", order, "front-to-back | back-to-front");
  render->add_option("--ert", ert, "early ray termination threshold on T (0: off)");
  render->add_flag("--no-jitter", no_jitter, "sample every ray from its box entry");
  render->add_flag("--no-skip", no_skip, "disable empty-space skipping");
  render->add_flag("--no-simd", no_simd, "use the scalar kernel only (for comparison)");
  render->add_flag("--stats", stats, "print one JSON line: seconds, samples, samples_per_second");
  render->add_option("--repeat", repeat, "render N frames (for timing); --stats reports the median and the first")
      ->check(CLI::Range(1, 1000));
  render->add_flag("--quiet", quiet, "no progress bar");
  render->add_option("-o,--output", output, "output image (.png, .pfm, .exr)");

  auto* info = app.add_subcommand("info", "describe a volume file");
  std::string info_path;
  info->add_option("file", info_path, "volume file")->required();

  auto* tf_cmd = app.add_subcommand("tf", "transfer-function tools");
  tf_cmd->require_subcommand(1);
  auto* tf_auto_cmd =
      tf_cmd->add_subcommand("auto", "Kindlmann-Durkin semi-automatic boundary TF from the histogram volume");
  std::string tf_in, tf_out, tf_plot;
  optivol::TfAutoOptions tf_opts;
  tf_auto_cmd->add_option("file", tf_in, "grid volume file")->required();
  tf_auto_cmd->add_option("-o,--output", tf_out, "TF file to write (JSON)");
  tf_auto_cmd->add_option("--plot", tf_plot, "histogram plot image (.png, .pfm, .exr)");
  tf_auto_cmd->add_option("--bins", tf_opts.bins, "histogram bins per axis (8-512)");
  tf_auto_cmd->add_option("--width", tf_opts.width, "boundary emphasis half-width, world units (0: sigma)");
  tf_auto_cmd->add_option("--opacity", tf_opts.alpha_max, "peak opacity per smallest spacing, in (0, 1)");
  tf_auto_cmd->add_option("--min-gradient", tf_opts.min_gradient, "no opacity below this mean gradient (0: 5% of max)");

  auto* help = app.add_subcommand("help", "print the declared parameters of a component");
  std::string help_name;
  help->add_option("component", help_name, "component name (none: list them)");

  app.add_subcommand("formats", "list the file formats this build reads and writes");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  try {
    if (info->parsed()) return cmd_info(info_path);
    if (tf_auto_cmd->parsed()) return cmd_tf_auto(tf_in, tf_out, tf_plot, tf_opts);
    if (help->parsed()) {
      std::cout << optivol::help_text(help_name);
      return 0;
    }
    if (app.got_subcommand("formats")) return cmd_formats();

    optivol::SceneInput in;
    in.path = scene_path;
    auto set = [&](const char* key, const char* flag, nlohmann::json v) {
      in.overrides[key] = std::move(v);
      in.override_origin[key] = flag;
    };
    auto number = [&](const std::string& s, const char* flag) { return parse_floats(s, ',', 1, flag)[0]; };
    auto integer = [&](const std::string& s, const char* flag) {
      return optivol::parse_integer(s, std::string("command line (") + flag + ")");
    };
    if (!volume.empty()) set("volume", "--volume", volume);
    if (!tf.empty()) set("tf", "--tf", tf);
    if (!tf_unit.empty()) set("tf_unit_distance", "--tf-unit-distance", number(tf_unit, "--tf-unit-distance"));
    if (!camera.empty()) set("camera", "--camera", camera);
    if (!scheme.empty()) set("scheme", "--scheme", scheme);
    if (!step.empty()) set("step", "--step", number(step, "--step"));
    if (!size.empty()) {
      const auto x = size.find('x');
      if (x == std::string::npos) fail("command line (--size)", "expected WxH, got '" + size + "'");
      set("size", "--size", {integer(size.substr(0, x), "--size"), integer(size.substr(x + 1), "--size")});
    }
    if (!background.empty()) {
      const auto b = parse_floats(background, ',', 3, "--background");
      set("background", "--background", {b[0], b[1], b[2]});
    }
    if (!samples.empty()) set("samples", "--samples", integer(samples, "--samples"));
    if (!seed.empty()) set("seed", "--seed", integer(seed, "--seed"));
    if (!threads.empty()) set("threads", "--threads", integer(threads, "--threads"));
    if (!classify.empty()) set("classify", "--classify", classify);
    if (!interpolation.empty()) set("interpolation", "--interpolation", interpolation);
    if (!order.empty()) set("order", "--order", order);
    if (!ert.empty()) set("ert_threshold", "--ert", number(ert, "--ert"));
    if (shadows) set("shadows", "--shadows", true);
    if (no_jitter) set("jitter", "--no-jitter", false);
    if (no_skip) set("empty_space_skipping", "--no-skip", false);
    if (no_simd) set("simd", "--no-simd", false);
    if (!output.empty()) set("output", "-o", output);
    if (!field.empty()) set("field", "--field", field);
    if (!shading.empty()) set("shading", "--shading", shading);
    if (!gradient.empty()) set("gradient", "--gradient", gradient);
    if (!gradient_storage.empty()) set("gradient_storage", "--gradient-storage", gradient_storage);
    if (!kd.empty()) set("kd", "--kd", number(kd, "--kd"));
    if (!tf2d.empty()) set("tf2d", "--tf2d", tf2d);
    if (!brdf_src.empty()) set("brdf", "--brdf", brdf_src);
    if (!environment.empty()) set("environment", "--environment", environment);
    if (!environment_intensity.empty())
      set("environment_intensity", "--environment-intensity", number(environment_intensity, "--environment-intensity"));
    if (!lighting_tf.empty()) set("lighting_tf", "--lighting-tf", lighting_tf);
    if (!vicinity_radius.empty())
      set("vicinity_radius", "--vicinity-radius", integer(vicinity_radius, "--vicinity-radius"));
    if (!silhouette.empty()) set("silhouette", "--silhouette", number(silhouette, "--silhouette"));
    if (!silhouette_exponent.empty())
      set("silhouette_exponent", "--silhouette-exponent", number(silhouette_exponent, "--silhouette-exponent"));
    if (!btdf_src.empty()) set("btdf", "--btdf", btdf_src);
    if (!brdf_samples.empty()) set("brdf_samples", "--brdf-samples", integer(brdf_samples, "--brdf-samples"));
    if (!layer_tau.empty()) set("layer_tau", "--layer-tau", number(layer_tau, "--layer-tau"));
    if (!kt.empty()) set("kt", "--kt", number(kt, "--kt"));
    if (!presence.empty()) set("presence", "--presence", presence);
    if (!presence_value.empty()) set("presence_value", "--presence-value", number(presence_value, "--presence-value"));
    if (!presence_width.empty()) set("presence_width", "--presence-width", number(presence_width, "--presence-width"));
    if (!presence_gradient.empty())
      set("presence_gradient", "--presence-gradient", number(presence_gradient, "--presence-gradient"));
    if (presence_opacity) set("presence_opacity", "--presence-opacity", true);
    if (!ks.empty()) set("ks", "--ks", number(ks, "--ks"));
    if (!shininess.empty()) set("shininess", "--shininess", number(shininess, "--shininess"));
    if (!glow.empty()) set("glow", "--glow", number(glow, "--glow"));
    if (!microfacet.empty()) set("microfacet", "--microfacet", microfacet);
    if (!roughness.empty()) set("roughness", "--roughness", number(roughness, "--roughness"));
    if (!f0.empty()) set("f0", "--f0", number(f0, "--f0"));
    if (!g_aniso.empty()) set("g", "--g", number(g_aniso, "--g"));
    if (!lights.empty()) set("lights", "--light", lights);
    if (!method.empty()) set("method", "--method", method);
    if (!gauss_points.empty()) set("gauss_points", "--gauss-points", integer(gauss_points, "--gauss-points"));
    if (!preint_size.empty()) set("preint_size", "--preint-size", integer(preint_size, "--preint-size"));
    if (!preint_lengths.empty()) set("preint_lengths", "--preint-lengths", integer(preint_lengths, "--preint-lengths"));
    if (!iso_opacity.empty()) set("iso_opacity", "--iso-opacity", number(iso_opacity, "--iso-opacity"));
    if (!refraction.empty()) set("refraction", "--refraction", refraction);
    if (!refraction_depth.empty())
      set("refraction_depth", "--refraction-depth", integer(refraction_depth, "--refraction-depth"));
    if (!refraction_indices.empty()) {
      const size_t n = size_t(std::count(refraction_indices.begin(), refraction_indices.end(), ',')) + 1;
      nlohmann::json a = nlohmann::json::array();
      for (float v : parse_floats(refraction_indices, ',', n, "--refraction-indices")) a.push_back(v);
      set("refraction_indices", "--refraction-indices", a);
    }
    if (!refraction_index.empty()) {
      // VALUE:N pairs, comma-separated.
      nlohmann::json a = nlohmann::json::array();
      size_t start = 0;
      while (start <= refraction_index.size()) {
        const size_t end = std::min(refraction_index.find(',', start), refraction_index.size());
        const auto p = parse_floats(refraction_index.substr(start, end - start), ':', 2, "--refraction-index");
        a.push_back({p[0], p[1]});
        start = end + 1;
      }
      set("refraction_index", "--refraction-index", a);
    }
    if (!estimator.empty()) set("estimator", "--estimator", estimator);
    if (!max_depth.empty()) set("max_depth", "--max-depth", integer(max_depth, "--max-depth"));
    if (!time_limit.empty()) set("time_limit", "--time-limit", number(time_limit, "--time-limit"));
    if (!target_error.empty()) set("target_error", "--target-error", number(target_error, "--target-error"));
    if (!exposure.empty()) set("exposure", "--exposure", number(exposure, "--exposure"));
    if (!phase.empty()) set("phase", "--phase", phase);
    if (!g1.empty()) set("g1", "--g1", number(g1, "--g1"));
    if (!g2.empty()) set("g2", "--g2", number(g2, "--g2"));
    if (!hg_weight.empty()) set("hg_weight", "--hg-weight", number(hg_weight, "--hg-weight"));
    if (!emission_scale.empty()) set("emission_scale", "--emission-scale", number(emission_scale, "--emission-scale"));
    if (!light_sampling.empty()) set("light_sampling", "--light-sampling", light_sampling);
    if (!iso.empty()) {
      const size_t n = size_t(std::count(iso.begin(), iso.end(), ',')) + 1;
      nlohmann::json a = nlohmann::json::array();
      for (float v : parse_floats(iso, ',', n, "--iso")) a.push_back(v);
      set("isovalues", "--iso", a);
    }

    optivol::Scene s = optivol::load_scene(in);
    if (s.output.empty()) fail("command line", "no output image given (-o OUT.png or key 'output')");
    // Check the output format before spending time on the render.
    optivol::FormatRegistry::instance().image_format_for(s.output);
    s.options.progress = !quiet;
    if (!error_out.empty()) {
      if (s.options.estimator == "emission")
        fail("command line (--error-out)", "the standard-error image comes from the path and single estimators");
      optivol::FormatRegistry::instance().image_format_for(error_out);
      s.options.error_image = true;
    }
    // One renderer for all frames: per-volume preparation (macrocell ranges;
    // for meshes the tet records and the boundary BVH) is done once, as an
    // interactive viewer would.
    optivol::RenderStats st;
    std::vector<double> times;
    optivol::Image img;
    double setup = 0;
    std::string extra_stats;
    if (s.mesh) {
      const optivol::MeshRenderer renderer(s.mesh, s.options.threads);
      setup = renderer.setup_seconds();
      char buf[256];
      std::snprintf(buf, sizeof buf,
                    ", \"tets\": %zu, \"adjacency_seconds\": %.6f, \"render_bytes\": %zu, \"bytes_per_tet\": %.1f",
                    s.mesh->tets.size(), s.mesh->finalize_seconds(), renderer.bytes(),
                    double(renderer.bytes()) / double(s.mesh->tets.size()));
      extra_stats = buf;
      for (int i = 0; i < repeat; ++i) {
        renderer.render_into(img, s.tf, s.camera, s.options, &st);
        times.push_back(st.seconds);
      }
    } else {
      const optivol::GridRenderer renderer(s.volume, s.options.threads);
      double gradient_seconds = 0;
      for (int i = 0; i < repeat; ++i) {
        renderer.render_into(img, s.tf, s.camera, s.options, &st);
        times.push_back(st.seconds);
        gradient_seconds += st.gradient_seconds;
      }
      if (s.options.shading != "none" || s.options.tf2d || s.options.presence != "none") {
        char buf[160];
        std::snprintf(buf, sizeof buf, ", \"gradient_bytes\": %llu, \"gradient_seconds\": %.6f",
                      (unsigned long long)st.gradient_bytes, gradient_seconds);
        extra_stats = buf;
      }
    }
    optivol::write_image(img, s.output);
    if (st.error_image) optivol::write_image(*st.error_image, error_out);
    if (s.options.estimator != "emission") {
      char buf[200];
      std::snprintf(buf, sizeof buf, ", \"samples_per_pixel\": %d, \"std_error\": %.6g, \"non_finite\": %llu",
                    st.samples_per_pixel, st.std_error, (unsigned long long)st.non_finite);
      extra_stats += buf;
    } else {
      extra_stats += ", \"samples_per_pixel\": " + std::to_string(img.samples_per_pixel);
    }
    if (stats) {
      std::vector<double> sorted = times;
      std::sort(sorted.begin(), sorted.end());
      const double median = sorted[sorted.size() / 2];
      std::printf(
          "{\"seconds\": %.6f, \"first_seconds\": %.6f, \"setup_seconds\": %.6f, \"frames\": %d, "
          "\"samples\": %llu, \"rays\": %llu, \"samples_per_second\": %.6g, \"rays_per_second\": %.6g%s}\n",
          median, times.front(), setup, repeat, (unsigned long long)st.samples, (unsigned long long)st.rays,
          median > 0 ? double(st.samples) / median : 0.0, median > 0 ? double(st.rays) / median : 0.0,
          extra_stats.c_str());
    }
    return 0;
  } catch (const optivol::Error& e) {
    std::fprintf(stderr, "optivol: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "optivol: error: %s\n", e.what());
    return 1;
  }
}
