// Google Benchmark: render time and samples per second of the grid renderer
// (issue 2 §6) and rays and segments per second of the mesh renderer (issue 3
// §5). Results are printed, not asserted.
//   build/release/bench/optivol_bench [--benchmark_repetitions=5]
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <fstream>

#include "bench_scenes.h"
#include "optivol/field/tetrahedralize.h"
#include "optivol/io/formats.h"
#include "optivol/render/grid_renderer.h"
#include "optivol/render/mesh_renderer.h"

using namespace optivol;

namespace {

void run(benchmark::State& state, const GridRenderer& r, const TransferFunction& tf, const Camera& cam,
         RenderOptions o) {
  RenderStats st;
  uint64_t samples = 0;
  Image img;
  // One warm-up frame outside the timing (per-TF preparation, thread pool),
  // as VTK's first frame is left out in bench/compare_vtk.py.
  r.render_into(img, tf, cam, o, &st);
  for (auto _ : state) {
    r.render_into(img, tf, cam, o, &st);
    benchmark::DoNotOptimize(img.rgba.data());
    samples += st.samples;
  }
  state.counters["samples_per_s"] = benchmark::Counter(double(samples), benchmark::Counter::kIsRate);
  state.counters["samples_per_frame"] = double(st.samples);
}

void BM_Blobs128(benchmark::State& state, std::string scheme, bool skip, float ert, bool simd = true) {
  static const GridRenderer r(bench::blob_volume(128));
  RenderOptions o;
  o.width = o.height = 512;
  o.scheme = scheme;
  o.step = 0.5f / 127.0f;  // half a voxel
  o.empty_space_skipping = skip;
  o.ert_threshold = ert;
  o.simd = simd;
  run(state, r, bench::blob_tf(), bench::blob_camera(), o);
}

// Real MRI volumes from Debian's mricron-data: ch2 (181x217x181, the demo)
// and ch2better (301x370x316, 35 M samples, the >= 256^3 case).
void BM_Mri(benchmark::State& state, std::string file, std::string tf_file, Vec3 focal, std::string classify) {
  const std::string path = std::string(OPTIVOL_SOURCE_DIR) + "/data/cache/" + file;
  if (!std::ifstream(path).good()) {
    state.SkipWithError("run scripts/fetch-data.sh first");
    return;
  }
  const GridRenderer r(read_volume(path));
  const TransferFunction tf = load_transfer_function(std::string(OPTIVOL_SOURCE_DIR) + "/scenes/tf/" + tf_file);
  Camera cam;
  cam.position = Vec3(380, 380, 160);
  cam.focal_point = focal;
  cam.view_up = Vec3(0, 0, 1);
  RenderOptions o;
  o.width = o.height = 512;
  o.classify = classify;
  run(state, r, tf, cam, o);
}

void run_mesh(benchmark::State& state, const MeshRenderer& r, const TransferFunction& tf, const Camera& cam,
              RenderOptions o) {
  RenderStats st;
  uint64_t segments = 0, rays = 0;
  Image img;
  r.render_into(img, tf, cam, o, &st);  // warm-up: per-TF empty-space region, tables
  for (auto _ : state) {
    r.render_into(img, tf, cam, o, &st);
    benchmark::DoNotOptimize(img.rgba.data());
    segments += st.samples;
    rays += st.rays;
  }
  state.counters["segments_per_s"] = benchmark::Counter(double(segments), benchmark::Counter::kIsRate);
  state.counters["rays_per_s"] = benchmark::Counter(double(rays), benchmark::Counter::kIsRate);
  state.counters["setup_s"] = r.setup_seconds() + r.mesh().finalize_seconds();
  state.counters["bytes_per_tet"] = double(r.bytes()) / double(r.mesh().tets.size());
}

// The blob field on 65^3 points, 5 tets per cell: 1,310,720 tets.
void BM_MeshBlobs65(benchmark::State& state, std::string scheme, std::string method, bool skip) {
  static const MeshRenderer r(tetrahedralize(*bench::blob_volume(65), GridSplit::Alternating5));
  RenderOptions o;
  o.width = o.height = 512;
  o.scheme = scheme;
  o.method = method;
  o.empty_space_skipping = skip;
  run_mesh(state, r, bench::blob_tf(), bench::blob_camera(), o);
}

// mayavi2's disk_out_ref.ex2: 7472 hexahedra -> 44,832 tets, temperature.
void BM_MeshDisk(benchmark::State& state, std::string scheme, std::string method) {
  const std::string path = std::string(OPTIVOL_SOURCE_DIR) + "/data/cache/disk_out_ref.ex2";
  if (!std::ifstream(path).good()) {
    state.SkipWithError("run scripts/fetch-data.sh first");
    return;
  }
  static const MeshRenderer r(read_mesh(path));
  const TransferFunction tf =
      load_transfer_function(std::string(OPTIVOL_SOURCE_DIR) + "/scenes/tf/disk-temperature.json");
  Camera cam;
  cam.position = Vec3(34, -30, 14);
  cam.focal_point = Vec3(0, 0, 0.5f);
  cam.view_up = Vec3(0, 0, 1);
  RenderOptions o;
  o.width = o.height = 512;
  o.field = "Temp";
  o.scheme = scheme;
  o.method = method;
  run_mesh(state, r, tf, cam, o);
}

}  // namespace

BENCHMARK_CAPTURE(BM_MeshBlobs65, linear, std::string("linear"), std::string("raycast"), true)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_MeshBlobs65, preintegrated, std::string("preintegrated"), std::string("raycast"), true)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_MeshBlobs65, constant, std::string("constant"), std::string("raycast"), true)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_MeshBlobs65, linear_no_skip, std::string("linear"), std::string("raycast"), false)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_MeshBlobs65, linear_projected, std::string("linear"), std::string("projected"), true)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_MeshDisk, linear, std::string("linear"), std::string("raycast"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_MeshDisk, linear_projected, std::string("linear"), std::string("projected"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Blobs128, exact, std::string("exact"), true, 1e-3f)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Blobs128, riemann, std::string("riemann"), true, 1e-3f)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Blobs128, exact_no_skip, std::string("exact"), false, 1e-3f)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Blobs128, exact_scalar, std::string("exact"), true, 1e-3f, false)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Blobs128, exact_no_skip_no_ert, std::string("exact"), false, 0.0f)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Mri, ch2_post, std::string("ch2.nii.gz"), std::string("mri-head.json"), Vec3(0, -17, 19),
                  std::string("post"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Mri, ch2better_post, std::string("ch2better.nii.gz"), std::string("mri-head-ch2better.json"),
                  Vec3(0, -15, 9), std::string("post"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Mri, ch2better_pre, std::string("ch2better.nii.gz"), std::string("mri-head-ch2better.json"),
                  Vec3(0, -15, 9), std::string("pre"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK_MAIN();
