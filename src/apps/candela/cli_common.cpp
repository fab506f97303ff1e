#include "apps/candela/cli_common.h"

#include <CLI/CLI.hpp>
#include <fcntl.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string_view>

#include "core/error.h"
#include "scene/scene.h"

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
  std::error_code ec;
  if (std::filesystem::is_directory(p, ec)) throw_user_error("{}: {}: is a directory", option, path);
  // Before rendering, not after: a file can really be made there (root passes access() on /proc)
  const std::filesystem::path probe = dir / fmt::format(".candela-probe-{}", ::getpid());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) throw_user_error("{}: cannot write in directory '{}': {}", path, dir.string(), std::strerror(errno));
  ::close(fd);
  std::filesystem::remove(probe, ec);
  // Temporaries of this output left by a process that was killed while writing it (core/files.h)
  const std::string prefix = "." + p.filename().string() + ".tmp-";
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const long pid = std::strtol(name.c_str() + prefix.size(), nullptr, 10);
    if (pid > 0 && ::kill(pid_t(pid), 0) != 0 && errno == ESRCH) std::filesystem::remove(e.path(), ec);
  }
}

std::pair<int, int> parse_size(const std::string& s) {
  // Digits only, each side at most 16384 (no sign, no wrap-around of a huge number)
  const size_t x = s.find_first_of("xX");
  auto side = [&](std::string_view v, int& out) {
    if (v.empty() || v.size() > 5 || v.find_first_not_of("0123456789") != std::string_view::npos) return false;
    out = std::stoi(std::string(v));
    return out > 0 && out <= 16384;
  };
  int w = 0, h = 0;
  if (x == std::string::npos || !side(std::string_view(s).substr(0, x), w) || !side(std::string_view(s).substr(x + 1), h))
    throw_user_error("--resolution: '{}' is not WIDTHxHEIGHT with sides from 1 to 16384 (for example 640x480)", s);
  return {w, h};
}

void reject_non_finite_options(const CLI::App& app) {
  for (const CLI::App* sub : app.get_subcommands()) reject_non_finite_options(*sub);
  for (const CLI::Option* opt : app.get_options()) {
    for (const std::string& r : opt->results()) {
      std::string v;
      for (char c : r) v += char(std::tolower(static_cast<unsigned char>(c)));
      const size_t start = v.find_first_not_of("+-");
      if (start == std::string::npos) continue;
      const std::string_view body = std::string_view(v).substr(start);
      if (body.rfind("nan", 0) == 0 || body.rfind("inf", 0) == 0)
        throw_user_error("{}: '{}' is not a finite number", opt->get_name(), r);
      // CLI11 reads "-1" into an unsigned option as 2^64 - 1
      if (opt->get_type_name().rfind("UINT", 0) == 0 && v.find('-') != std::string::npos)
        throw_user_error("{}: '{}' must not be negative", opt->get_name(), r);
    }
  }
}

CameraDesc camera_path_pose(const Scene& scene, const std::string& path_name, std::optional<float> time,
                            std::optional<int> frame) {
  if (time && frame) throw_user_error("--path-time and --path-frame: give one of them");
  const CameraPath& path = scene.find_camera_path(path_name);
  float t = path.start_time();
  if (time) t = *time;
  if (frame) t = path.start_time() + float(*frame) / path.fps;
  const bool outside = frame ? (*frame < 0 || *frame >= path.frame_count()) : (t < path.start_time() || t > path.end_time());
  if (outside)
    throw_user_error("{}: camera path '{}' runs from {:.3g} s to {:.3g} s ({} frames at {:g} fps); {} is outside it",
                     scene.source, path.name, path.start_time(), path.end_time(), path.frame_count(), path.fps,
                     frame ? fmt::format("frame {}", *frame) : fmt::format("{:.3g} s", t));
  return path.at(t);
}

}  // namespace candela
