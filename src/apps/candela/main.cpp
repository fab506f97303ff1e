// candela: the command-line front end (render, walk, view, compare, info, converge, master, generate, export).
//
// Exit codes: 0 success, 2 bad input (one line on stderr naming the file or option and the problem),
// 130 / 143 render interrupted by Ctrl-C (SIGINT) / SIGTERM (what was rendered so far is written first,
// and one line on stderr says so).
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <thread>

#include "apps/candela/converge.h"
#include "apps/candela/export.h"
#include "apps/candela/generate.h"
#include "apps/candela/view_state.h"
#include "apps/candela/walk.h"
#include "apps/viewer/viewer.h"
#include "apps/candela/cli_common.h"
#include "apps/candela/distributed.h"
#include "accel/accel.h"
#include "core/error.h"
#include "core/memory.h"
#include "film/compare.h"
#include "film/image.h"
#include "integrators/integrator.h"
#include "lights/lightsamplers.h"
#include "render/frame_renderer.h"
#include "render/renderer.h"
#include "render/visibility.h"
#include "scene/loaders.h"

namespace candela {
namespace {


// ", 1 distant, 1 environment" when the scene has lights at infinity, else "".
std::string daylight_counts(const LightCounts& lc) {
  if (lc.distant + lc.infinite == 0) return "";
  return fmt::format(", {} distant, {} environment", lc.distant, lc.infinite);
}


std::string human_count(double v) {
  if (v >= 1e9) return fmt::format("{:.2f}G", v / 1e9);
  if (v >= 1e6) return fmt::format("{:.2f}M", v / 1e6);
  if (v >= 1e3) return fmt::format("{:.1f}k", v / 1e3);
  return fmt::format("{:.0f}", v);
}

struct RenderArgs {
  std::string scene = "builtin:default";
  bool scene_given = false;
  bool integrator_given = false, light_sampler_given = false, max_depth_given = false;  // else the scene's render section
  // --integrator and --light-sampler as given, read through their tables once the scene is loaded
  // (apply_scene_settings)
  std::string integrator = name(IntegratorKind::Path), light_sampler = name(kCliLightSampler);
  std::optional<IgiBadName> igi_bad_name;  // an IGI mode's name outside its table (told for --integrator igi)
  std::string view;  // a view file (viewer screenshots): pose, settings and edits
  std::string camera_path;
  std::optional<float> path_time;
  std::optional<int> path_frame;
  std::vector<std::string> outputs;
  std::string resolution;
  std::string stats;
  float exposure = 0;
  RenderOptions options;
  std::optional<int> spp;
  bool checkpoint_every_given = false;
  bool no_progress = false;
};

// -o, --stats, --checkpoint: fail before rendering when an output could not be written afterwards.
// Only rank 0 writes (MPI): the workers' machines need not have the output folders.
void check_render_outputs(RenderArgs& a) {
  const RenderOptions& o = a.options;
  if (a.outputs.empty()) a.outputs = {"candela.exr", "candela.png"};
  if (!is_worker()) {
    for (const auto& out : a.outputs) check_output_file("-o", out, {".exr", ".pfm", ".png"});
    if (!a.stats.empty()) check_output_file("--stats", a.stats, {".json"});
    // Checkpoints are written after passes: a folder where none can be made must fail now, not then
    if (!o.checkpoint.empty()) check_output_file("--checkpoint", o.checkpoint, {});
  }
  if (a.checkpoint_every_given && o.checkpoint.empty())
    throw_user_error("--checkpoint-every: needs --checkpoint FILE (where to save)");
}

// --camera-path: a pose on a walkthrough becomes one more camera, the one rendered.
void add_camera_path_pose(RenderArgs& a, Scene& scene) {
  RenderOptions& o = a.options;
  if (!a.camera_path.empty()) {
    if (!o.camera.empty()) throw_user_error("--camera and --camera-path: give one of them");
    scene.cameras.push_back(camera_path_pose(scene, a.camera_path, a.path_time, a.path_frame));
    o.camera = scene.cameras.back().name;
  } else if (a.path_time || a.path_frame) {
    throw_user_error("--path-time and --path-frame need --camera-path");
  }
}

// --view: the view's pose, settings and edits replace the command line's; checked against the scene
// as loaded, before any edit. Its size becomes `size`; its edits go on the scene, or for IGI into
// `prepare` (the frame loop keeps every light's emission as loaded).
ViewState apply_view(RenderArgs& a, Scene& scene, std::optional<std::pair<int, int>>& size,
                     std::function<void(FrameRenderer&)>& prepare) {
  RenderOptions& o = a.options;
  ViewState view = load_view_state(a.view, &scene);
  if (!o.camera.empty() || !a.camera_path.empty()) throw_user_error("--view and --camera / --camera-path: give one of them");
  scene.cameras.push_back(view.pose);
  o.camera = view.pose.name;
  const RenderOptions& v = view.options;
  size = {v.width, v.height};
  o.integrator = v.integrator;
  o.light_sampler = v.light_sampler;
  o.igi = v.igi;
  o.seed = v.seed;
  o.max_depth = v.max_depth;
  a.spp = v.integrator == IntegratorKind::Igi ? 1 : v.spp;
  if (a.exposure == 0) a.exposure = view.exposure;
  if (o.integrator == IntegratorKind::Igi) prepare = [edits = view.edits](FrameRenderer& fr) { apply_scene_edits(edits, fr); };
  else apply_scene_edits(view.edits, scene);
  return view;
}

// The scene's render section where the command line (or the view) is silent: size, spp, and without
// a view its integrator, light sampler and depth (docs/SCENE_FORMAT.md), checked like options; without
// a view, the command line's integrator and light sampler read by name (IGI selects no light: a name
// it would not use is not checked).
void apply_scene_settings(RenderArgs& a, const Scene& scene, const std::optional<std::pair<int, int>>& size, bool view) {
  RenderOptions& o = a.options;
  std::tie(o.width, o.height) = image_size(size, scene, {o.width, o.height});
  if (a.spp) o.spp = *a.spp;
  else if (o.time_seconds > 0) o.spp = 0;
  else o.spp = scene.settings.spp.value_or(o.spp);
  const RenderSettings& rs = scene.settings;
  if (!view && !a.integrator_given && rs.integrator) {
    const std::optional<IntegratorKind> kind = find_enum<IntegratorKind>(*rs.integrator);
    if (!kind)
      throw_user_error("{}: render.integrator '{}' is not one of {}", scene.source, *rs.integrator, fmt::join(integrator_names(), ", "));
    o.integrator = *kind;
  } else if (!view) {
    o.integrator = parse_integrator(a.integrator);
  }
  if (!view && !a.light_sampler_given && rs.light_sampler) {
    const std::optional<LightSamplerKind> kind = find_enum<LightSamplerKind>(*rs.light_sampler);
    if (!kind)
      throw_user_error("{}: render.light_sampler '{}' is not one of {}", scene.source, *rs.light_sampler,
                       fmt::join(light_sampler_names(), ", "));
    o.light_sampler = *kind;
  } else if (!view && o.integrator != IntegratorKind::Igi) {
    o.light_sampler = parse_light_sampler(a.light_sampler);
  }
  if (!view && !a.max_depth_given && rs.max_depth) o.max_depth = *rs.max_depth;  // range-checked by the loader
}

// The summary on stdout: size, scene, time, rays, and what the estimate, the cache and the guide did.
void print_render_summary(const RenderArgs& a, const Scene& scene, const RenderResult& r) {
  const RenderOptions& o = a.options;
  LightCounts lc = count_lights(scene);
  const RayCounters& c = r.counters;
  // Rays per second over the whole render time, the estimation pass's rays included.
  const double all_rays = double(c.total_rays() + r.estimate_counters.total_rays());
  double rays_per_s = r.render_seconds > 0 ? all_rays / r.render_seconds : 0.0;
  std::printf("%s%s: %dx%d, camera '%s', %s + %s light sampler, max depth %d\n", r.interrupted ? "interrupted: " : "",
              scene.source.c_str(), o.width, o.height, r.camera.c_str(), r.integrator.c_str(), r.light_sampler.c_str(),
              o.max_depth);
  std::printf("  %zu triangles, %zu lights (%zu area, %zu point, %zu spot%s); loaded in %.2f s, BVH built in %.2f s, "
              "peak memory %.0f MB\n",
              scene.triangle_count(), lc.total(), lc.area, lc.point, lc.spot, daylight_counts(lc).c_str(), r.load_seconds, r.accel_seconds,
              double(peak_memory_bytes()) / 1e6);
  if (r.processes > 1)
    std::printf("  rendered by %d processes (rank 0 the server): %llu tiles, %.1f MB to the workers, %.1f MB back, "
                "server busy %.1f%% of the farm's %.2f s\n",
                r.processes, static_cast<unsigned long long>(r.farm.tiles), double(r.farm.bytes_to_workers) / 1e6,
                double(r.farm.bytes_to_server) / 1e6,
                r.farm.run_seconds > 0 ? 100 * r.farm.server_busy_seconds / r.farm.run_seconds : 0.0, r.farm.run_seconds);
  if (r.resumed_spp > 0) std::printf("  resumed at %u spp from %s\n", r.resumed_spp, o.resume.c_str());
  std::printf("  %u spp (%s samples) in %.2f s: %s rays/s (%s camera, %s bounce, %s shadow)", r.spp_completed,
              human_count(double(c.samples)).c_str(), r.render_seconds, human_count(rays_per_s).c_str(),
              human_count(double(c.camera_rays)).c_str(), human_count(double(c.bounce_rays)).c_str(),
              human_count(double(c.shadow_rays)).c_str());
  if (c.nonfinite) std::printf("; %llu non-finite samples dropped", static_cast<unsigned long long>(c.nonfinite));
  if (r.estimate_seconds > 0 || !o.importance_in.empty())
    std::printf("\n  view importance: estimate %.2f s (%.0f%% of the time, %s paths), %zu of %zu lights active%s",
                r.estimate_seconds, r.render_seconds > 0 ? 100 * r.estimate_seconds / r.render_seconds : 0.0,
                human_count(double(r.estimate_counters.samples)).c_str(), r.active_lights, scene.lights.size(),
                r.cut_share > 0 ? fmt::format(", {:.2f}% of the estimate cut", 100 * r.cut_share).c_str() : "");
  if (r.light_sampler == name(LightSamplerKind::Cache))
    std::printf("\n  light cache: %zu cells of %.3g (%zu with a raised floor, %zu the floor alone), %zu entries, %.1f cut "
                "nodes/cell (%.1f near), %.1f KB (%.0f bytes/cell), built in %.3f s",
                r.cache.cells, double(r.cache.cell_size), r.cache.raised_floor_cells, r.cache.floor_only_cells, r.cache.entries,
                r.cache.cells ? double(r.cache.cut_nodes) / double(r.cache.cells) : 0.0,
                r.cache.cells ? double(r.cache.near_nodes) / double(r.cache.cells) : 0.0,
                double(r.cache.bytes) / 1e3, r.cache.cells ? double(r.cache.bytes) / double(r.cache.cells) : 0.0,
                r.cache_build_seconds);
  if (o.guide.enabled && r.integrator == name(IntegratorKind::Path))
    std::printf("\n  guide: %zu of %zu cells of %.3g guided, %.1f leaves/cell, %s training samples, %.1f KB (%.0f bytes/cell), "
                "built in %.3f s",
                r.guide.cells, r.guide.learnt_cells, double(r.guide.cell_size),
                r.guide.cells ? double(r.guide.leaves) / double(r.guide.cells) : 0.0, human_count(double(r.guide.samples)).c_str(),
                double(r.guide.bytes) / 1e3, r.guide.cells ? double(r.guide.bytes) / double(r.guide.cells) : 0.0,
                r.guide_build_seconds);
  if (c.nee_rays > 0)
    std::printf("\n  light-sampler shadow rays: %s, %.1f%% reached their light", human_count(double(c.nee_rays)).c_str(),
                100.0 * double(c.nee_rays_unoccluded) / double(c.nee_rays));
  std::printf("\n  wrote %s\n", fmt::format("{}", fmt::join(a.outputs, ", ")).c_str());
}

int run_render(RenderArgs& a) {
  RenderOptions& o = a.options;

  // Options and outputs, checked before anything is loaded
  check_render_outputs(a);
  std::optional<std::pair<int, int>> size = parse_resolution(a.resolution);
  if (!a.view.empty() && !a.scene_given) {
    const std::string named = load_view_scene(a.view);
    if (!named.empty()) a.scene = named;
  }

  // Scene, view and settings
  const auto t_load = std::chrono::steady_clock::now();
  Scene scene = load_scene(a.scene);
  const double load_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_load).count();
  add_camera_path_pose(a, scene);
  std::optional<ViewState> view;
  std::function<void(FrameRenderer&)> prepare;
  if (!a.view.empty()) view = apply_view(a, scene, size, prepare);
  apply_scene_settings(a, scene, size, view.has_value());
  validate_options(o);
  if (!o.camera.empty()) scene.find_camera(o.camera);  // fail before building anything
  o.progress = o.progress && ::isatty(STDERR_FILENO);

