#include "apps/candela/walk.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <tbb/global_control.h>

#include "apps/candela/cli_common.h"
#include "apps/candela/distributed.h"
#include "core/error.h"
#include "core/stats.h"
#include "core/files.h"
#include "film/image.h"
#include "render/frame_renderer.h"
#include "scene/loaders.h"

namespace candela {

void add_igi_options(CLI::App& cmd, IgiSettings& igi) {
  cmd.add_option("--vpl-paths", igi.vpl_paths, "IGI: light paths per frame (each leaves a VPL per diffuse hit)")
      ->capture_default_str();
  cmd.add_option("--vpl-pdf", igi.vpl_pdf, "IGI: which lights start paths: importance (2003) or power (2002)")
      ->capture_default_str();
  cmd.add_option("--interleave", igi.interleave, "IGI: N x N interleaved VPL sets (1, 3 or 5)")->capture_default_str();
  cmd.add_flag_callback("--no-filter", [&igi] { igi.filter = false; }, "IGI: no discontinuity filter");
  cmd.add_option("--vpl-clamp", igi.clamp_distance, "IGI: VPL distance clamp in metres (0: off, unbiased)")
      ->capture_default_str();
  cmd.add_option("--estimate-paths", igi.estimate_paths, "IGI: estimation paths per frame (from the frame's primary hits)")
      ->capture_default_str();
  cmd.add_option("--estimate-fraction", igi.estimate_fraction, "IGI: share of pixels tracing an estimation path (overrides --estimate-paths)")
      ->capture_default_str();
  cmd.add_option("--alpha", igi.alpha, "IGI: temporal smoothing of the light PDF (1: no smoothing)")->capture_default_str();
  cmd.add_option("--estimate-floor", igi.estimate_floor, "IGI: estimation light choice, weight of the base distribution")
      ->capture_default_str();
  cmd.add_option("--estimate-cache", igi.estimate_cache,
                 "IGI: the estimate picks lights with a light cache learnt frame by frame (else the PDF and the BVH)")
      ->capture_default_str();
  cmd.add_option("--vpl-temper", igi.vpl_temper, "IGI: VPL distribution ~ PDF^temper")->capture_default_str();
  cmd.add_option("--vpl-threshold", igi.vpl_threshold, "IGI: lights below this PDF get VPLs from the floor only")
      ->capture_default_str();
  cmd.add_option("--vpl-floor", igi.vpl_floor, "IGI: VPL distribution, weight of the base distribution")->capture_default_str();
  cmd.add_option("--vpl-whole", igi.vpl_whole, "IGI: lights with this share of the PDF get a whole path first")
      ->capture_default_str();
  cmd.add_option("--vpl-hold", igi.vpl_hold, "IGI: a light keeps the share its VPL count was dealt from while within this fraction")
      ->capture_default_str();
  cmd.add_flag_callback("--no-fast-attack", [&igi] { igi.fast_attack = false; },
                        "IGI: no fast attack (lights newly significant in the estimate rise with the smoothing only)");
  cmd.add_flag_callback("--no-still-average", [&igi] { igi.still_average = false; },
                        "IGI: keep smoothing with --alpha at a still view instead of averaging the estimate");
  cmd.add_option("--vpl-counts", igi.vpl_counts, "IGI: paths per light by 'dither' (stable) or 'diffusion' (error diffusion)")
      ->capture_default_str();
  cmd.add_option("--vpl-clusters", igi.clusters, "IGI: deal paths over this many light-BVH clusters (0: per light)")
      ->capture_default_str();
  cmd.add_flag_callback("--refine", [&igi] { igi.refine = true; }, "IGI: average fresh VPL sets while nothing changes");
  cmd.add_option("--reuse", igi.reuse,
                 "IGI: temporal reuse (the previous frames' irradiance reprojected, interleave sets rotated, pixels jittered)")
      ->capture_default_str();
  cmd.add_option("--reuse-frames", igi.reuse_frames, "IGI: while moving, frames the reused history holds at most")
      ->capture_default_str();
  cmd.add_flag_callback("--reseed-vpls", [&igi] { igi.reseed_vpls = true; }, "IGI: new VPLs every frame (flicker baseline)");
  cmd.add_option("--igi-warmup", igi.warmup, "render --integrator igi: frames before the one kept")->capture_default_str();
}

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
  walk->add_option("--edits", a.edits, "JSON list of timed scene edits (lights on/off, material colours)");
  walk->add_option("--resolution", a.resolution, "Frame size WIDTHxHEIGHT [scene setting, else 640x480]");
  walk->add_option("--seed", o.seed, "Random seed")->capture_default_str();
  walk->add_option("--threads", o.threads, "Worker threads (0: all cores)")->capture_default_str();
  walk->add_option("--max-depth", o.max_depth, "Maximum path depth, as pbrt-v4's maxdepth (1: direct light only)")
      ->capture_default_str();
  walk->add_option("--tile-size", o.tile_size, "Tile size in pixels (multiple of 4)")->capture_default_str();
  walk->add_option("--exposure", a.exposure, "PNG and video exposure in stops")->capture_default_str();
  walk->add_option("--fps", a.fps, "Frames per second along the camera path (0: the path's own; the video's rate)")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  walk->add_option("--image-every", a.image_every, "-o writes every Nth frame only (the video and CSV get all)")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  add_igi_options(*walk, o.igi);
  return walk;
}

