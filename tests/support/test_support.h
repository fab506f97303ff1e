// Helpers shared by the test suites: paths to ../shared and the built binary, temporary directories.
#pragma once

#include <filesystem>
#include <string>

namespace candela::test {

// ../shared/scenes/<relative>
std::filesystem::path shared_scene(const std::string& relative);
// A fresh empty directory under the system temp dir, unique per call.
std::filesystem::path temp_dir(const std::string& tag);

// The whole content of a file ("" when it cannot be read).
std::string slurp(const std::filesystem::path& p);
// Lines in s (a last line without a newline counts).
size_t line_count(const std::string& s);

// Runs the candela binary with `args` (shell words) in directory `dir`, stdin from /dev/null.
struct RunResult {
  int code = -1;  // exit code, -1 when killed by a signal
  std::string out, err;
};
RunResult run_candela(const std::string& args, const std::filesystem::path& dir);

}  // namespace candela::test
