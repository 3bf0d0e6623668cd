// Camera objects (scene/scene.cpp, 'optivol help camera').
#include <nlohmann/json.hpp>

#include "fuzz.h"
#include "optivol/scene/scene.h"
#include "optivol/util/params.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace optivol;
  const std::string text(reinterpret_cast<const char*>(data), size);
  return fuzz::run({"fuzz-camera"}, [&] {
    const nlohmann::json j = parse_json(text, "fuzz-camera");  // as the scene loader reads a camera file
    const Camera base = frame_box({Vec3(0, 0, 0), Vec3(1, 2, 3)});
    const Camera c = parse_camera(j, base, "fuzz-camera");
    (void)c.view("fuzz-camera");
  });
}
