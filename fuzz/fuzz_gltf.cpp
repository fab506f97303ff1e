// libFuzzer target: the glTF 2.0 reader. An input that starts with the binary magic "glTF" is a .glb;
// any other is a .gltf, optionally followed by "\n--- buffer.bin ---\n" and the bytes of its external
// buffer (the seeds' buffers say "uri": "buffer.bin").
#include "fuzz_common.h"
#include "scene/loaders.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace candela;
  std::string_view bytes(reinterpret_cast<const char*>(data), size);
  std::filesystem::path path;
  if (bytes.substr(0, 4) == "glTF") {
    path = fuzz::write_scratch("scene.glb", bytes);
  } else {
    auto [gltf, bin] = fuzz::split(bytes, "\n--- buffer.bin ---\n");
    path = fuzz::write_scratch("scene.gltf", gltf);
    fuzz::write_scratch("buffer.bin", bin);
  }
  fuzz::expect_value_or_user_error([&] { (void)load_scene(path.string()); });
  return 0;
}
