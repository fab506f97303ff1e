#include "apps/candela/walk.h"

#include <CLI/CLI.hpp>
#include <fcntl.h>
#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <nlohmann/json.hpp>
#include <regex>
#include <tbb/global_control.h>

#include "apps/candela/cli_common.h"
#include "apps/candela/distributed.h"
#include "core/error.h"
#include "core/stats.h"
#include "core/files.h"
#include "core/parse.h"
#include "film/image.h"
#include "render/frame_renderer.h"
#include "scene/daylight.h"
#include "scene/json_fields.h"
#include "scene/loaders.h"

extern char** environ;

namespace candela {

CLI::App* add_walk_command(CLI::App& app, WalkArgs& a) {
  RenderOptions& o = a.options;
  auto* walk = app.add_subcommand("walk", "Render a walkthrough with interactive global illumination (IGI frames)");
  walk->add_option("scene", a.scene, "Scene file or builtin:NAME")->capture_default_str();
  walk->add_option("--camera-path", a.camera_path, "Walk this camera path (JSON camera_paths, glTF camera animations)");
  walk->add_option("--camera", a.camera, "Hold this camera still (flicker measurements)");
  walk->add_option("--frames", a.frames, "Frames A:B (half-open) [the whole path; 0:60 for a still camera]");
  walk->add_option("-o,--output", a.output, "Frame images: a pattern such as out/%04d.png (.png, .exr, .pfm)");
  walk->add_option("--csv", a.csv, "Per-frame CSV [frames.csv beside the frames]");
  walk->add_option("--video", a.video, "Also encode the frames as an .mp4 (Debian's ffmpeg)");
  walk->add_option("--edits", a.edits, "JSON list of timed scene edits (lights on/off, material colours, time of day)");
  add_resolution_option(*walk, a.resolution, "Frame size WIDTHxHEIGHT [scene setting, else 640x480]");
  add_seed_threads_depth_options(*walk, o);
  walk->add_option("--tile-size", o.tile_size, "Tile size in pixels (multiple of 4)")->capture_default_str();
  walk->add_option("--exposure", a.exposure, "PNG and video exposure in stops")->check(CLI::Range(-kMaxExposureStops, kMaxExposureStops))->capture_default_str();
  walk->add_option("--fps", a.fps, "Frames per second along the camera path (0: the path's own; the video's rate)")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  walk->add_option("--image-every", a.image_every, "-o writes every Nth frame only (the video and CSV get all)")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  // Walking, the temporal reuse is on unless --reuse 0: it lowers the error along soda's tour, and a
  // still view settles (docs/BENCHMARKS.md, "Temporal reuse by default"). Under mpirun it has the
  // workers send G-buffer pixels (docs/DISTRIBUTED.md); one process and many give the same frames.
  o.igi.reuse = true;
  add_igi_options(*walk, o.igi, a.igi_bad_name);
  return walk;
}

std::vector<TimedSceneEdits> load_scene_edits(const std::string& path, const Scene& scene) {
  const std::string text = read_regular_file(path, "the edits");
  const JsonFields f(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    f.fail("", fmt::format("malformed JSON: {}", e.what()));
  }
  if (!j.is_array()) f.fail("", "edits must be a JSON array of objects, found " + JsonFields::describe(j));
  std::vector<TimedSceneEdits> edits;
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string w = JsonFields::at("", i);
    const auto& e = j[i];
    TimedSceneEdits ed;
    if (e.is_object() && e.contains("light")) {
      f.object(e, w, {"frame", "light", "on"});
      ed.frame = f.integer<int>(f.required(e, w, "frame"), JsonFields::dot(w, "frame"), 0);
      const uint64_t l = f.integer<uint64_t>(e["light"], JsonFields::dot(w, "light"));
      if (l >= scene.lights.size())
        f.fail(JsonFields::dot(w, "light"), fmt::format("light {} does not exist (the scene has {})", l, scene.lights.size()));
      ed.edits.lights.emplace_back(uint32_t(l), f.boolean(f.required(e, w, "on"), JsonFields::dot(w, "on")));
    } else if (e.is_object() && e.contains("material")) {
      f.object(e, w, {"frame", "material", "color"});
      ed.frame = f.integer<int>(f.required(e, w, "frame"), JsonFields::dot(w, "frame"), 0);
      const auto& m = e["material"];
      const std::string wm = JsonFields::dot(w, "material");
      std::optional<uint32_t> material;
      if (m.is_string()) {
        const std::string name = f.string(m, wm);
        for (size_t k = 0; k < scene.materials.size(); ++k)
          if (scene.materials[k].name == name) material = uint32_t(k);
        if (!material) f.fail(wm, fmt::format("no material named '{}'", name));
      } else {
        const uint64_t k = f.integer<uint64_t>(m, wm);
        if (k >= scene.materials.size())
          f.fail(wm, fmt::format("material {} does not exist (the scene has {})", k, scene.materials.size()));
        material = uint32_t(k);
      }
      ed.edits.material_colors.emplace_back(*material, f.color(f.required(e, w, "color"), JsonFields::dot(w, "color"), 1.0f));
    } else if (e.is_object() && e.contains("time")) {
      f.object(e, w, {"frame", "time"});
      ed.frame = f.integer<int>(f.required(e, w, "frame"), JsonFields::dot(w, "frame"), 0);
      const std::string clock = f.string(e["time"], JsonFields::dot(w, "time"));
      ed.edits.time_of_day = parse_clock(clock);
      if (!ed.edits.time_of_day) f.fail(JsonFields::dot(w, "time"), fmt::format("'{}' is not a time of day HH:MM", clock));
      if (!scene.daylight)
        f.fail(JsonFields::dot(w, "time"), fmt::format("the sun of {} is not placed by date and time", scene.source));
    } else {
      f.fail(w, "needs \"light\" (with \"frame\" and \"on\"), \"material\" (with \"frame\" and \"color\") or "
                "\"time\" (with \"frame\")");
    }
    edits.push_back(ed);
  }
  std::stable_sort(edits.begin(), edits.end(),
                   [](const TimedSceneEdits& x, const TimedSceneEdits& y) { return x.frame < y.frame; });
  return edits;
}

