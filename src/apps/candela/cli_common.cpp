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
#include <optional>
#include <string_view>
#include <type_traits>

#include "core/error.h"
#include "core/parse.h"
#include "render/renderer.h"
#include "scene/scene.h"

namespace candela {

std::atomic<bool> g_cancel{false};

namespace {
std::atomic<int> g_signal{0};
extern "C" void on_interrupt(int sig) {
  g_signal.store(sig);
  g_cancel.store(true);
  std::signal(sig, SIG_DFL);  // a second one ends the process at once
}
}  // namespace

InterruptScope::InterruptScope() {
  g_cancel.store(false);
  g_signal.store(0);
  std::signal(SIGINT, on_interrupt);
  previous_term_ = std::signal(SIGTERM, SIG_DFL);
  std::signal(SIGTERM, previous_term_ == SIG_DFL ? on_interrupt : previous_term_);
}
InterruptScope::~InterruptScope() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, previous_term_ == SIG_ERR ? SIG_DFL : previous_term_);
}

int interrupt_signal() { return g_signal.load(); }
int interrupted_exit_code() { return 128 + (g_signal.load() != 0 ? g_signal.load() : SIGINT); }

void report_interrupt(const std::string& kept) {
  const int sig = g_signal.load();
  std::fprintf(stderr, "candela: interrupted by %s: %s\n", sig == SIGTERM ? "SIGTERM" : "SIGINT", kept.c_str());
}

std::string lowercase_extension(const std::filesystem::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

// Fails before rendering when an output could not be written afterwards.
void check_output_file(const std::string& option, const std::string& path, std::initializer_list<const char*> extensions) {
  std::filesystem::path p(path);
  const std::string ext = lowercase_extension(p);
  if (extensions.size() > 0 && std::find(extensions.begin(), extensions.end(), ext) == extensions.end())
    throw_user_error("{}: {}: unknown output format '{}' (use {})", option, path, ext, fmt::join(extensions, ", "));
  std::filesystem::path dir = p.parent_path().empty() ? std::filesystem::path(".") : p.parent_path();
  if (!std::filesystem::is_directory(dir)) throw_user_error("{}: {}: directory '{}' does not exist", option, path, dir.string());
  if (::access(dir.c_str(), W_OK) != 0) throw_user_error("{}: {}: directory '{}' is not writable", option, path, dir.string());
  std::error_code ec;
  if (std::filesystem::is_directory(p, ec)) throw_user_error("{}: {}: is a directory", option, path);
  // Before rendering, not after: a file can really be made there (root passes access() on /proc)
  const std::filesystem::path probe = dir / fmt::format(".candela-probe-{}", ::getpid());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) throw_user_error("{}: {}: cannot write in directory '{}': {}", option, path, dir.string(), std::strerror(errno));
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
  // Digits only (parse_integer: no sign, no wrap-around of a huge number), each side at most kMaxImageSide
  const size_t x = s.find_first_of("xX");
  auto side = [&](std::string_view v) {
    const std::optional<int> n = v.empty() || v.front() == '-' ? std::nullopt : parse_integer<int>(v);
    return n && *n > 0 && *n <= kMaxImageSide ? *n : 0;
  };
  const int w = x == std::string::npos ? 0 : side(std::string_view(s).substr(0, x));
  const int h = x == std::string::npos ? 0 : side(std::string_view(s).substr(x + 1));
  if (w == 0 || h == 0)
    throw_user_error("--resolution: '{}' is not WIDTHxHEIGHT with sides from 1 to {} (for example 640x480)", s, kMaxImageSide);
  return {w, h};
}

std::optional<std::pair<int, int>> parse_resolution(const std::string& resolution) {
  if (resolution.empty()) return std::nullopt;
  return parse_size(resolution);
}

std::pair<int, int> image_size(const std::optional<std::pair<int, int>>& given, const Scene& scene,
                               std::pair<int, int> defaults) {
  if (given) return *given;
  return {scene.settings.width.value_or(defaults.first), scene.settings.height.value_or(defaults.second)};
}

void add_resolution_option(CLI::App& cmd, std::string& resolution, const std::string& help) {
  cmd.add_option("--resolution", resolution, help);
}

void add_seed_threads_depth_options(CLI::App& cmd, RenderOptions& o) {
  cmd.add_option("--seed", o.seed, "Random seed")->capture_default_str();
  cmd.add_option("--threads", o.threads, "Worker threads (0: all cores)")->capture_default_str();
  cmd.add_option("--max-depth", o.max_depth, "Maximum path depth, as pbrt-v4's maxdepth (1: direct light only)")
      ->capture_default_str();
}

void add_igi_options(CLI::App& cmd, IgiSettings& igi, std::optional<IgiBadName>& bad_name) {
  size_t index = 0;
  visit_igi_fields(igi, [&cmd, &bad_name, &index](auto& value, const IgiField& field) {
    using T = std::decay_t<decltype(value)>;
    const size_t i = index++;
    if constexpr (NamedEnum<T>) {
      // By name, its default shown as its name; a name outside the table is told when the settings are checked
      cmd.add_option_function<std::string>(
             field.option,
             [&value, &bad_name, field, i](const std::string& text) { read_igi_name(text, value, field, i, bad_name); },
             field.help)
          ->default_str(name(value));
    } else if (field.flag == IgiFlag::Value) {
      cmd.add_option(field.option, value, field.help)->capture_default_str();
    } else if constexpr (std::is_same_v<T, bool>) {
      const bool on = field.flag == IgiFlag::On;
      cmd.add_flag_callback(field.option, [&value, on] { value = on; }, field.help);
    } else {
      CANDELA_CHECK(field.flag == IgiFlag::Value);  // only a bool setting can be a flag
    }
  });
}

void reject_non_finite_options(const CLI::App& app) {
  for (const CLI::App* sub : app.get_subcommands()) reject_non_finite_options(*sub);
  for (const CLI::Option* opt : app.get_options()) {
    // Numbers only: a scene named nancy.obj or info.gltf is a name, not a NaN or an infinity
    const std::string type = opt->get_type_name();
    if (type.find("FLOAT") == std::string::npos && type.find("INT") == std::string::npos &&
        type.find("NUMBER") == std::string::npos)
      continue;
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
  // Keys and animation frames are checked when the scene loads; a pose between two of them may still
  // be one the camera cannot use
  CameraDesc pose = path.at(t);
  if (const std::string problem = pose_problem(pose); !problem.empty())
    throw_user_error("{}: camera path '{}' at {:.3g} s: {}", scene.source, path.name, t, problem);
  return pose;
}

}  // namespace candela
