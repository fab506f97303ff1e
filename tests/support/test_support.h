// Helpers shared by the test suites: paths to ../shared and the built binary, temporary directories.
#pragma once

#include <filesystem>
#include <string>

namespace candela::test {

// ../shared/scenes/<relative>
std::filesystem::path shared_scene(const std::string& relative);
// A fresh empty directory under the system temp dir, unique per call.
std::filesystem::path temp_dir(const std::string& tag);

}  // namespace candela::test