namespace {

// The widest field a frame pattern's conversion may ask for (%020d): frame numbers have at most 10 digits.
constexpr int kMaxFrameWidth = 20;

std::string frame_path(const std::string& pattern, int frame) {
  char buf[4096];
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
  std::snprintf(buf, sizeof buf, pattern.c_str(), frame);  // check_frame_pattern: one %d of bounded width
#pragma GCC diagnostic pop
  return buf;
}

// -o: one integer conversion (%d, %04d) of at most kMaxFrameWidth digits, in the file name (a number in
// a folder would need a folder per frame); UserError naming -o otherwise.
void check_frame_pattern(const std::string& pattern) {
  static const std::regex one_int("^(?:[^%]|%%)*%(0?)([0-9]*)d(?:[^%]|%%)*$");
  std::smatch m;
  if (!std::regex_match(pattern, m, one_int))
    throw_user_error("-o: '{}' must hold exactly one integer conversion such as %04d (e.g. out/%04d.png)", pattern);
  const std::string digits = m[2].str();
  const std::optional<int> width = digits.empty() ? std::optional<int>(0) : parse_integer<int>(digits);
  if (!width || *width > kMaxFrameWidth)
    throw_user_error("-o: the field width in '{}' is more than {} digits", pattern.size() > 64 ? pattern.substr(0, 64) + "..." : pattern,
                     kMaxFrameWidth);
  if (std::filesystem::path(pattern).parent_path().string().find('%') != std::string::npos &&
      std::filesystem::path(pattern).filename().string().find('%') == std::string::npos)
    throw_user_error("-o: '{}': the frame number must be in the file name, not in a folder", pattern);
}

// --frames A:B with 0 <= A < B, both integers an int holds; UserError naming --frames otherwise.
std::pair<int, int> parse_frames(const std::string& s) {
  const size_t colon = s.find(':');
  const std::optional<int> a = colon == std::string::npos ? std::nullopt : parse_integer<int>(std::string_view(s).substr(0, colon));
  const std::optional<int> b = colon == std::string::npos ? std::nullopt : parse_integer<int>(std::string_view(s).substr(colon + 1));
  if (!a || !b || *a < 0 || *b <= *a) throw_user_error("--frames: '{}' is not A:B with integers 0 <= A < B", s);
  return {*a, *b};
}

// The frames' folder, made for this walk when it did not exist: removed again (when still empty) if
// the walk is refused or fails before writing into it, so a refused walk leaves nothing behind.
struct MadeFolder {
  std::filesystem::path path;
  bool keep = false;
  ~MadeFolder() {
    std::error_code ec;
    if (!path.empty() && !keep && std::filesystem::is_empty(path, ec)) std::filesystem::remove(path, ec);
  }
};

// ffmpeg encoding the frames into an MP4, fed through a pipe. It runs in a process group of its own, so
// that Ctrl-C at the terminal (SIGINT to the foreground group) reaches only Candela, which then
// finishes the video with the frames so far. It writes to a temporary beside the target, renamed over
// it when ffmpeg succeeds (atomic, as every output: core/files.h).
class VideoEncoder {
 public:
  VideoEncoder(const std::string& path, int width, int height, double fps)
      : path_(path),
        tmp_((std::filesystem::path(path).parent_path() / fmt::format(".{}.tmp-{}-video", std::filesystem::path(path).filename().string(), ::getpid())).string()) {
    std::signal(SIGPIPE, SIG_IGN);  // a failing ffmpeg is reported by write(), not by killing us
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) throw_user_error("--video: cannot start ffmpeg: {}", std::strerror(errno));
    const std::vector<std::string> args = {"ffmpeg", "-y", "-loglevel", "error", "-nostdin", "-f", "rawvideo", "-pix_fmt", "rgb24",
                                           "-s", fmt::format("{}x{}", width, height), "-r", fmt::format("{}", fps), "-i", "pipe:0",
                                           "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p", "-c:v", "libx264",
                                           "-f", "mp4", "file:" + tmp_};
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[0], STDIN_FILENO);
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    sigset_t defaults;
    sigemptyset(&defaults);
    for (int sig : {SIGINT, SIGTERM, SIGPIPE}) sigaddset(&defaults, sig);
    posix_spawnattr_setsigdefault(&attr, &defaults);
    posix_spawnattr_setpgroup(&attr, 0);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGDEF);
    const int err = ::posix_spawnp(&pid_, "ffmpeg", &actions, &attr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attr);
    ::close(fds[0]);
    if (err != 0) {
      ::close(fds[1]);
      throw_user_error("--video: cannot start ffmpeg: {}", std::strerror(err));
    }
    fd_ = fds[1];
  }
  ~VideoEncoder() {
    if (pid_ > 0) {
      // Failing elsewhere: no video (ffmpeg ends at the end of its input, its temporary is removed)
      close_and_wait();
      std::error_code ec;
      std::filesystem::remove(tmp_, ec);
    }
  }
  VideoEncoder(const VideoEncoder&) = delete;
  VideoEncoder& operator=(const VideoEncoder&) = delete;

  // One frame of width x height RGB bytes; UserError when ffmpeg stopped taking them.
  void write(const std::vector<unsigned char>& rgb) {
    size_t done = 0;
    while (done < rgb.size()) {
      const ssize_t n = ::write(fd_, rgb.data() + done, rgb.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw_user_error("--video: ffmpeg stopped taking frames for {}", path_);
      done += size_t(n);
    }
  }
  // Ends the input, waits for ffmpeg and moves the video into place; UserError when ffmpeg failed.
  void finish() {
    const int status = close_and_wait();
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      std::error_code ec;
      std::filesystem::remove(tmp_, ec);
      throw_user_error("--video: ffmpeg failed writing {}", path_);
    }
    if (::rename(tmp_.c_str(), path_.c_str()) != 0) throw_user_error("--video: {}: cannot write: {}", path_, std::strerror(errno));
  }

 private:
  int close_and_wait() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
    return status;
  }
  std::string path_, tmp_;
  pid_t pid_ = -1;
  int fd_ = -1;
};

