// libFuzzer target: the OBJ reader with its MTL. The input is the .obj text, optionally followed by
// "\n--- scene.mtl ---\n" and the .mtl text (the seeds say `mtllib scene.mtl`).
#include "fuzz_common.h"
#include "scene/loaders.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace candela;
  auto [obj, mtl] = fuzz::split({reinterpret_cast<const char*>(data), size}, "\n--- scene.mtl ---\n");
  const auto obj_path = fuzz::write_scratch("scene.obj", obj);
  fuzz::write_scratch("scene.mtl", mtl);
  fuzz::expect_value_or_user_error([&] { (void)load_scene(obj_path.string()); });
  return 0;
}
