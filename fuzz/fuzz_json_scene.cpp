// libFuzzer target: Candela's JSON scene description (docs/SCENE_FORMAT.md). The input is the .json
// text, optionally followed by "\n--- include.obj ---\n" and an OBJ file it may include (the seeds'
// "include" entries name "include.obj").
#include "fuzz_common.h"
#include "scene/loaders.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace candela;
  auto [json, obj] = fuzz::split({reinterpret_cast<const char*>(data), size}, "\n--- include.obj ---\n");
  const auto path = fuzz::write_scratch("scene.json", json);
  fuzz::write_scratch("include.obj", obj);
  fuzz::expect_value_or_user_error([&] { (void)load_scene(path.string()); });
  return 0;
}
