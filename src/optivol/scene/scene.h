// Scene description: the scene file's keys merged with command-line overrides,
// validated against the declared parameters, then built into the host objects.
#pragma once

#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "optivol/field/sparse_volume.h"
#include "optivol/field/tet_mesh.h"
#include "optivol/field/volume.h"
#include "optivol/optics/transfer_function.h"
#include "optivol/optics/transfer_function_2d.h"
#include "optivol/render.h"
#include "optivol/render/camera.h"

namespace optivol {

struct Scene {
  std::shared_ptr<Volume> volume;        // a regular grid, or
  std::shared_ptr<TetMesh> mesh;         // a tetrahedral mesh, or
  std::shared_ptr<SparseVolume> sparse;  // a sparse grid (OpenVDB, NanoVDB; exactly one is set)
  TransferFunction tf;
  Camera camera;
  RenderOptions options;
  std::string output;
};

struct SceneInput {
  std::string path;                                     // scene file, may be empty
  nlohmann::json overrides = nlohmann::json::object();  // key -> value from flags
  std::map<std::string, std::string> override_origin;   // key -> "--flag"
};

// Reads and validates everything; throws optivol::Error naming the file/flag and key.
Scene load_scene(const SceneInput& in);

// Bounds of the scene's volume or mesh.
Bbox scene_bounds(const Scene& s);

// A camera framing the whole box from -y with +z up (used when none is given).
Camera frame_box(const Bbox& box, float view_angle = 30.0f);

// Parses a camera object (keys of 'optivol help camera'); missing keys come from `base`.
Camera parse_camera(const nlohmann::json& j, const Camera& base, const std::string& source);

}  // namespace optivol