  // Distributed (mpirun): every rank must render the same thing; rank 0 alone writes and prints
  check_ranks_agree(scene, command_line());
  o.farm = distributed_farm();
  if (!o.checkpoint.empty() || !o.resume.empty()) {
    if (o.integrator == IntegratorKind::Igi) throw_user_error("--checkpoint / --resume: only for the path tracer and BDPT");
    o.checkpoint_key = render_checkpoint_key(scene, command_line());
  }

  // Render
  RenderResult r;
  {
    InterruptScope interrupt;
    o.cancel = &g_cancel;
    // The frame loop checks the IGI settings; a mode's name it never saw is told as it would tell it (the
    // view's settings replace the command line's)
    if (o.integrator == IntegratorKind::Igi && a.igi_bad_name && !view) validate_igi_settings(o.igi, a.igi_bad_name);
    r = o.integrator == IntegratorKind::Igi ? render_igi(scene, o, prepare) : render(scene, o);
  }
  r.load_seconds = load_seconds;
  if (is_worker()) return 0;  // the server writes the outputs

  // Outputs and the summary
  Image img = r.image();
  for (const auto& out : a.outputs) {
    ImageWriteOptions wo;
    wo.exposure = a.exposure;
    size_t bad = write_image(out, img, wo);
    if (bad) std::fprintf(stderr, "candela: warning: %s: %zu non-finite pixels written as black\n", out.c_str(), bad);
  }
  if (!a.stats.empty()) write_stats_json(a.stats, scene, o, r);
  print_render_summary(a, scene, r);
  if (!r.interrupted) return 0;
  std::fflush(stdout);
  report_interrupt(fmt::format("wrote the {} spp rendered to {}{}", r.spp_completed, fmt::join(a.outputs, ", "),
                               a.stats.empty() ? "" : " and " + a.stats));
  return interrupted_exit_code();
}

int run_compare(const std::string& a_path, const std::string& b_path, const std::string& error_png, float max_error) {
  if (!error_png.empty()) check_output_file("--error-image", error_png, {".png", ".exr", ".pfm"});
  Image a = read_image(a_path), b = read_image(b_path);
  if (a.width != b.width || a.height != b.height)
    throw_user_error("{}: size {}x{} differs from {} ({}x{})", a_path, a.width, a.height, b_path, b.width, b.height);
  // An error measure over NaN or infinite pixels means nothing: say which image has them
  for (const auto& [path, img] : {std::pair<const std::string&, const Image&>{a_path, a}, {b_path, b}}) {
    size_t bad = 0;
    for (const Vec3f& p : img.pixels) bad += is_finite(p) ? 0 : 1;
    if (bad) throw_user_error("{}: {} of {} pixels are NaN or infinite", path, bad, img.pixels.size());
  }
  ImageComparison c = compare_images(a, b);
  std::printf("rmse %.6g\nrelmse %.6g\nmean %.6g %.6g\nmax_abs_error %.6g\nmean_abs_error %.6g\n", c.rmse, c.relmse,
              c.mean_a, c.mean_b, c.max_abs_error, c.mean_abs_error);
  std::printf("worst_pixel_share %.4g at %d,%d\nworst_10_share %.4g\n", c.worst_pixel_share, c.worst_x, c.worst_y,
              c.worst_10_share);
  // With the master's variance file beside the reference: the RMSE without the reference's own noise
  if (const double v = mean_reference_variance(b_path, b); v >= 0)
    std::printf("rmse_corrected %.6g\n", noise_corrected_rmse(c.rmse, v));
  if (!error_png.empty()) write_image(error_png, error_false_colour(a, b, max_error));
  return 0;
}

int run_info(const std::string& path, const std::string& camera) {
  Scene scene = load_scene(path);
  if (!camera.empty()) scene.find_camera(camera);
  LightCounts lc = count_lights(scene);
  Bounds3f b = scene.bounds();
  size_t emissive_tris = scene.area_triangles.size();
  std::printf("scene %s\n", scene.source.c_str());
  std::printf("triangles %zu (%zu meshes, %zu emissive)\n", scene.triangle_count(), scene.meshes.size(), emissive_tris);
  std::printf("materials %zu, textures %zu\n", scene.materials.size(), scene.textures.size());
  std::printf("lights %zu: %zu area, %zu point, %zu spot%s\n", lc.total(), lc.area, lc.point, lc.spot,
              daylight_counts(lc).c_str());
  for (const Light& l : scene.lights)
    if (const auto* d = std::get_if<DistantLight>(&l))
      fmt::print("sun: {:.1f} degrees above the horizon, azimuth {:.1f} (from north through east), {:.3g} W/m^2, disc {:.2f} degrees\n",
                 std::asin(std::clamp(double(d->direction.y), -1.0, 1.0)) * 180 / kPiD,
                 std::fmod(std::atan2(double(d->direction.x), -double(d->direction.z)) * 180 / kPiD + 360, 360.0),
                 double(luminance(d->irradiance)), 2 * std::acos(double(d->cos_max)) * 180 / kPiD);
  for (const Environment& e : scene.environments)
    fmt::print("environment: {} ({}), mean radiance {:.3g}\n", e.name, e.is_constant() ? "constant" : fmt::format("{}x{}", e.width, e.height),
               double(luminance(environment_mean(e))));
  if (!scene.portals.empty()) fmt::print("portals {} (windows the sun and the sky are sampled through)\n", scene.portals.size());
  fmt::print("bounds ({:.4g}, {:.4g}, {:.4g}) - ({:.4g}, {:.4g}, {:.4g})\n", b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y, b.hi.z);
  std::fflush(stdout);
  std::printf("cameras %zu:", scene.cameras.size());
  for (const auto& c : scene.cameras) std::printf(" %s", c.name.c_str());
  std::printf("\n");
  std::printf("camera paths %zu:", scene.camera_paths.size());
  for (const auto& p : scene.camera_paths)
    fmt::print(" {} ({:.2f} s, {} frames at {:g} fps{})", p.name, p.duration(), p.frame_count(), p.fps,
               p.animation ? ", glTF animation" : "");
  std::printf("\n");
  if (!camera.empty()) {
    const CameraDesc& c = scene.cameras[scene.find_camera(camera)];
    Accel accel(scene);
    const std::vector<uint8_t> seen = unoccluded_lights(scene, accel, c.eye);
    const size_t n = size_t(std::count(seen.begin(), seen.end(), uint8_t(1)));
    std::printf("lights unoccluded from camera '%s' %zu of %zu (%.2f%%)\n", c.name.c_str(), n, seen.size(),
                seen.empty() ? 0.0 : 100.0 * double(n) / double(seen.size()));
  }
  return 0;
}

// View-importance options (Wald et al. 2003 sec. 4), shared by every command that renders.
void add_importance_options(CLI::App& cmd, RenderOptions& o) {
  static const std::map<std::string, ImportanceMode> modes = name_map<ImportanceMode>();
  cmd.add_option("--importance-mode", o.importance.mode,
                 "importance samplers: 'unbiased' (floor mixture with power) or 'threshold' (lights below the "
                 "threshold share get zero, as in the paper)")
      ->transform(CLI::CheckedTransformer(modes, CLI::ignore_case))
      ->capture_default_str();
  cmd.add_option("--importance-floor", o.importance.floor, "unbiased mode: weight of the base distribution (half power, half uniform) mixed into the estimate's")
      ->check(CLI::Range(0.0f, 1.0f))
      ->capture_default_str();
  cmd.add_option("--importance-threshold", o.importance.threshold, "threshold mode: minimum share of the image")
      ->check(CLI::Range(0.0f, 1.0f))
      ->capture_default_str();
  cmd.add_option("--estimate-ppp", o.importance.paths_per_pixel,
                 "estimation paths per pixel (below 1: that fraction of the pixels)")
      ->check(CLI::Range(1e-4, 1024.0))
      ->capture_default_str();
  static const std::map<std::string, ImportanceBVHWeights> bvh_weights = name_map<ImportanceBVHWeights>();
  cmd.add_option("--importance-bvh-weights", o.importance.bvh_weights,
                 "importance-bvh: weigh tree lights by power x estimated visibility, or by estimated share")
      ->transform(CLI::CheckedTransformer(bvh_weights, CLI::ignore_case))
      ->capture_default_str();
  cmd.add_option("--cache-cell", o.cache.cell_size,
                 "cache: cell edge in scene units (0: --cache-cell-factor x the median distance of the first hits)")
      ->check(CLI::Range(0.0f, 1e6f))
      ->capture_default_str();
  cmd.add_option("--cache-cell-factor", o.cache.cell_factor, "cache: automatic cell edge relative to the view")
      ->check(CLI::Range(1e-4f, 10.0f))
      ->capture_default_str();
  cmd.add_option("--cache-floor", o.cache.floor, "cache: weight of the floor (the cell's cut of the light BVH) in a well-learnt cell")
      ->check(CLI::Range(1e-4f, 1.0f))
      ->capture_default_str();
  cmd.add_option("--cache-global-floor", o.cache.global_floor,
                 "cache: weight of half power, half uniform inside the global table (and of power in the fallback BVH)")
      ->check(CLI::Range(1e-4f, 1.0f))
      ->capture_default_str();
  cmd.add_option("--cache-learn-paths", o.cache.min_paths, "cache: learning paths at least (more per pixel on small images)")
      ->check(CLI::Range(0u, 1u << 30))
      ->capture_default_str();
  cmd.add_option("--cache-refine", o.cache.refine_spp,
                 "cache: the path tracer's first this many samples per pixel refine the cells after every pass (0: off)")
      ->check(CLI::Range(0u, 1u << 20))
      ->capture_default_str();
  cmd.add_option("--cache-floor-global", o.cache.floor_global,
                 "cache: share of the view's global table inside a cell's floor (the rest: the cell's cut of the light BVH)")
      ->check(CLI::Range(0.0f, 1.0f))
      ->capture_default_str();
  cmd.add_option("--cache-cut", o.cache.cut_nodes, "cache: nodes of each cell's cut of the light BVH (the floor)")
      ->check(CLI::Range(1u, 4096u))
      ->capture_default_str();
  cmd.add_option("--cache-unseen", o.cache.unseen,
                 "cache: a cell whose unseen share (Good-Turing) exceeds this takes at least that share as its floor")
      ->check(CLI::Range(0.0f, 1.0f))
      ->capture_default_str();
  cmd.add_flag("!--no-cache-select", o.cache.select,
               "cache: keep the fixed floor rule instead of choosing each cell's floor weight by its learnt second moment");
  cmd.add_option("--cache-confidence", o.cache.confidence,
                 "cache: a cell with N learning rays gives the floor max(floor, c / (c + N))")
      ->check(CLI::Range(0.0f, 1e6f))
      ->capture_default_str();
  cmd.add_option("--cache-neighbours", o.cache.neighbour_weight, "cache: weight of the neighbouring cells' mean")
      ->check(CLI::Range(0.0f, 100.0f))
      ->capture_default_str();
  cmd.add_option("--cache-lights", o.cache.max_lights, "cache: most lights a cell keeps")
      ->check(CLI::Range(1u, 4096u))
      ->capture_default_str();
  cmd.add_option("--importance-out", o.importance_out, "Save the view-importance estimate (.json)");
  cmd.add_option("--importance-in", o.importance_in, "Use this saved estimate instead of estimating");
}

// Path guiding of the path tracer's bounces (integrators/guide/guide.h, docs/GUIDING.md).
void add_guide_options(CLI::App& cmd, RenderOptions& o) {
  o.guide.enabled = kCliGuide;
  cmd.add_flag("--guide,!--no-guide", o.guide.enabled,
               "path tracer: guide the bounces by the incident light its first passes learn per cell (--no-guide: BSDF "
               "sampling alone)")
      ->capture_default_str();
  cmd.add_option("--guide-alpha", o.guide.alpha, "guide: probability of drawing the guide at a guided vertex (else the BSDF)")
      ->check(CLI::Range(0.0f, 0.95f))
      ->capture_default_str();
  cmd.add_option("--guide-train", o.guide.train_spp,
                 "guide: the first this many samples per pixel train it (rebuilt after every whole pass)")
      ->check(CLI::Range(0u, 1u << 20))
      ->capture_default_str();
  cmd.add_option("--guide-cell", o.guide.cell_size,
                 "guide: cell edge in scene units (0: --guide-cell-factor x the median distance of the first hits)")
      ->check(CLI::Range(0.0f, 1e6f))
      ->capture_default_str();
  cmd.add_option("--guide-cell-factor", o.guide.cell_factor, "guide: automatic cell edge relative to the view")
      ->check(CLI::Range(1e-4f, 10.0f))
      ->capture_default_str();
  cmd.add_option("--guide-neighbours", o.guide.neighbour_weight,
                 "guide: weight of each sample of the 26 neighbouring cells against the cell's own")
      ->check(CLI::Range(0.0f, 100.0f))
      ->capture_default_str();
  cmd.add_option("--guide-min-samples", o.guide.min_samples, "guide: training samples a cell needs (with its neighbours')")
      ->check(CLI::Range(1u, 1u << 30))
      ->capture_default_str();
  cmd.add_option("--guide-split", o.guide.split, "guide: a quadtree node with more of its cell's energy than this is split")
      ->check(CLI::Range(1e-4f, 1.0f))
      ->capture_default_str();
  cmd.add_option("--guide-split-samples", o.guide.split_samples, "guide: ... and at least this many training samples")
      ->check(CLI::Range(1u, 1u << 30))
      ->capture_default_str();
  cmd.add_flag("--guide-rr,!--no-guide-rr", o.guide.rr,
               "guide: Russian roulette by the cells' learnt radiance against the pixel's (--no-guide-rr: by the throughput)")
      ->capture_default_str();
  cmd.add_option("--guide-rr-threshold", o.guide.rr_threshold,
                 "guide: paths expected to bring less than this share of their pixel's estimate play Russian roulette")
      ->check(CLI::Range(1e-3f, 1e3f))
      ->capture_default_str();
  cmd.add_option("--guide-rr-min", o.guide.rr_min, "guide: the least survival probability of its Russian roulette")
      ->check(CLI::Range(1e-3f, 1.0f))
      ->capture_default_str();
}

// One line on stderr. In a distributed run an error on any rank stops every rank at once (the others
// may be waiting for it); rank 0 says it plainly, a worker names itself, and waits a moment so that an
// error every rank has is said once, by rank 0.
void fail(const std::string& message) {
  MpiSession* mpi = mpi_session();
  if (!mpi || mpi->size() == 1) {
    std::fprintf(stderr, "candela: %s\n", message.c_str());
    return;
  }
  if (mpi->rank() == 0) mpi->abort(message, 2);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  mpi->abort(fmt::format("rank {} ({}): {}", mpi->rank(), mpi->host(), message), 2);
}

// `candela render`, its options bound to `ra` (and the MPI session's to `mpi`).
CLI::App* add_render_command(CLI::App& app, RenderArgs& ra, MpiSettings& mpi) {
  RenderOptions& o = ra.options;
  // The CLI's default (cli_common.h): the light cache (--light-sampler's name, ra.light_sampler, too).
  o.light_sampler = kCliLightSampler;
  auto* render = app.add_subcommand("render", "Render a scene to EXR/PFM/PNG images");
  render->add_option("scene", ra.scene, "Scene file (.obj, .gltf, .glb, .json) or builtin:NAME (default, furnace)")
      ->capture_default_str()
      ->each([&ra](const std::string&) { ra.scene_given = true; });
  render->add_option("--view", ra.view, "Render the view of a viewer screenshot's .json (pose, settings, edits)");
  render->add_option("-o,--output", ra.outputs, "Output image(s): .exr, .pfm or .png; repeatable [candela.exr candela.png]");
  render->add_option("--spp", ra.spp, "Samples per pixel [scene setting, else 16; 0 with --time: no limit]");
  render->add_option("--time", o.time_seconds, "Wall-time limit in seconds for the passes (stops at --spp too)");
  render->add_option("--integrator", ra.integrator, "Integrator: " + fmt::format("{}", fmt::join(integrator_names(), ", ")))
      ->capture_default_str();
  render->add_option("--light-sampler", ra.light_sampler,
                     "Light selection: " + fmt::format("{}", fmt::join(light_sampler_names(), ", ")))
      ->capture_default_str();
  add_resolution_option(*render, ra.resolution);
  render->add_option("--camera", o.camera, "Camera name [the scene's first camera]");
  render->add_option("--camera-path", ra.camera_path, "Render a pose of this walkthrough (JSON camera_paths, glTF camera animations)");
  render->add_option("--path-time", ra.path_time, "With --camera-path: time in seconds along the path [its start]");
  render->add_option("--path-frame", ra.path_frame, "With --camera-path: frame index (time = frame / the path's fps)")
      ->check(CLI::NonNegativeNumber);
  add_seed_threads_depth_options(*render, o);
  render->add_option("--tile-size", o.tile_size, "Tile size in pixels (multiple of 4)")->capture_default_str();
  render->add_option("--packet", o.packet_width, "Camera-ray packet width: 8 or 16 (0: widest native)")->capture_default_str();
  render->add_option("--exposure", ra.exposure, "PNG exposure in stops")->check(CLI::Range(-kMaxExposureStops, kMaxExposureStops))->capture_default_str();
  render->add_option("--stats", ra.stats, "Write render statistics to this .json file");
  render->add_option("--checkpoint", o.checkpoint,
                     "Save the film to this file after whole passes (at most every --checkpoint-every seconds), to --resume from");
  render->add_option("--checkpoint-every", o.checkpoint_seconds, "Seconds between checkpoints")
      ->check(CLI::Range(0.0, 1e9))
      ->capture_default_str();
  render->add_option("--resume", o.resume, "Continue the render saved in this checkpoint (same scene and options; a larger --spp goes on)");
  render->add_option("--mpi-timeout", mpi.timeout_seconds,
                     "Distributed: a rank silent this long (hung or dead) stops the job with a message (0: wait forever)")
      ->check(CLI::Range(0.0, 1e9))
      ->capture_default_str();
  add_importance_options(*render, o);
  add_guide_options(*render, o);
  add_igi_options(*render, o.igi, ra.igi_bad_name);
  render->add_flag("--no-progress", ra.no_progress, "Do not draw the progress bar");
  return render;
}

// `candela compare` and `candela info`.
struct CompareArgs {
  std::string a, b, error_png;
  float max_error = 0;
};
CLI::App* add_compare_command(CLI::App& app, CompareArgs& c) {
  auto* compare = app.add_subcommand("compare", "Compare two images: RMSE, relMSE, means");
  compare->add_option("image", c.a, "Test image (.exr, .pfm, .png)")->required();
  compare->add_option("reference", c.b, "Reference image")->required();
  compare->add_option("--error-image", c.error_png, "Write a false-colour per-pixel error image (.png)");
  compare->add_option("--max-error", c.max_error, "Error shown as the top colour (0: 99th percentile)");
  return compare;
}
struct InfoArgs {
  std::string scene, camera;
};
CLI::App* add_info_command(CLI::App& app, InfoArgs& i) {
  auto* info = app.add_subcommand("info", "Print a scene's triangles, lights by kind, cameras and bounds");
  info->add_option("scene", i.scene, "Scene file or builtin:NAME")->required();
  info->add_option("--camera", i.camera, "Also count the lights unoccluded from this camera's eye (shadow rays)");
  return info;
}

// Parses the command line into the commands' arguments; nullopt to go on, else the exit code: after
// --help or --version (0), or a bad command line (2, one line on stderr naming the mistyped command).
std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // A mistyped command ("renderr"): say so, rather than CLI11's "A subcommand is required"
    if (argc > 1 && argv[1][0] != '-') {
      std::vector<std::string> names;
      for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) names.push_back(sub->get_name());
      if (std::find(names.begin(), names.end(), std::string(argv[1])) == names.end()) {
        std::fprintf(stderr, "candela: unknown command '%s' (commands: %s; see candela --help)\n", argv[1],
                     fmt::format("{}", fmt::join(names, ", ")).c_str());
        return 2;
      }
      // ... or its second word ("export mitsuba"), for the commands made of two
      const CLI::App* cmd = app.get_subcommand(argv[1]);
      std::vector<std::string> subs;
      for (const CLI::App* sub : cmd->get_subcommands([](const CLI::App*) { return true; })) subs.push_back(sub->get_name());
      if (!subs.empty() && (argc < 3 || std::find(subs.begin(), subs.end(), std::string(argv[2])) == subs.end())) {
        const std::string list = fmt::format("{}", fmt::join(subs, ", "));
        if (argc < 3) std::fprintf(stderr, "candela: %s needs one of: %s (see candela %s --help)\n", argv[1], list.c_str(), argv[1]);
        else std::fprintf(stderr, "candela: %s: unknown kind '%s' (kinds: %s)\n", argv[1], argv[2], list.c_str());
        return 2;
      }
    }
    std::fprintf(stderr, "candela: %s (see candela --help)\n", e.what());
    return 2;
  }
  return std::nullopt;
}

