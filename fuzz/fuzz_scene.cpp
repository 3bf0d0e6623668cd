// Scene files (scene/scene.cpp): every key validated against its
// declaration (scene/params.cpp) and assigned, the files they name read
// (scene_files.h gives a volume, a mesh, TFs and a camera to name).
#include "fuzz.h"
#include "optivol/scene/scene.h"
#include "scene_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace optivol;
  // An absolute path in the scene is named as it is (a message that starts
  // with "/").
  return fuzz::run(
      {fuzz::kDir},
      [&] {
        fuzz::put_scene_files();
        set_memory_file(fuzz::path("scene.json"), std::string(reinterpret_cast<const char*>(data), size));
        SceneInput in;
        in.path = fuzz::path("scene.json");
        (void)load_scene(in);
      },
      "/");
}