// -o, --csv and --video, checked before anything is rendered; only rank 0 writes (MPI). -o's folder
// is made when missing (its parent must exist), into `made`; --csv defaults to frames.csv beside the frames.
void check_walk_outputs(WalkArgs& a, MadeFolder& made) {
  if (!a.output.empty()) {
    check_frame_pattern(a.output);
    const std::filesystem::path dir = std::filesystem::path(frame_path(a.output, 0)).parent_path();
    if (!is_worker() && !dir.empty() && !std::filesystem::exists(dir) &&
        std::filesystem::is_directory(dir.parent_path().empty() ? "." : dir.parent_path())) {
      std::error_code ec;
      if (std::filesystem::create_directory(dir, ec)) made.path = dir;
    }
    if (!is_worker()) check_output_file("-o", frame_path(a.output, 0), {".png", ".exr", ".pfm"});
    if (a.csv.empty()) a.csv = (dir.empty() ? std::filesystem::path("frames.csv") : dir / "frames.csv").string();
  }
  if (!a.csv.empty() && !is_worker()) check_output_file("--csv", a.csv, {".csv"});
  if (!a.video.empty() && !is_worker()) {
    check_output_file("--video", a.video, {".mp4"});
    if (std::system("command -v ffmpeg > /dev/null 2>&1") != 0)
      throw_user_error("--video: ffmpeg is not installed (Debian: apt-get install ffmpeg; scripts/setup.sh installs it)");
  }
}

