// libFuzzer target: the light-importance estimate (--importance-in). The first byte gives the light
// count the scene would have (0 to 255), the rest is the JSON file.
#include "fuzz_common.h"
#include "lights/importance.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace candela;
  if (size == 0) return 0;
  const size_t lights = data[0];
  const auto path = fuzz::write_scratch("estimate.json", {reinterpret_cast<const char*>(data) + 1, size - 1});
  fuzz::expect_value_or_user_error([&] { (void)LightImportance::load(path.string(), lights); });
  return 0;
}
