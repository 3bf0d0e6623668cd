// Writes the 128^3 blob volume (bench_scenes.h) as blobs128.raw + blobs128.json
// and its TF and camera as JSON, so that optivol's CLI and VTK render the very
// same scene in bench/compare_vtk.py.
#include <cstdio>
#include <fstream>
#include <string>

#include "bench_scenes.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTDIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  const auto v = optivol::bench::blob_volume(128);
  std::ofstream(dir + "/blobs128.raw", std::ios::binary)
      .write(static_cast<const char*>(v->data()), std::streamsize(v->sample_count() * sizeof(float)));
  const float h = 1.0f / 127.0f;
  std::ofstream(dir + "/blobs128.json") << "{\"file\": \"blobs128.raw\", \"dims\": [128, 128, 128], \"spacing\": [" << h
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
