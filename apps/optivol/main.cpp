// optivol command-line tool: render, info, tf auto, help, formats.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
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
#include "optivol/util/interrupt.h"

namespace {

using optivol::fail;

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

int cmd_info_sparse(const std::string& path, const optivol::VolumeReadOptions& ro) {
  const auto v = optivol::read_sparse(path, ro);
  const optivol::SparseInfo& s = v->info();
  std::printf("file:     %s (%s)\n", path.c_str(), s.format.c_str());
  std::printf("grids:    %s\n", s.grids.c_str());
  std::printf("grid:     %s (float)\n", s.grid.c_str());
  if (s.empty())
    std::printf("voxels:   none active\n");
  else
    std::printf("voxels:   %llu active in [%d, %d] x [%d, %d] x [%d, %d] (index)\n",
                (unsigned long long)s.active_voxels, s.lo[0], s.hi[0], s.lo[1], s.hi[1], s.lo[2], s.hi[2]);
  std::printf("tree:     %llu leaves (8^3), %llu lower and %llu upper nodes, %llu root tiles, %llu value tiles\n",
              (unsigned long long)s.leaves, (unsigned long long)s.lower_nodes, (unsigned long long)s.upper_nodes,
              (unsigned long long)s.root_tiles, (unsigned long long)s.tiles);
  const optivol::Affine3& a = s.index_to_world;
  for (int r = 0; r < 3; ++r)
    std::printf("%s[%10.6g %10.6g %10.6g %12.6g ]\n", r == 0 ? "affine:   " : "          ", a.m[3 * r] + 0.0f,
                a.m[3 * r + 1] + 0.0f, a.m[3 * r + 2] + 0.0f, a.t[r] + 0.0f);  // (+ 0: no "-0")
  const auto b = s.world_bounds();
  std::printf("bounds:   [%g, %g] x [%g, %g] x [%g, %g] (the active box grown by one voxel)\n", b.lo.x, b.hi.x, b.lo.y,
              b.hi.y, b.lo.z, b.hi.z);
  std::printf("range:    %g .. %g (background %g)\n", s.value_min, s.value_max, s.background);
  std::printf("memory:   %.3f MB sparse, against %.3f MB as a dense float32 grid (%.2f %%)\n", double(s.bytes) / 1e6,
              double(s.dense_bytes) / 1e6, s.dense_bytes ? 100.0 * double(s.bytes) / double(s.dense_bytes) : 0.0);
  return 0;
}

int cmd_info(const std::vector<std::string>& paths, const std::string& world_name, const std::string& series,
             const std::string& field) {
  // Several files: the images of one DICOM series.
  const std::string path =
      paths.size() == 1 ? paths.front() : paths.front() + " (and " + std::to_string(paths.size() - 1) + " more)";
  if (paths.size() == 1 && optivol::is_mesh_file(path)) return cmd_info_mesh(path);
  const optivol::WorldFrame world = optivol::parse_world_frame(world_name, "--world");
  optivol::VolumeReadOptions ro;
  ro.series = series;
  ro.field = field;
  if (paths.size() == 1 && optivol::is_sparse_file(path)) {
    ro.world = world;
    return cmd_info_sparse(path, ro);
  }
  const auto file = optivol::read_volume(paths, ro);
  const optivol::AnatomicalFrame declared = file->geometry().frame;
  auto v = file;
  v->place_in(world);
  const auto& g = v->geometry();
  std::printf("file:     %s\n", path.c_str());
  std::printf("dims:     %lld x %lld x %lld (%zu samples)\n", (long long)g.dims[0], (long long)g.dims[1],
              (long long)g.dims[2], v->sample_count());
  std::printf("spacing:  %g %g %g\n", g.spacing.x, g.spacing.y, g.spacing.z);
  std::printf("origin:   %g %g %g\n", g.origin.x, g.origin.y, g.origin.z);
  // The world frame: what the file declares, and what the coordinates here are in.
  if (world == optivol::WorldFrame::Index)
    std::printf("world:    index (sample (i, j, k) at (i, j, k))\n");
  else if (declared == optivol::AnatomicalFrame::None)
    std::printf("world:    the file's own coordinates (no anatomical frame declared)\n");
  else
    std::printf("world:    %s (the file's anatomy, in millimetres)\n", optivol::frame_name(g.frame));
  const optivol::Affine3 a = g.index_to_world();
  for (int r = 0; r < 3; ++r)
    std::printf("%s[%10.6g %10.6g %10.6g %12.6g ]\n", r == 0 ? "affine:   " : "          ", a.m[3 * r] + 0.0f,
                a.m[3 * r + 1] + 0.0f, a.m[3 * r + 2] + 0.0f, a.t[r] + 0.0f);  // (+ 0: no "-0")
  std::printf("axes:     %s (where index axes i, j, k point)\n", optivol::orientation_code(g).c_str());
  const auto b = g.world_bounds();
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
  std::printf("sparse volume formats:\n");
  for (const auto& f : r.sparse_formats()) {
    std::string ext;
    for (const auto& e : f.extensions) ext += (ext.empty() ? "" : " ") + e;
    std::printf("  %-11s %-18s %s\n", f.name.c_str(), ext.c_str(), f.description.c_str());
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
  std::string scene_path, error_out;
  int repeat = 1;
  bool stats = false, quiet = false;
  render->add_option("scene", scene_path, "scene file (JSON); flags override its keys")->check(CLI::ExistingFile);
  // Every scene key's flag comes from its declaration (scene/params.cpp, 'optivol help render').
  const optivol::ComponentSpec& render_spec = *optivol::find_component("render");
  std::map<std::string, std::string> flag_text;
  std::map<std::string, std::vector<std::string>> flag_list;
  std::map<std::string, bool> flag_set;
  for (const optivol::ParamSpec& p : render_spec.params) {
    if (p.flag.empty()) continue;
    std::string doc = p.doc;
    if (!p.choices.empty()) {
      doc += " [";
      for (size_t i = 0; i < p.choices.size(); ++i) doc += (i ? "|" : "") + p.choices[i];
      doc += "]";
    }
    if (p.type == optivol::ParamType::Bool)
      render->add_flag(p.flag, flag_set[p.name], doc);
    else if (p.type == optivol::ParamType::Array && p.list == optivol::ParamSpec::ListForm::Repeated)
      render->add_option(p.flag, flag_list[p.name], doc + " (repeat the flag for several)");
    else if (p.type == optivol::ParamType::Paths)
      render->add_option(p.flag, flag_list[p.name], doc)->expected(1, CLI::detail::expected_max_vector_size);
    else
      render->add_option(p.flag, flag_text[p.name], doc);
  }
  render->add_option("--error-out", error_out,
                     "write the standard-error image of the mean here (the film's, render/film.h)");
  render->add_flag("--stats", stats, "print one JSON line: seconds, samples, samples_per_second");
  render->add_option("--repeat", repeat, "render N frames (for timing); --stats reports the median and the first")
      ->check(CLI::Range(1, 1000));
  render->add_flag("--quiet", quiet, "no progress bar");

  auto* info = app.add_subcommand("info", "describe a volume file");
  std::vector<std::string> info_path;
  info->add_option("file", info_path, "volume file, a DICOM folder, or the DICOM files of one series")->required();
  std::string info_world = "ras";
  info->add_option("--world", info_world, "world frame of the reported placement: ras, lps or index")
      ->check(CLI::IsMember({"ras", "lps", "index"}));
  std::string info_series, info_field;
  info->add_option("--series", info_series, "DICOM: the SeriesInstanceUID to describe, in a folder of several");
  info->add_option("--field", info_field, "VTK volume files: the point array (NAME, NAME:N, NAME:magnitude)");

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

  // The memory limit, for the subcommands that read volumes.
  std::string memory_limit;
  for (CLI::App* c : {render, info, tf_auto_cmd})
    c->add_option("--memory-limit", memory_limit,
                  "the bytes that volumes and the tables derived from them (float copies, gradients, "
                  "pre-classification) may hold together: 8G, 512M, 75% (default 75% of this machine's memory); "
                  "what would pass it is refused before it is allocated");
  double reader_timeout = 0;
  for (CLI::App* c : {render, info, tf_auto_cmd})
    c->add_option("--reader-timeout", reader_timeout,
                  "seconds a reader's library process (DICOM: GDCM) may go without answering before it is "
                  "taken as hung and stopped, failing naming the file (default 0: 60 s plus 1 s per MiB of the "
                  "file)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  try {
    if (!memory_limit.empty())
      optivol::set_memory_limit(optivol::parse_memory_size(memory_limit, "command line (--memory-limit)"));
    optivol::set_reader_timeout(reader_timeout, "command line (--reader-timeout)");
    if (info->parsed()) return cmd_info(info_path, info_world, info_series, info_field);
    if (tf_auto_cmd->parsed()) return cmd_tf_auto(tf_in, tf_out, tf_plot, tf_opts);
    if (help->parsed()) {
      std::cout << optivol::help_text(help_name);
      return 0;
    }
    if (app.got_subcommand("formats")) return cmd_formats();

    // Ctrl-C or SIGTERM: the render stops at whole tiles (util/interrupt.h),
    // and below the image of a progressive render's last complete pass is
    // written, or nothing.
    optivol::install_interrupt_handlers();
    optivol::SceneInput in;
    in.path = scene_path;
    auto set = [&](const char* key, const char* flag, nlohmann::json v) {
      in.overrides[key] = std::move(v);
      in.override_origin[key] = flag;
    };
    // Each given flag becomes its key's JSON value, typed by the declaration;
    // the scene loader then validates it like a scene file's.
    for (const optivol::ParamSpec& p : render_spec.params) {
      if (p.flag.empty()) continue;
      const std::string flag = p.flag.substr(0, p.flag.find(','));
      using T = optivol::ParamType;
      if (p.type == T::Bool) {
        if (flag_set[p.name]) set(p.name.c_str(), flag.c_str(), flag.rfind("--no-", 0) != 0);
        continue;
      }
      if (p.type == T::Array && p.list == optivol::ParamSpec::ListForm::Repeated) {
        if (!flag_list[p.name].empty()) set(p.name.c_str(), flag.c_str(), flag_list[p.name]);
        continue;
      }
      if (p.type == T::Paths) {
        const auto& l = flag_list[p.name];
        if (l.size() == 1)
          set(p.name.c_str(), flag.c_str(), l.front());
        else if (!l.empty())
          set(p.name.c_str(), flag.c_str(), l);
        continue;
      }
      const std::string& t = flag_text[p.name];
      if (t.empty()) continue;
      set(p.name.c_str(), flag.c_str(), optivol::flag_value(p, t, flag));
    }

    optivol::Scene s = optivol::load_scene(in);
    if (s.output.empty()) fail("command line", "no output image given (-o OUT.png or key 'output')");
    // Check the output format before spending time on the render.
    optivol::FormatRegistry::instance().image_format_for(s.output);
    s.options.progress = !quiet;
    if (!error_out.empty()) {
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
      for (int i = 0; i < repeat && !optivol::interrupted(); ++i) {
        renderer.render_into(img, s.tf, s.camera, s.options, &st);
        times.push_back(st.seconds);
      }
    } else if (s.sparse) {
      const auto renderer = s.sparse->renderer(s.options.threads);
      setup = renderer->setup_seconds();
      const optivol::SparseInfo& si = s.sparse->info();
      char buf[320];
      std::snprintf(buf, sizeof buf,
                    ", \"sparse_bytes\": %llu, \"dense_bytes\": %llu, \"active_voxels\": %llu, \"leaves\": %llu",
                    (unsigned long long)si.bytes, (unsigned long long)si.dense_bytes,
                    (unsigned long long)si.active_voxels, (unsigned long long)si.leaves);
      extra_stats = buf;
      for (int i = 0; i < repeat && !optivol::interrupted(); ++i) {
        renderer->render_into(img, s.tf, s.camera, s.options, &st);
        times.push_back(st.seconds);
      }
    } else {
      const optivol::GridRenderer renderer(s.volume, s.options.threads);
      setup = renderer.setup_seconds();
      double gradient_seconds = 0, empty_seconds = 0;
      unsigned empty_builds = 0;
      for (int i = 0; i < repeat && !optivol::interrupted(); ++i) {
        renderer.render_into(img, s.tf, s.camera, s.options, &st);
        times.push_back(st.seconds);
        gradient_seconds += st.gradient_seconds;
        empty_builds += st.empty_space_builds;
        empty_seconds += st.empty_space_seconds;
      }
      {
        // The per-TF empty-space masks: built once per TF, not per frame;
        // the pixels they let the frame cull (the last frame's).
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      ", \"empty_space_builds\": %u, \"empty_space_seconds\": %.6f, \"culled_pixels\": %llu",
                      empty_builds, empty_seconds, static_cast<unsigned long long>(st.culled_pixels));
        extra_stats += buf;
      }
      if (s.options.shading != optivol::ShadingChoice::None || s.options.tf2d ||
          s.options.presence != optivol::PresenceKind::None) {
        char buf[160];
        std::snprintf(buf, sizeof buf, ", \"gradient_bytes\": %llu, \"gradient_seconds\": %.6f",
                      (unsigned long long)st.gradient_bytes, gradient_seconds);
        extra_stats += buf;
      }
    }
    if (const int sig = optivol::interrupt_signal()) {
      const char* name = sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "a signal";
      if (img.samples_per_pixel > 0 && img.std_error >= 0) {
        // A progressive render (the film's passes): its last complete pass.
        optivol::write_image(img, s.output);
        std::fprintf(stderr, "optivol: interrupted (%s): wrote %s from %d complete passes\n", name, s.output.c_str(),
                     img.samples_per_pixel);
      } else {
        std::fprintf(stderr, "optivol: interrupted (%s) before the frame was whole: nothing written\n", name);
      }
      return 128 + sig;
    }
    optivol::write_image(img, s.output);
    if (st.error_image) optivol::write_image(*st.error_image, error_out);
    {
      // Every estimator renders through the film (render/film.h); the error
      // is known where the film kept the variance (image std_error >= 0).
      char buf[200];
      std::snprintf(buf, sizeof buf, ", \"samples_per_pixel\": %d, \"non_finite\": %llu", img.samples_per_pixel,
                    (unsigned long long)st.non_finite);
      extra_stats += buf;
      if (img.std_error >= 0) {
        std::snprintf(buf, sizeof buf, ", \"std_error\": %.6g", double(img.std_error));
        extra_stats += buf;
      }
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
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr,
                 "optivol: error: out of memory: the volume, the image or a table derived from them (a float copy, "
                 "gradients, pre-classification) did not fit; nothing was written\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "optivol: error: %s\n", e.what());
    return 1;
  }
}
