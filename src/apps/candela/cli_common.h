// Small checks every command of the CLI shares.
#pragma once

#include <atomic>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <utility>

namespace CLI {
class App;
}

namespace candela {

struct CameraDesc;
struct Scene;

// The light sampler `candela render` uses unless told otherwise: the light cache, which measured best on
// 8 of the 10 suite scenes at equal time (3.5x importance-bvh on soda's office) and within 1.25x of the
// best on the other two (oacmpdm2, conference; docs/BENCHMARKS.md, docs/LIGHT_CACHE.md). The library's
// RenderOptions default is "power" (no estimation pass).
inline constexpr const char* kCliLightSampler = "cache";
// Whether `candela render` (and converge, master) guide the path tracer's bounces unless told otherwise
// (--guide / --no-guide). Off: on soda's office guiding was 3% worse at equal samples and 1.65x the CPU
// time per sample (docs/GUIDING.md). The library's GuideSettings default is off too.
inline constexpr bool kCliGuide = false;

// Set by Ctrl-C while a SigintScope is alive: commands pass it as RenderOptions::cancel, so the render
// finishes its running tiles and the command writes what it has. A second Ctrl-C ends the process.
extern std::atomic<bool> g_cancel;
struct SigintScope {
  SigintScope();
  ~SigintScope();
  SigintScope(const SigintScope&) = delete;
  SigintScope& operator=(const SigintScope&) = delete;
};

// The extension of p in lower case, with its dot (".exr"), or "" when there is none.
std::string lowercase_extension(const std::filesystem::path& p);

// Fails before rendering when an output could not be written afterwards: UserError naming `option` and
// `path` for an extension not in `extensions`, a directory that does not exist or is not writable.
void check_output_file(const std::string& option, const std::string& path, std::initializer_list<const char*> extensions);

// "WIDTHxHEIGHT" (both positive); UserError naming --resolution otherwise.
std::pair<int, int> parse_size(const std::string& s);

// The pose of `--camera-path NAME` at `--path-time SECONDS` or `--path-frame N` (time = the path's start +
// N / its fps; neither: its start). UserError for an unknown path, both given, or a time or frame
// outside the path.
CameraDesc camera_path_pose(const Scene& scene, const std::string& path_name, std::optional<float> time,
                            std::optional<int> frame);

// Every option value given to `app` or its subcommands that is NaN or infinite, or negative for an
// unsigned option: UserError naming the option (CLI11's range checks let NaN through, since every
// comparison with it is false, and it reads "-1" into an unsigned option as 2^64 - 1).
void reject_non_finite_options(const CLI::App& app);

}  // namespace candela
