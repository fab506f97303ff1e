// Small checks every command of the CLI shares.
#pragma once

#include <atomic>
#include <filesystem>
#include <initializer_list>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include "core/enum_names.h"
#include "lights/lightsamplers.h"
#include "render/igi_settings.h"

namespace CLI {
class App;
}

namespace candela {

struct CameraDesc;
struct IgiSettings;
struct RenderOptions;
struct Scene;

// The light sampler `candela render` uses unless told otherwise: the light cache, which measured best on
// 8 of the 10 suite scenes at equal time (3.5x importance-bvh on soda's office) and within 1.25x of the
// best on the other two (oacmpdm2, conference; docs/BENCHMARKS.md, docs/LIGHT_CACHE.md). The library's
// RenderOptions default is "power" (no estimation pass).
inline constexpr LightSamplerKind kCliLightSampler = LightSamplerKind::Cache;
// Whether `candela render` (and converge, master) guide the path tracer's bounces unless told otherwise
// (--guide / --no-guide). Off: on soda's office guiding was 3% worse at equal samples and 1.65x the CPU
// time per sample (docs/GUIDING.md). The library's GuideSettings default is off too.
inline constexpr bool kCliGuide = false;

// E's table as a name -> value map, for a CLI::CheckedTransformer (which lists it in --help).
template <NamedEnum E>
std::map<std::string, E> name_map() {
  std::map<std::string, E> m;
  for (const EnumName<E>& n : EnumNames<E>::table) m.emplace(n.name, n.value);
  return m;
}

// The most exposure (--exposure, a view file's "exposure") in stops either way: 2^64 already takes any
// float pixel to overflow or to zero.
inline constexpr float kMaxExposureStops = 64;

// Set by Ctrl-C (SIGINT) or SIGTERM while an InterruptScope is alive: commands pass it as
// RenderOptions::cancel, so the render finishes its running tiles and the command writes what it has,
// says so in one line (interrupted_message) and exits with interrupted_exit_code(). A second signal
// of the same kind ends the process at once.
extern std::atomic<bool> g_cancel;
// A SIGTERM handler already installed is kept (under mpirun, SIGTERM is how mpirun ends the job, and
// the MPI session's handler says so in one line: dist/mpi.cpp).
struct InterruptScope {
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

 private:
  void (*previous_term_)(int) = nullptr;
};
// The signal that set g_cancel (SIGINT or SIGTERM), 0 when none did.
int interrupt_signal();
// 128 + that signal, as shells report a process the signal ended: 130 for SIGINT, 143 for SIGTERM.
int interrupted_exit_code();
// Prints "candela: interrupted by SIGINT: <what was kept>" on stderr.
void report_interrupt(const std::string& kept);

// The extension of p in lower case, with its dot (".exr"), or "" when there is none.
std::string lowercase_extension(const std::filesystem::path& p);

// Fails before rendering when an output could not be written afterwards: UserError naming `option` and
// `path` for an extension not in `extensions` (an empty list takes any), a directory that does not
// exist or in which no file can be created, a path that is a directory.
void check_output_file(const std::string& option, const std::string& path, std::initializer_list<const char*> extensions);

// "WIDTHxHEIGHT" (both positive); UserError naming --resolution otherwise.
std::pair<int, int> parse_size(const std::string& s);
// --resolution as a command has it: nullopt when not given (""), else parse_size's. Parsed before the
// scene loads, so that a typo fails at once.
std::optional<std::pair<int, int>> parse_resolution(const std::string& resolution);
// The size a command renders at: the --resolution given, else the scene's render settings, else
// `defaults` (RenderOptions': 640x480).
std::pair<int, int> image_size(const std::optional<std::pair<int, int>>& given, const Scene& scene,
                               std::pair<int, int> defaults);

// Options registered alike by every command that has them (render, walk, converge, master, export).
// --resolution WIDTHxHEIGHT, with its command's `help`.
void add_resolution_option(CLI::App& cmd, std::string& resolution,
                           const std::string& help = "Image size WIDTHxHEIGHT [scene setting, else 640x480]");
// --seed, --threads and --max-depth.
void add_seed_threads_depth_options(CLI::App& cmd, RenderOptions& o);
// The IGI settings (render, walk, view), from their one list (visit_igi_fields, render/igi_settings.h).
// A mode given by a name outside its table goes to `bad_name`, for validate_igi_settings to tell when
// the command checks its IGI settings (as it tells a setting outside its range).
void add_igi_options(CLI::App& cmd, IgiSettings& igi, std::optional<IgiBadName>& bad_name);

// The pose of `--camera-path NAME` at `--path-time SECONDS` or `--path-frame N` (time = the path's start +
// N / its fps; neither: its start). UserError for an unknown path, both given, or a time or frame
// outside the path.
CameraDesc camera_path_pose(const Scene& scene, const std::string& path_name, std::optional<float> time,
                            std::optional<int> frame);

// Every value of a numeric option given to `app` or its subcommands that is NaN or infinite, or
// negative for an unsigned option: UserError naming the option (CLI11's range checks let NaN through, since every
// comparison with it is false, and it reads "-1" into an unsigned option as 2^64 - 1).
void reject_non_finite_options(const CLI::App& app);

}  // namespace candela