int run(int argc, char** argv) {
  // The commands and their options
  CLI::App app{"Candela: global illumination for complex, highly occluded scenes with many lights"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "candela 0.1");
  RenderArgs ra;
  MpiSettings mpi_settings;
  CLI::App* render = add_render_command(app, ra, mpi_settings);
  CompareArgs compare_args;
  CLI::App* compare = add_compare_command(app, compare_args);
  InfoArgs info_args;
  CLI::App* info = add_info_command(app, info_args);
  ConvergeArgs converge_args;
  CLI::App* converge = add_converge_command(app, converge_args);
  MasterArgs master_args;
  CLI::App* master = add_master_command(app, master_args);
  WalkArgs walk_args;
  walk_args.options.light_sampler = ra.options.light_sampler;
  CLI::App* walk = add_walk_command(app, walk_args);
  ViewArgs view_args;
  CLI::App* view = add_view_command(app, view_args);
  GenerateArgs generate_args;
  CLI::App* generate = add_generate_command(app, generate_args);
  ExportArgs export_args;
  CLI::App* export_pbrt = add_export_command(app, export_args);
  add_importance_options(*converge, converge_args.options);
  add_importance_options(*master, master_args.options);
  add_guide_options(*converge, converge_args.options);
  add_guide_options(*master, master_args.options);

  if (const std::optional<int> code = parse_command_line(app, argc, argv)) return *code;

  // The command given
  try {
    reject_non_finite_options(app);
    if (mpi_session()) mpi_session()->set(mpi_settings);
    if (*render) {
      ra.options.progress = !ra.no_progress;
      ra.integrator_given = render->count("--integrator") > 0;
      ra.light_sampler_given = render->count("--light-sampler") > 0;
      ra.max_depth_given = render->count("--max-depth") > 0;
      ra.checkpoint_every_given = render->count("--checkpoint-every") > 0;
      return run_render(ra);
    }
    if (*compare) return run_compare(compare_args.a, compare_args.b, compare_args.error_png, compare_args.max_error);
    if (*info) return run_info(info_args.scene, info_args.camera);
    if (*converge) return run_converge(converge_args);
    if (*master) return run_master(master_args);
    if (*generate) return run_generate(generate_args);
    if (*export_pbrt) return run_export(export_args);
    if (*walk) return run_walk(walk_args);
    if (*view) return run_view(view_args);
  } catch (const UserError& e) {
    fail(e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    fail("out of memory");
    return 2;
  } catch (const std::exception& e) {
    fail(fmt::format("internal error: {}", e.what()));
    return 2;
  }
  return 0;
}

}  // namespace
}  // namespace candela

int main(int argc, char** argv) {
  candela::set_command_line(argc, argv);
  // Started by mpirun: one MPI session for the whole run (docs/DISTRIBUTED.md); otherwise no MPI at all
  if (candela::launched_by_mpi()) {
    candela::MpiSession session(argc, argv);
    candela::set_mpi_session(&session);
    const int rc = candela::run(argc, argv);
    candela::set_mpi_session(nullptr);
    return rc;
  }
  return candela::run(argc, argv);
}
