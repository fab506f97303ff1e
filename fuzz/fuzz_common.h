// Shared by the libFuzzer targets (docs/RELIABILITY.md, "Fuzzing"). Each target writes the fuzzer's
// bytes to files in a private scratch directory and calls the same reader the CLI calls, by path, so the
// code under test is exactly the CLI's: extension dispatch, the regular-file checks, the readers.
//
// The contract checked: a reader either returns or throws candela::UserError (whose what() is the one
// line the CLI prints, so it must be one non-empty line). Any other exception, an abort, a hang, a leak
// or a sanitizer report is a finding.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "core/error.h"

namespace candela::fuzz {

// A scratch directory for this process, removed at exit. /dev/shm when it exists (no disk writes).
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    std::filesystem::path base = std::filesystem::exists("/dev/shm") ? "/dev/shm" : std::filesystem::temp_directory_path();
    std::filesystem::path d = base / ("candela-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(scratch_dir(), ec);
    });
    return d;
  }();
  return dir;
}

// Writes bytes to scratch_dir()/name and returns the path.
inline std::filesystem::path write_scratch(const std::string& name, std::string_view bytes) {
  std::filesystem::path p = scratch_dir() / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write %s\n", p.c_str());
    std::abort();
  }
  return p;
}

// Splits `data` at the first occurrence of `marker`: the text before it, and the text after (empty when
// the marker is absent). Targets use this to give a reader a second file (an OBJ's .mtl, a glTF's .bin).
inline std::pair<std::string_view, std::string_view> split(std::string_view data, std::string_view marker) {
  size_t at = data.find(marker);
  if (at == std::string_view::npos) return {data, {}};
  return {data.substr(0, at), data.substr(at + marker.size())};
}

// Runs `read` and enforces the contract above.
template <typename F>
void expect_value_or_user_error(F&& read) {
  try {
    read();
  } catch (const UserError& e) {
    std::string_view line = e.what();
    if (line.empty() || line.find('\n') != std::string_view::npos) {
      std::fprintf(stderr, "fuzz: a UserError that is not one line: '%s'\n", e.what());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: an exception other than UserError escaped the reader: %s\n", e.what());
    std::abort();
  }
}

}  // namespace candela::fuzz