// The walk's poses: frames [first, last) along a camera path at `fps`, or of a still camera.
struct WalkPoses {
  const CameraPath* path = nullptr;
  const CameraDesc* still = nullptr;
  double fps = 30;
  int first = 0, last = 60;
  CameraDesc at(int f) const {
    if (!path) return *still;
    return path->at(path->start_time() + float(double(f) / fps));
  }
};

// UserError for --frames past the path's end, or a pose between two keys the camera cannot use.
WalkPoses walk_poses(const Scene& scene, const WalkArgs& a, const std::optional<std::pair<int, int>>& frames) {
  WalkPoses p;
  p.path = a.camera_path.empty() ? nullptr : &scene.find_camera_path(a.camera_path);
  p.still = a.camera.empty() ? nullptr : &scene.cameras[scene.find_camera(a.camera)];
  p.fps = p.path ? (a.fps > 0 ? a.fps : double(p.path->fps)) : 30.0;
  const int path_frames = p.path ? p.path->frame_count(p.fps) : 60;
  p.last = path_frames;
  if (frames) {
    std::tie(p.first, p.last) = *frames;
    if (p.path && p.last > path_frames)
      throw_user_error("--frames: camera path '{}' has {} frames ({:.3g} s at {:g} fps); {} is past its end", p.path->name,
                       path_frames, p.path->duration(), p.fps, *a.frames);
  }
  // Keys are checked when the scene loads; a pose between two of them may still be degenerate
  if (p.path)
    for (int f = p.first; f < p.last; ++f)
      if (const std::string problem = pose_problem(p.at(f)); !problem.empty())
        throw_user_error("{}: camera path '{}' at frame {}: {}", scene.source, p.path->name, f, problem);
  return p;
}

// What the frames left: the CSV so far and every frame's time.
struct WalkRecord {
  std::string csv =
      "frame,time_s,ms_total,ms_estimate,ms_vpls,ms_shading,ms_filter,vpls,vpl_paths,active_lights,pdf_change,vpls_kept,"
      "rays,shadow_rays,estimate_rays,accumulated,ms_tiles,camera_rays,apron_pixels,ms_cache\n";
  std::vector<double> ms;
  bool interrupted = false;
};

