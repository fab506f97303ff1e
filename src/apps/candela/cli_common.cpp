#include "apps/candela/cli_common.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>

#include "core/error.h"

namespace candela {

std::atomic<bool> g_cancel{false};

namespace {
extern "C" void on_sigint(int) {
  g_cancel.store(true);
  std::signal(SIGINT, SIG_DFL);  // a second Ctrl-C ends the process at once
}
}  // namespace

SigintScope::SigintScope() {
  g_cancel.store(false);
  std::signal(SIGINT, on_sigint);
}
SigintScope::~SigintScope() { std::signal(SIGINT, SIG_DFL); }

std::string lowercase_extension(const std::filesystem::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

// Fails before rendering when an output could not be written afterwards.
void check_output_file(const std::string& option, const std::string& path, std::initializer_list<const char*> extensions) {
  std::filesystem::path p(path);
  const std::string ext = lowercase_extension(p);
  if (std::find(extensions.begin(), extensions.end(), ext) == extensions.end())
    throw_user_error("{}: {}: unknown output format '{}' (use {})", option, path, ext, fmt::join(extensions, ", "));
  std::filesystem::path dir = p.parent_path().empty() ? std::filesystem::path(".") : p.parent_path();
  if (!std::filesystem::is_directory(dir)) throw_user_error("{}: directory '{}' does not exist", path, dir.string());
  if (::access(dir.c_str(), W_OK) != 0) throw_user_error("{}: directory '{}' is not writable", path, dir.string());
}

std::pair<int, int> parse_size(const std::string& s) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') || w <= 0 || h <= 0)
    throw_user_error("--resolution: '{}' is not WIDTHxHEIGHT (for example 640x480)", s);
  return {w, h};
}

}  // namespace candela
