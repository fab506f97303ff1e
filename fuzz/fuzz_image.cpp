// libFuzzer target: the image reader (--reference, compare, textures). The first byte picks the format
// by its extension (0 .exr, 1 .pfm, 2 .png, by value mod 3), the rest is the file.
#include "film/image.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace candela;
  if (size == 0) return 0;
  static const char* const kNames[3] = {"image.exr", "image.pfm", "image.png"};
  const auto path = fuzz::write_scratch(kNames[data[0] % 3], {reinterpret_cast<const char*>(data) + 1, size - 1});
  fuzz::expect_value_or_user_error([&] {
    Image img = read_image(path);
    // What a reader returns must be usable: its size matches its pixels.
    if (img.pixels.size() != size_t(img.width) * size_t(img.height)) std::abort();
  });
  return 0;
}