std::vector<SceneEdit> load_scene_edits(const std::string& path, const Scene& scene) {
  std::ifstream in(path);
  if (!in || std::filesystem::is_directory(path)) throw_user_error("{}: cannot read the edits file", path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw_user_error("{}: malformed JSON: {}", path, e.what());
  }
  if (!j.is_array()) throw_user_error("{}: edits must be a JSON array of objects", path);
  std::vector<SceneEdit> edits;
  for (size_t i = 0; i < j.size(); ++i) {
    const auto& e = j[i];
    try {
      SceneEdit ed;
      ed.frame = e.at("frame").get<int>();
      if (ed.frame < 0) throw_user_error("{}: edit {}: frame {} is negative", path, i, ed.frame);
      if (e.contains("light")) {
        int64_t l = e.at("light").get<int64_t>();
        if (l < 0 || size_t(l) >= scene.lights.size())
          throw_user_error("{}: edit {}: light {} does not exist (the scene has {})", path, i, l, scene.lights.size());
        ed.light = uint32_t(l);
        ed.on = e.at("on").get<bool>();
      } else if (e.contains("material")) {
        const auto& m = e.at("material");
        if (m.is_number_integer()) {
          int64_t k = m.get<int64_t>();
          if (k < 0 || size_t(k) >= scene.materials.size())
            throw_user_error("{}: edit {}: material {} does not exist", path, i, k);
          ed.material = uint32_t(k);
        } else {
          const std::string name = m.get<std::string>();
          for (size_t k = 0; k < scene.materials.size(); ++k)
            if (scene.materials[k].name == name) ed.material = uint32_t(k);
          if (!ed.material) throw_user_error("{}: edit {}: no material named '{}'", path, i, name);
        }
        const auto& c = e.at("color");
        if (!c.is_array() || c.size() != 3) throw_user_error("{}: edit {}: color must be [r, g, b]", path, i);
        ed.color = Vec3f(c[0].get<float>(), c[1].get<float>(), c[2].get<float>());
        if (!is_finite(ed.color) || ed.color.x < 0 || ed.color.y < 0 || ed.color.z < 0 || max_component(ed.color) > 1)
          throw_user_error("{}: edit {}: color components must be in [0, 1]", path, i);
      } else {
        throw_user_error("{}: edit {}: needs \"light\" (with \"on\") or \"material\" (with \"color\")", path, i);
      }
      edits.push_back(ed);
    } catch (const nlohmann::json::exception& ex) {
      throw_user_error("{}: edit {}: {}", path, i, ex.what());
    }
  }
  std::stable_sort(edits.begin(), edits.end(), [](const SceneEdit& x, const SceneEdit& y) { return x.frame < y.frame; });
  return edits;
}

namespace {

std::string frame_path(const std::string& pattern, int frame) {
  char buf[4096];
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
  std::snprintf(buf, sizeof buf, pattern.c_str(), frame);  // the pattern was checked to hold one %d
#pragma GCC diagnostic pop
  return buf;
}



}  // namespace

