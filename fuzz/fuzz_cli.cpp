// The command line's flags (scene/params.cpp flag_value: numbers, vectors,
// lists, pairs, sizes, inline JSON; then the keys' own parsers, such as the
// lights' "point:x,y,z:I"): the first byte picks a flag of 'optivol help
// render', the rest is its text, given over a valid scene.
#include <vector>

#include "fuzz.h"
#include "optivol/scene/params.h"
#include "optivol/scene/scene.h"
#include "scene_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace optivol;
  if (size < 1) return 0;
  static const std::vector<const ParamSpec*> flags = [] {
    std::vector<const ParamSpec*> v;
    for (const ParamSpec& p : find_component("render")->params)
      if (!p.flag.empty() && p.type != ParamType::Bool) v.push_back(&p);
    return v;
  }();
  const ParamSpec& p = *flags[data[0] % flags.size()];
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  if (text.empty()) return 0;  // the CLI skips a flag given no text (apps/optivol/main.cpp)
  const std::string flag = p.flag.substr(0, p.flag.find(','));
  // A path's errors name the file (after a prefix such as "merl:").
  std::string named = one_line(text);
  if (!p.path_prefix.empty() && text.rfind(p.path_prefix, 0) == 0) named = one_line(text.substr(p.path_prefix.size()));
  return fuzz::run(
      {"command line", fuzz::kDir, named},
      [&] {
        fuzz::put_scene_files();
        set_memory_file(fuzz::path("scene.json"), R"({"volume": "v.nrrd", "tf": "tf.json"})");
        SceneInput in;
        in.path = fuzz::path("scene.json");
        if (p.type == ParamType::Paths)
          in.overrides[p.name] = text;  // one value (a list is the DICOM reader's, not built here)
        else if (p.type == ParamType::Array && p.list == ParamSpec::ListForm::Repeated)
          in.overrides[p.name] = nlohmann::json::array({text});
        else
          in.overrides[p.name] = flag_value(p, text, flag);
        in.override_origin[p.name] = flag;
        (void)load_scene(in);
      },
      "/");
}