// Renders the frames, applying the timed edits as their frames come, writing the images (rank 0) and
// feeding the video; stops at Ctrl-C (every rank at the same frame). A frame or the video that cannot
// be written throws UserError, after writing the CSV of the frames so far.
WalkRecord render_walk_frames(const WalkArgs& a, const WalkPoses& poses, const std::vector<TimedSceneEdits>& edits,
                              FrameRenderer& fr, TileFarm* farm, std::optional<VideoEncoder>& video) {
  const bool worker = is_worker();
  WalkRecord rec;
  size_t next_edit = 0;
  try {
    InterruptScope interrupt;
    for (int f = poses.first; f < poses.last; ++f) {
      bool cancel = g_cancel.load();
      if (farm) farm->broadcast_value(cancel);  // the server's Ctrl-C stops every rank at the same frame
      if (cancel) {
        rec.interrupted = true;
        break;
      }
      while (next_edit < edits.size() && edits[next_edit].frame <= f) apply_scene_edits(edits[next_edit++].edits, fr);
      const Image& img = fr.render_frame(poses.at(f));
      const FrameStats& st = fr.stats();
      if (!worker && !a.output.empty() && (f - poses.first) % a.image_every == 0) {
        ImageWriteOptions wo;
        wo.exposure = a.exposure;
        write_image(frame_path(a.output, f), img, wo);
      }
      if (video) video->write(encode_srgb8(img.pixels, a.exposure));
      // The row once the frame is written: the CSV lists the frames that exist
      rec.ms.push_back(st.ms_total);
      rec.csv += fmt::format("{},{:.4f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{},{},{},{:.6g},{:.4f},{},{},{},{},{:.3f},{},{},{:.3f}\n", f,
                             poses.path ? double(f) / poses.fps : 0.0, st.ms_total, st.ms_estimate, st.ms_vpls,
                             st.ms_shading, st.ms_filter, st.vpls, st.vpl_paths, st.active_lights, st.pdf_change,
                             st.vpls_kept, st.rays.total_rays(), st.rays.shadow_rays, st.estimate_rays.total_rays(),
                             st.accumulated, st.ms_tiles, st.rays.camera_rays, st.apron_pixels, st.ms_cache);
    }
  } catch (const UserError&) {
    // A frame or the video could not be written: the frames so far and their CSV are kept
    if (!worker && !a.csv.empty()) {
      try {
        write_file_atomic(a.csv, rec.csv);
      } catch (const UserError&) {
      }
    }
    throw;
  }
  return rec;
}

// The summary lines (frame times, the distribution's traffic, what was written); returns what was written.
std::vector<std::string> print_walk_summary(const WalkArgs& a, const Scene& scene, const WalkPoses& poses,
                                            const FrameRenderer& fr, const WalkRecord& rec) {
  const RenderOptions& o = a.options;
  const std::vector<double>& ms = rec.ms;
  std::vector<double> fps;
  for (double m : ms) fps.push_back(m > 0 ? 1000.0 / m : 0.0);
  std::printf("%s%s: %zu frames at %dx%d (%s), igi with %u paths (%s), %dx%d interleave%s\n",
              rec.interrupted ? "interrupted: " : "", scene.source.c_str(), ms.size(), o.width, o.height,
              poses.path ? fmt::format("camera path '{}'", poses.path->name).c_str()
                         : fmt::format("camera '{}'", poses.still->name).c_str(),
              o.igi.vpl_paths, name(o.igi.vpl_pdf), o.igi.interleave, o.igi.interleave, o.igi.filter ? " + filter" : "");
  std::printf("  BVH built in %.2f s; frame time median %.1f ms, 95th percentile %.1f ms; fps median %.2f, 5th percentile %.2f\n",
              fr.accel_seconds(), percentile(ms, 0.5), percentile(ms, 0.95), percentile(fps, 0.5), percentile(fps, 0.05));
  if (o.farm && !ms.empty()) {
    const FarmStats fs = o.farm->stats();
    const double frames_done = double(ms.size());
    // Bytes back a pixel of the workers' tiles (rank 0's own tiles do not travel)
    const uint64_t own = fs.tiles_by_rank.empty() ? 0 : fs.tiles_by_rank[0];
    const double pixels_per_tile = fs.tiles ? double(o.width) * double(o.height) * frames_done / double(fs.tiles) : 0.0;
    const double sent_pixels = double(fs.tiles - own) * pixels_per_tile;
    std::printf("  distributed over %d processes: per frame %.1f KB to the workers, %.1f KB back (%.1f KB per tile, %.2f bytes a "
                "pixel of the workers' tiles; rank 0 rendered %.0f%% of the tiles); server busy %.1f%% of the tile phase\n",
                o.farm->size(), double(fs.bytes_to_workers) / 1e3 / frames_done, double(fs.bytes_to_server) / 1e3 / frames_done,
                fs.tiles ? double(fs.bytes_to_workers + fs.bytes_to_server) / 1e3 / double(fs.tiles) : 0.0,
                sent_pixels > 0 ? double(fs.bytes_to_server) / sent_pixels : 0.0,
                fs.tiles ? 100.0 * double(own) / double(fs.tiles) : 0.0,
                fs.run_seconds > 0 ? 100 * fs.server_busy_seconds / fs.run_seconds : 0.0);
  }
  std::vector<std::string> wrote;
  if (!a.output.empty() && !ms.empty()) {
    // Every --image-every-th frame from the first
    const int first = poses.first;
    const int last_written = first + (int(ms.size()) - 1) / a.image_every * a.image_every;
    wrote.push_back(last_written > first ? fmt::format("{} .. {}{}", frame_path(a.output, first), frame_path(a.output, last_written),
                                                       a.image_every > 1 ? fmt::format(" (every {})", a.image_every) : "")
                                         : frame_path(a.output, first));
  }
  if (!a.csv.empty()) wrote.push_back(a.csv);
  if (!a.video.empty()) wrote.push_back(a.video);
  if (!wrote.empty()) std::printf("  wrote %s\n", fmt::format("{}", fmt::join(wrote, ", ")).c_str());
  return wrote;
}

}  // namespace