int run_walk(WalkArgs& a) {
  RenderOptions& o = a.options;
  o.spp = 1;
  if (!a.resolution.empty()) std::tie(o.width, o.height) = parse_size(a.resolution);
  if (a.camera_path.empty() == a.camera.empty()) throw_user_error("walk: give one of --camera-path and --camera");
  // Outputs, checked before anything is rendered
  if (!a.output.empty()) {
    static const std::regex one_int("^([^%]|%%)*%0?[0-9]*d([^%]|%%)*$");
    if (!std::regex_match(a.output, one_int))
      throw_user_error("-o: '{}' must hold exactly one integer conversion such as %04d (e.g. out/%04d.png)", a.output);
    // The frames' folder is made when missing (its parent must exist); only rank 0 writes (MPI)
    const std::filesystem::path dir = std::filesystem::path(frame_path(a.output, 0)).parent_path();
    if (!is_worker() && !dir.empty() && !std::filesystem::exists(dir) &&
        std::filesystem::is_directory(dir.parent_path().empty() ? "." : dir.parent_path())) {
      std::error_code ec;
      std::filesystem::create_directory(dir, ec);
    }
    if (!is_worker()) check_output_file("-o", frame_path(a.output, 0), {".png", ".exr", ".pfm"});
    if (a.csv.empty()) a.csv = (dir.empty() ? std::filesystem::path("frames.csv") : dir / "frames.csv").string();
  }
  if (!a.csv.empty() && !is_worker()) check_output_file("--csv", a.csv, {".csv"});
  if (!a.video.empty() && !is_worker()) {
    check_output_file("--video", a.video, {".mp4"});
    if (a.video.find('\'') != std::string::npos) throw_user_error("--video: {}: the path must not contain a quote", a.video);
    if (std::system("command -v ffmpeg > /dev/null 2>&1") != 0)
      throw_user_error("--video: ffmpeg is not installed (Debian: apt-get install ffmpeg; scripts/setup.sh installs it)");
  }
  validate_igi_settings(o.igi);

  Scene scene = load_scene(a.scene);
  if (a.resolution.empty()) {
    o.width = scene.settings.width.value_or(o.width);
    o.height = scene.settings.height.value_or(o.height);
  }
  validate_options(o);
  // Poses
  const CameraPath* path = a.camera_path.empty() ? nullptr : &scene.find_camera_path(a.camera_path);
  const CameraDesc* still = a.camera.empty() ? nullptr : &scene.cameras[scene.find_camera(a.camera)];
  const double path_fps = path ? (a.fps > 0 ? a.fps : double(path->fps)) : 30.0;
  const int path_frames = path ? path->frame_count(path_fps) : 60;
  int first = 0, last = path_frames;  // [first, last)
  if (!a.frames.empty()) {
    char colon = 0, extra = 0;
    if (std::sscanf(a.frames.c_str(), "%d%c%d%c", &first, &colon, &last, &extra) != 3 || colon != ':' || first < 0 ||
        last <= first)
      throw_user_error("--frames: '{}' is not A:B with 0 <= A < B", a.frames);
    if (path && last > path_frames)
      throw_user_error("--frames: camera path '{}' has {} frames ({:.3g} s at {:g} fps); {} is past its end", path->name,
                       path_frames, path->duration(), path_fps, a.frames);
  }
  auto pose_at = [&](int f) {
    if (!path) return *still;
    return path->at(path->start_time() + float(double(f) / path_fps));
  };
  std::vector<SceneEdit> edits = a.edits.empty() ? std::vector<SceneEdit>{} : load_scene_edits(a.edits, scene);

  // Distributed (mpirun): every rank renders the same walk; rank 0 alone writes and prints
  check_ranks_agree(scene, command_line());
  o.farm = distributed_farm();
  const bool worker = is_worker();

  std::optional<tbb::global_control> limit;
  if (o.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, size_t(o.threads));
  FrameRenderer fr(scene, o);

  std::FILE* video = nullptr;
  if (!a.video.empty() && !worker) {
    const double fps = path_fps;
    const std::string cmd =
        fmt::format("ffmpeg -y -loglevel error -f rawvideo -pix_fmt rgb24 -s {}x{} -r {} -i - -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' -pix_fmt yuv420p -c:v libx264 '{}'",
                    o.width, o.height, fps, a.video);
    std::signal(SIGPIPE, SIG_IGN);  // a failing ffmpeg is reported below, not by killing us
    video = ::popen(cmd.c_str(), "w");
    if (!video) throw_user_error("--video: cannot start ffmpeg");
  }
  std::string csv =
      "frame,time_s,ms_total,ms_estimate,ms_vpls,ms_shading,ms_filter,vpls,vpl_paths,active_lights,pdf_change,vpls_kept,"
      "rays,shadow_rays,estimate_rays,accumulated\n";
  std::vector<double> ms;
  size_t next_edit = 0;
  bool interrupted = false;
  {
    SigintScope sigint;
    for (int f = first; f < last; ++f) {
      bool cancel = g_cancel.load();
      if (o.farm) o.farm->broadcast_value(cancel);  // the server's Ctrl-C stops every rank at the same frame
      if (cancel) {
        interrupted = true;
        break;
      }
      while (next_edit < edits.size() && edits[next_edit].frame <= f) {
        const SceneEdit& e = edits[next_edit++];
        if (e.light) fr.set_light_enabled(*e.light, e.on);
        if (e.material) fr.set_material_color(*e.material, e.color);
      }
      const Image& img = fr.render_frame(pose_at(f));
      const FrameStats& st = fr.stats();
      ms.push_back(st.ms_total);
      csv += fmt::format("{},{:.4f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{},{},{},{:.6g},{:.4f},{},{},{},{}\n", f,
                         path ? double(f) / path_fps : 0.0, st.ms_total, st.ms_estimate, st.ms_vpls,
                         st.ms_shading, st.ms_filter, st.vpls, st.vpl_paths, st.active_lights, st.pdf_change,
                         st.vpls_kept, st.rays.total_rays(), st.rays.shadow_rays, st.estimate_rays.total_rays(),
                         st.accumulated);
      if (worker) continue;
      if (!a.output.empty() && (f - first) % a.image_every == 0) {
        ImageWriteOptions wo;
        wo.exposure = a.exposure;
        write_image(frame_path(a.output, f), img, wo);
      }
      if (video) {
        const std::vector<unsigned char> rgb = encode_srgb8(img.pixels, a.exposure);
        if (std::fwrite(rgb.data(), 1, rgb.size(), video) != rgb.size()) {
          ::pclose(video);
          throw_user_error("--video: ffmpeg stopped taking frames for {}", a.video);
        }
      }
    }
  }
  if (worker) return 0;
  if (video && ::pclose(video) != 0) throw_user_error("--video: ffmpeg failed writing {}", a.video);
  if (!a.csv.empty()) write_file_atomic(a.csv, csv);

  std::vector<double> fps;
  for (double m : ms) fps.push_back(m > 0 ? 1000.0 / m : 0.0);
  std::printf("%s%s: %zu frames at %dx%d (%s), igi with %u paths (%s), %dx%d interleave%s\n",
              interrupted ? "interrupted: " : "", scene.source.c_str(), ms.size(), o.width, o.height,
              path ? fmt::format("camera path '{}'", path->name).c_str() : fmt::format("camera '{}'", still->name).c_str(),
              o.igi.vpl_paths, o.igi.vpl_pdf.c_str(), o.igi.interleave, o.igi.interleave, o.igi.filter ? " + filter" : "");
  std::printf("  BVH built in %.2f s; frame time median %.1f ms, 95th percentile %.1f ms; fps median %.2f, 5th percentile %.2f\n",
              fr.accel_seconds(), percentile(ms, 0.5), percentile(ms, 0.95), percentile(fps, 0.5), percentile(fps, 0.05));
  if (o.farm && !ms.empty()) {
    const FarmStats fs = o.farm->stats();
    const double frames = double(ms.size());
    std::printf("  distributed over %d processes: per frame %.1f KB to the workers, %.1f KB back (%.1f KB per tile); server "
                "busy %.1f%% of the tile phase\n",
                o.farm->size(), double(fs.bytes_to_workers) / 1e3 / frames, double(fs.bytes_to_server) / 1e3 / frames,
                fs.tiles ? double(fs.bytes_to_workers + fs.bytes_to_server) / 1e3 / double(fs.tiles) : 0.0,
                fs.run_seconds > 0 ? 100 * fs.server_busy_seconds / fs.run_seconds : 0.0);
  }
  if (!a.output.empty()) std::printf("  wrote %s", frame_path(a.output, first).c_str());
  if (!a.output.empty() && ms.size() > 1) {
    const int last_written = first + (int(ms.size()) - 1) / a.image_every * a.image_every;
    if (last_written > first)
      std::printf(" .. %s%s", frame_path(a.output, last_written).c_str(),
                  a.image_every > 1 ? fmt::format(" (every {})", a.image_every).c_str() : "");
  }
  if (!a.csv.empty()) std::printf("%s%s", a.output.empty() ? "  wrote " : ", ", a.csv.c_str());
  if (!a.video.empty()) std::printf(", %s", a.video.c_str());
  if (!a.output.empty() || !a.csv.empty()) std::printf("\n");
  return interrupted ? 130 : 0;
}

}  // namespace candela
