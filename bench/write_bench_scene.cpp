// Writes the blob volume (bench_scenes.h; 128^3 unless N is given) as
// blobsN.raw + blobsN.json and its TF and camera as JSON, so that optivol's CLI
// and VTK render the very same scene in bench/compare_vtk.py (and, at N = 65,
// tetrahedralized, in bench/compare_vtk_mesh.py).
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "bench_scenes.h"

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::fprintf(stderr, "usage: %s OUTDIR [N]\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  const int n = argc == 3 ? std::atoi(argv[2]) : 128;
  if (n < 2 || n > 1024) {
    std::fprintf(stderr, "N must be in [2, 1024]\n");
    return 2;
  }
  const auto v = optivol::bench::blob_volume(n);
  const std::string name = "blobs" + std::to_string(n);
  std::ofstream(dir + "/" + name + ".raw", std::ios::binary)
      .write(static_cast<const char*>(v->data()), std::streamsize(v->sample_count() * sizeof(float)));
  const float h = 1.0f / float(n - 1);
  std::ofstream(dir + "/" + name + ".json")
      << "{\"file\": \"" << name << ".raw\", \"dims\": [" << n << ", " << n << ", " << n << "], \"spacing\": [" << h
      << ", " << h << ", " << h << "], \"dtype\": \"float32\"}\n";
  std::ofstream tf(dir + "/blobs_tf.json");
  tf << "{\"points\": [";
  const auto tfo = optivol::bench::blob_tf();
  const auto& pts = tfo.points();
  for (size_t i = 0; i < pts.size(); ++i)
    tf << (i ? ", " : "") << "[" << pts[i].value << ", " << pts[i].r << ", " << pts[i].g << ", " << pts[i].b << ", "
       << pts[i].tau << "]";
  tf << "]}\n";
  const auto c = optivol::bench::blob_camera();
  std::ofstream(dir + "/blobs_camera.json")
      << "{\"position\": [" << c.position.x << ", " << c.position.y << ", " << c.position.z << "], \"focal_point\": ["
      << c.focal_point.x << ", " << c.focal_point.y << ", " << c.focal_point.z << "], \"view_up\": [" << c.view_up.x
      << ", " << c.view_up.y << ", " << c.view_up.z << "], \"view_angle\": " << c.view_angle << "}\n";
  return 0;
}
