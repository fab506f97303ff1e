#include "support/test_support.h"

#include <atomic>
#include <unistd.h>

namespace candela::test {

std::filesystem::path shared_scene(const std::string& relative) {
  return std::filesystem::path(CANDELA_SHARED_DIR) / "scenes" / relative;
}

std::filesystem::path temp_dir(const std::string& tag) {
  static std::atomic<int> counter{0};
  auto dir = std::filesystem::temp_directory_path() /
             ("candela-test-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace candela::test
