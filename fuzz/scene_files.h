// The small valid files that a fuzzed scene may name (volume "v.nrrd", mesh
// "m.msh", TF "tf.json", 2D TF "tf2d.json", camera "camera.json"), put in
// the virtual file layer for each input.
#pragma once

#include <string>

#include "fuzz.h"

namespace optivol::fuzz {
inline void put_scene_files() {
  std::string nrrd = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nspacings: 1 1 1\nencoding: raw\n\n";
  for (int i = 0; i < 8; ++i) nrrd.push_back(char(i * 30));
  set_memory_file(path("v.nrrd"), nrrd);
  set_memory_file(path("m.msh"),
                  "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n$EndNodes\n"
                  "$Elements\n1\n1 4 0 1 2 3 4\n$EndElements\n$NodeData\n1\n\"f\"\n1\n0.0\n3\n0\n1\n4\n1 0\n2 1\n3 "
                  "2\n4 3\n$EndNodeData\n");
  set_memory_file(path("tf.json"), R"({"points": [[0, 0, 0, 0, 0], [255, 1, 0.5, 0.2, 4]]})");
  set_memory_file(path("tf2d.json"),
                  R"({"primitives": [{"shape": "rectangle", "value": [10, 200], "gradient": [0, 50],)"
                  R"( "color": [1, 1, 1], "tau": 2}]})");
  set_memory_file(path("camera.json"), R"({"position": [3, 3, 3], "focal_point": [0.5, 0.5, 0.5]})");
}
}  // namespace optivol::fuzz