int run_walk(WalkArgs& a) {
  RenderOptions& o = a.options;
  o.spp = 1;

  // Options and outputs, checked before anything is loaded or rendered
  const std::optional<std::pair<int, int>> size = parse_resolution(a.resolution);
  if (a.camera_path.empty() == a.camera.empty()) throw_user_error("walk: give one of --camera-path and --camera");
  std::optional<std::pair<int, int>> frames;
  if (a.frames) frames = parse_frames(*a.frames);
  MadeFolder made;
  check_walk_outputs(a, made);
  validate_igi_settings(o.igi, a.igi_bad_name);

  // Scene, poses and edits
  Scene scene = load_scene(a.scene);
  std::tie(o.width, o.height) = image_size(size, scene, {o.width, o.height});
  validate_options(o);
  const WalkPoses poses = walk_poses(scene, a, frames);
  const std::vector<TimedSceneEdits> edits =
      a.edits.empty() ? std::vector<TimedSceneEdits>{} : load_scene_edits(a.edits, scene);

  // Distributed (mpirun): every rank renders the same walk; rank 0 alone writes and prints
  check_ranks_agree(scene, command_line());
  o.farm = distributed_farm();
  const bool worker = is_worker();

  // The frame loop and the frames
  std::optional<tbb::global_control> limit;
  if (o.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, size_t(o.threads));
  FrameRenderer fr(scene, o);
  std::optional<VideoEncoder> video;
  if (!a.video.empty() && !worker) video.emplace(a.video, o.width, o.height, poses.fps);
  made.keep = true;  // from here on the folder holds what the walk wrote (the CSV at least)
  const WalkRecord rec = render_walk_frames(a, poses, edits, fr, o.farm, video);
  if (worker) return 0;

  // Outputs and the summary
  if (video) video->finish();
  if (!a.csv.empty()) write_file_atomic(a.csv, rec.csv);
  const std::vector<std::string> wrote = print_walk_summary(a, scene, poses, fr, rec);
  if (!rec.interrupted) return 0;
  std::fflush(stdout);
  report_interrupt(fmt::format("kept the {} frame(s) rendered{}", rec.ms.size(),
                               wrote.empty() ? "" : fmt::format(" ({})", fmt::join(wrote, ", "))));
  return interrupted_exit_code();
}

}  // namespace candela
