// Interactive benchmarks of the IGI frame loop (docs/BENCHMARKS.md, "Interactive"):
//   fps     frame rate and frame-time percentiles at 640x480 (and 512x384) on soda's office and corridor
//           cameras and along `tour`; the estimate's share of the frame; rays per second
//   figure6 original IGI (--vpl-pdf power) against importance IGI at the same frame rate, and both
//           against the path tracer given the same time, as RMSE against a path-traced master
//   flicker per-pixel luminance coefficient of variation over 60 frames of a still camera, stable
//           VPLs against VPLs re-randomised every frame
//   walks   along soda's tour, corridor-walk and rooms: PDF change per frame, share of VPL paths kept,
//           and how many frames a newly visible light waits for its first VPL (tour: an alias)
//   motion  along the tour at 10 frames a second: RMSE of the shown frame against path-traced masters at
//           six poses, without and with the temporal reuse, and the frames' mean against the masters'
//   cluster light-BVH clusters against per-light counts where active lights outnumber the paths
//   daylight soda with outer windows, their portals, the sun and the sky (10:00, 21 June), with its
//           lamps and with every room's lamps off: frame rate, flicker, paths on the sun and sky, and
//           one stable frame's mean against a path-traced master's
// Usage: bench_igi [--scenes DIR] [--out DIR] [--only fps,figure6,...] [--quick] [--master-seconds S] [--walks W,...]
//                  [--seeds N] (flicker: median and range over seeds 1..N) [--accept K] (IGI with --vpl-accept K)
//                  [--direct D] (IGI with --vpl-direct D)
// (masters are kept in the output folder and reused: delete them to recompute)
// Scenes are generated into DIR (default bench-scenes/) when missing. Prints markdown tables.
#include <fmt/format.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <numeric>
#include <set>
#include <string>
#include <vector>

#include "core/stats.h"
#include "film/compare.h"
#include "film/image.h"
#include "generate/building.h"
#include "render/frame_renderer.h"
#include "render/renderer.h"
#include "render/visibility.h"
#include "scene/loaders.h"

using namespace candela;
namespace fs = std::filesystem;

namespace {

std::string g_scenes = "bench-scenes", g_out = "bench-out";
bool g_quick = false;
std::string g_walks;  // --walks: the walks bench_walks runs (comma-separated; empty: all three)
double g_master_seconds = 60;
int g_seeds = 1;  // --seeds: flicker over seeds 1..N (1: the default seed)
uint32_t g_accept = 1;  // --accept K: every IGI run with --vpl-accept K (VPLs kept by the view)
int g_direct = -1;      // --direct D: every IGI run with --vpl-direct D (-1: the default)

std::string scene_path(const std::string& preset) {
  fs::create_directories(g_scenes);
  fs::path json = fs::path(g_scenes) / (preset + ".json");
  if (!fs::exists(json)) write_building(generate_building(building_preset(preset), 1), json);
  return json.string();
}

double median(const std::vector<double>& v) { return percentile(v, 0.5); }

RenderOptions igi_options(int w, int h) {
  RenderOptions o;
  o.width = w;
  o.height = h;
  o.integrator = IntegratorKind::Igi;
  o.igi.vpl_accept = g_accept;
  if (g_direct >= 0) o.igi.vpl_direct = uint32_t(g_direct);
  return o;
}

struct Run {
  std::vector<double> ms, est_ms;
  std::vector<FrameStats> stats;
  Image last;
};

// `frames` frames at poses pose(f); the first `skip` are not measured.
template <typename PoseFn>
Run run_frames(FrameRenderer& fr, int frames, int skip, PoseFn pose) {
  Run r;
  for (int f = 0; f < frames; ++f) {
    const Image& img = fr.render_frame(pose(f));
    if (f < skip) continue;
    r.ms.push_back(fr.stats().ms_total);
    r.est_ms.push_back(fr.stats().ms_estimate);
    r.stats.push_back(fr.stats());
    if (f == frames - 1) r.last = img;
  }
  return r;
}

void bench_fps() {
  Scene scene = load_scene(scene_path("soda"));
  std::printf("\n### Frame rate (soda, 2 threads, default settings: %u paths, 3x3, filter; tour: every 3rd frame)\n\n",
              IgiSettings{}.vpl_paths);
  std::printf("| view | resolution | frames | fps median | fps 5th pct | frame ms median / 95th pct | estimate share | VPLs | rays/s |\n|---|---|---|---|---|---|---|---|---|\n");
  const CameraPath& tour = scene.find_camera_path("tour");
  for (auto [w, h] : {std::pair{640, 480}, std::pair{512, 384}}) {
    // Each view with IgiSettings' defaults and, at 640x480, with the temporal reuse (walk's and view's
    // default)
    for (const bool reuse : {false, true}) {
      if (reuse && w != 640) continue;
      for (const std::string view : {"office", "corridor", "tour"}) {
        const std::string row = reuse ? view + ", reuse" : view;
        RenderOptions o = igi_options(w, h);
        o.igi.reuse = reuse;
        FrameRenderer fr(scene, o);
        const bool is_tour = view == "tour";
        // The tour at every third frame of its 30 fps (a walk at 10 fps: frame times do not depend on
        // the frames between)
        const int step = 3;
        const int tour_frames = int(tour.duration() * tour.fps) / step + 1;
        const int frames = is_tour ? (g_quick ? 60 : tour_frames) : (g_quick ? 15 : 40);
        CameraDesc still = scene.cameras[scene.find_camera(is_tour ? "office" : view)];
        Run r = run_frames(fr, frames, is_tour ? 0 : 5, [&](int f) {
          return is_tour ? tour.at(tour.start_time() + float(f * step) / tour.fps) : still;
        });
        std::vector<double> fps, share, vpls, rays;
        for (size_t i = 0; i < r.ms.size(); ++i) {
          fps.push_back(1000 / r.ms[i]);
          share.push_back(r.est_ms[i] / r.ms[i]);
          vpls.push_back(double(r.stats[i].vpls));
          rays.push_back(double(r.stats[i].rays.total_rays() + r.stats[i].estimate_rays.total_rays()) / (r.ms[i] / 1000));
        }
        std::printf("| %s | %dx%d | %zu | %.2f | %.2f | %.0f / %.0f | %.1f%% | %.0f | %.1fM |\n", row.c_str(), w, h, r.ms.size(),
                    median(fps), percentile(fps, 0.05), median(r.ms), percentile(r.ms, 0.95), 100 * median(share),
                    median(vpls), median(rays) / 1e6);
        std::fflush(stdout);
      }
    }
    if (g_quick) break;
  }
}

Image path_master(Scene& scene, const std::string& camera, int w, int h, double seconds) {
  RenderOptions o;
  o.width = w;
  o.height = h;
  o.integrator = IntegratorKind::Path;
  o.light_sampler = LightSamplerKind::ImportanceBvh;
  o.camera = camera;
  o.spp = 0;
  o.time_seconds = seconds;
  o.seed = 12345;
  return render(scene, o).image();
}

// A stable frame after warm-up at `camera`, and its median frame time.
std::pair<Image, double> igi_still(Scene& scene, const std::string& camera, RenderOptions o, int warmup, int measured) {
  FrameRenderer fr(scene, o);
  const CameraDesc pose = scene.cameras[scene.find_camera(camera)];
  Run r = run_frames(fr, warmup + measured, warmup, [&](int) { return pose; });
  return {r.last, median(r.ms)};
}

std::string g_seed_rows;

void bench_figure6() {
  const int w = 320, h = 240;
  const double master_s = g_quick ? 20 : g_master_seconds;
  std::printf("\n### Original IGI against importance IGI at the same frame rate (%dx%d, masters: path tracer %g s)\n\n", w, h,
              master_s);
  std::printf("| scene | view | importance: paths, ms | power: paths, ms | RMSE importance | RMSE power | power / importance | RMSE path tracer (bvh), 1 spp | frame mean / master (importance) |\n|---|---|---|---|---|---|---|---|---|\n");
  fs::create_directories(g_out);
  struct Case {
    std::string preset, camera;
  };
  for (const Case& c : {Case{"erw10", "office"}, Case{"ellipse", "office"}, Case{"soda", "office"}, Case{"soda", "corridor"}}) {
    Scene scene = load_scene(scene_path(c.preset));
    if (std::none_of(scene.cameras.begin(), scene.cameras.end(), [&](const CameraDesc& d) { return d.name == c.camera; })) continue;
    // Masters are kept in the output folder and reused
    const fs::path master_file = fs::path(g_out) / fmt::format("{}-{}-master-{}x{}.exr", c.preset, c.camera, w, h);
    const Image master = fs::exists(master_file) ? read_image(master_file) : path_master(scene, c.camera, w, h, master_s);
    if (!fs::exists(master_file)) write_image(master_file, master);
    RenderOptions oi = igi_options(w, h);
    auto [img_i, ms_i] = igi_still(scene, c.camera, oi, 10, 10);
    // Original IGI: raise its budget until a frame costs what the importance frame costs
    RenderOptions op = oi;
    op.igi.vpl_pdf = VplPdf::Power;
    op.igi.vpl_paths = oi.igi.vpl_paths;
    auto [img_p, ms_p] = igi_still(scene, c.camera, op, 2, 6);
    for (int iter = 0; iter < 3; ++iter) {
      const double scale = ms_i / ms_p;
      const uint32_t next = std::max<uint32_t>(1, uint32_t(std::lround(double(op.igi.vpl_paths) * scale)));
      if (std::abs(scale - 1) < 0.1 || next == op.igi.vpl_paths) break;
      op.igi.vpl_paths = next;
      std::tie(img_p, ms_p) = igi_still(scene, c.camera, op, 2, 6);
    }
    // The path tracer (light BVH) at one sample per pixel: the least it can do, and how long that takes
    RenderOptions po;
    po.width = w;
    po.height = h;
    po.integrator = IntegratorKind::Path;
    po.light_sampler = LightSamplerKind::Bvh;
    po.camera = c.camera;
    po.spp = 1;
    const RenderResult pr = render(scene, po);
    const Image pt = pr.image();
    const double pt_ms = 1000 * pr.render_seconds;
    const double ri = compare_images(img_i, master).rmse, rp = compare_images(img_p, master).rmse,
                 rt = compare_images(pt, master).rmse;
    const std::string tag = c.preset + "-" + c.camera;
    write_image(fs::path(g_out) / (tag + "-importance.png"), img_i);
    write_image(fs::path(g_out) / (tag + "-power.png"), img_p);
    write_image(fs::path(g_out) / (tag + "-path.png"), pt);
    write_image(fs::path(g_out) / (tag + "-master.png"), master);
    // Side by side: original IGI | importance IGI | path tracer at 1 spp | master
    Image side(4 * w + 6, h, Vec3f(1.0f));
    const Image* parts[4] = {&img_p, &img_i, &pt, &master};
    for (int k = 0; k < 4; ++k)
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) side.at(k * (w + 2) + x, y) = parts[k]->at(x, y);
    write_image(fs::path(g_out) / ("igi-" + tag + ".png"), side);
    // The same comparison over 5 seeds (one frame's RMSE swings with the seed): median and range
    {
      std::vector<double> r_i, r_p, m_i;
      for (uint64_t seed = 1; seed <= 5; ++seed) {
        RenderOptions si = oi, sp = op;
        si.seed = sp.seed = seed;
        const Image a = igi_still(scene, c.camera, si, 10, 1).first, b = igi_still(scene, c.camera, sp, 10, 1).first;
        const ImageComparison ca = compare_images(a, master);
        r_i.push_back(ca.rmse);
        m_i.push_back(ca.mean_a / ca.mean_b);
        r_p.push_back(compare_images(b, master).rmse);
      }
      std::vector<double> ratio;
      for (size_t k = 0; k < r_i.size(); ++k) ratio.push_back(r_p[k] / r_i[k]);
      auto lo = [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); };
      auto hi = [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); };
      g_seed_rows += fmt::format("| {} | {} | {:.4f} ({:.4f}-{:.4f}) | {:.4f} ({:.4f}-{:.4f}) | {:.2f} ({:.2f}-{:.2f}) | {:.3f} ({:.3f}-{:.3f}) |\n",
                                 c.preset, c.camera, median(r_i), lo(r_i), hi(r_i), median(r_p), lo(r_p), hi(r_p),
                                 median(ratio), lo(ratio), hi(ratio), median(m_i), lo(m_i), hi(m_i));
    }
    std::printf("| %s | %s | %u, %.0f | %u, %.0f | %.4f | %.4f | %.2f | %.4f in %.0f ms | %.3f |\n", c.preset.c_str(),
                c.camera.c_str(), oi.igi.vpl_paths, ms_i, op.igi.vpl_paths, ms_p, ri, rp, rp / ri, rt, pt_ms,
                compare_images(img_i, master).mean_a / compare_images(img_i, master).mean_b);
    std::fflush(stdout);
  }
  std::printf("\nOver seeds 1-5 (one frame each after 10 of warm-up; median and range)\n\n| scene | view | RMSE importance | RMSE power | power / importance | frame mean / master (importance) |\n|---|---|---|---|---|---|\n%s", g_seed_rows.c_str());
  std::fflush(stdout);
}

// Mean over pixels of std/mean of luminance across frames (pixels with mean luminance below 1% of the
// image mean are left out).
double flicker(const std::vector<Image>& frames) {
  const size_t n = frames.front().pixels.size();
  std::vector<double> mean(n, 0), sq(n, 0);
  for (const Image& f : frames)
    for (size_t i = 0; i < n; ++i) {
      double l = luminance(f.pixels[i]);
      mean[i] += l;
      sq[i] += l * l;
    }
  double image_mean = 0;
  for (size_t i = 0; i < n; ++i) {
    mean[i] /= double(frames.size());
    sq[i] /= double(frames.size());
    image_mean += mean[i];
  }
  image_mean /= double(n);
  double cov = 0;
  size_t counted = 0;
  for (size_t i = 0; i < n; ++i) {
    if (mean[i] < 0.01 * image_mean) continue;
    cov += std::sqrt(std::max(0.0, sq[i] - mean[i] * mean[i])) / mean[i];
    ++counted;
  }
  return counted ? cov / double(counted) : 0.0;
}

void bench_flicker() {
  // With --seeds N every cell is the median (and range) over seeds 1..N: one count change of the
  // estimate inside the 60 frames moves a seed's number by a few percent in the corridor
  std::printf("\n### Flicker on a still camera (640x480, 60 frames after 20 of warm-up, refinement off%s)\n\n",
              g_seeds > 1 ? fmt::format("; median (range) of seeds 1-{}", g_seeds).c_str() : "");
  std::printf("| scene | view | CoV stable VPLs | CoV re-randomised VPLs | ratio | CoV with reuse |\n|---|---|---|---|---|---|\n");
  struct Case {
    std::string preset, camera;
  };
  auto cell = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() == 1 ? fmt::format("{:.2f}%", 100 * v[0])
                         : fmt::format("{:.2f}% ({:.2f}-{:.2f}%)", 100 * median(v), 100 * v.front(), 100 * v.back());
  };
  for (const Case& c : {Case{"soda", "office"}, Case{"soda", "corridor"}, Case{"erw10", "office"}, Case{"ellipse", "office"}}) {
    Scene scene = load_scene(scene_path(c.preset));
    std::vector<double> cov[3];
    for (int variant = 0; variant < 3; ++variant)
      for (int seed = 1; seed <= g_seeds; ++seed) {
        RenderOptions o = igi_options(640, 480);
        if (g_seeds > 1) o.seed = uint64_t(seed);
        o.igi.reseed_vpls = variant == 1;
        o.igi.reuse = variant == 2;
        FrameRenderer fr(scene, o);
        const CameraDesc pose = scene.cameras[scene.find_camera(c.camera)];
        std::vector<Image> frames;
        const int n = g_quick ? 20 : 60;
        for (int f = 0; f < 20 + n; ++f) {
          const Image& img = fr.render_frame(pose);
          if (f >= 20) frames.push_back(img);
        }
        cov[variant].push_back(flicker(frames));
      }
    std::printf("| %s | %s | %s | %s | %.1f | %s |\n", c.preset.c_str(), c.camera.c_str(), cell(cov[0]).c_str(),
                cell(cov[1]).c_str(), median(cov[1]) / median(cov[0]), cell(cov[2]).c_str());
    std::fflush(stdout);
  }
}

// What the residual flicker of stable VPLs comes from (soda corridor): variants of the settings.
void bench_flicker_diagnosis() {
  Scene scene = load_scene(scene_path("soda"));
  std::printf("\n### Flicker variants (soda corridor, 320x240, 30 frames after 20)\n\n| variant | CoV |\n|---|---|\n");
  for (int v = 0; v < 7; ++v) {
    RenderOptions o = igi_options(320, 240);
    const char* name = "default";
    if (v == 1) { o.igi.alpha = 0.05; name = "alpha 0.05"; }
    if (v == 2) { o.igi.vpl_floor = 0; name = "vpl floor 0"; }
    if (v == 3) { o.igi.vpl_paths = 128; name = "128 paths"; }
    if (v == 4) { name = "PDF frozen after warm-up"; }
    if (v == 5) { o.igi.clusters = 32; name = "32 BVH clusters"; }
    if (v == 6) { o.igi.clusters = 64; o.igi.vpl_paths = 32; name = "64 BVH clusters"; }
    FrameRenderer fr(scene, o);
    const CameraDesc pose = scene.cameras[scene.find_camera("corridor")];
    std::vector<Image> frames;
    for (int f = 0; f < 50; ++f) {
      if (v == 4 && f == 20) {
        RenderOptions o2 = o;
        o2.igi.estimate_fraction = 0;
        o2.igi.estimate_paths = 0;
        fr.set_options(o2);
      }
      const Image& img = fr.render_frame(pose);
      if (f >= 20) frames.push_back(img);
    }
    std::printf("| %s | %.2f%% |\n", name, 100 * flicker(frames));
    std::fflush(stdout);
  }
}

// The estimate's light choice: the per-frame light cache against the PDF + BVH mixture (issue 11).
void bench_estimate_cache() {
  std::printf("\n### The estimate's light choice: light cache against PDF + BVH mixture (320x240, 30 frames after 20)\n\n");
  std::printf("| scene | view | choice | estimation shadow rays reaching their light | PDF change (median TV) | flicker CoV | ms estimate / frame | of which the cache |\n|---|---|---|---|---|---|---|---|\n");
  struct Case {
    std::string preset, camera;
  };
  for (const Case& c : {Case{"soda", "office"}, Case{"soda", "corridor"}, Case{"erw10", "office"}}) {
    Scene scene = load_scene(scene_path(c.preset));
    for (int cache = 1; cache >= 0; --cache) {
      RenderOptions o = igi_options(320, 240);
      o.igi.estimate_cache = cache == 1;
      FrameRenderer fr(scene, o);
      const CameraDesc pose = scene.cameras[scene.find_camera(c.camera)];
      std::vector<Image> frames;
      std::vector<double> tv, est_ms, cache_ms;
      uint64_t rays = 0, reached = 0;
      const int n = g_quick ? 10 : 30;
      for (int f = 0; f < 20 + n; ++f) {
        const Image& img = fr.render_frame(pose);
        if (f < 20) continue;
        frames.push_back(img);
        tv.push_back(fr.stats().pdf_change);
        est_ms.push_back(fr.stats().ms_estimate);
        cache_ms.push_back(fr.stats().ms_cache);
        rays += fr.stats().estimate_rays.nee_rays;
        reached += fr.stats().estimate_rays.nee_rays_unoccluded;
      }
      std::printf("| %s | %s | %s | %.1f%% | %.4f | %.2f%% | %.1f | %.1f |\n", c.preset.c_str(), c.camera.c_str(),
                  cache ? "light cache" : "PDF + BVH", rays ? 100.0 * double(reached) / double(rays) : 0.0, median(tv),
                  100 * flicker(frames), median(est_ms), median(cache_ms));
      std::fflush(stdout);
    }
  }
}

// Along soda's walks (tour, corridor-walk, rooms), every frame of their 30 fps: PDF change per frame,
// share of VPL paths kept, lights the fast attack lifted, and two latencies of newly visible lights:
//   seen:    lights unoccluded from the eye (4 shadow rays each) for the first time after frame 0 that
//            reach 1% of the light PDF afterwards: frames from first seen to the first VPL (the lights
//            seen from far through a door count from then, though they matter only later);
//   matters: lights whose share of the frames' own (fresh) estimates is 1% or more in three frames in a
//            row (not a blip of the estimate's noise), after frame 5: frames from the first of the
//            three to the first VPL; VPLs of frame f come from the estimates of frames before f, so 0
//            means the frame after the first (the paper's one frame of latency).
void bench_walks() {
  Scene scene = load_scene(scene_path("soda"));
  std::printf("\n### Along soda's walks (every frame of their 30 fps, 320x240, default settings)\n\n");
  std::printf("| walk | frames | PDF change (TV) median / 90th pct | VPL paths kept median / 10th pct | lights lifted / frame | "
              "paths / frame | seen: lights, frames to first VPL median / 90th pct / max, never | matters: lights, frames "
              "median / 90th pct / max, never |\n|---|---|---|---|---|---|---|---|\n");
  for (const char* name : {"tour", "corridor-walk", "rooms"}) {
    if (!g_walks.empty() && ("," + g_walks + ",").find("," + std::string(name) + ",") == std::string::npos) continue;
    const CameraPath& walk = scene.find_camera_path(name);
    const int all = int(walk.duration() * walk.fps) + 1;
    const int frames = g_quick ? std::min(all, 90) : all;
    RenderOptions o = igi_options(320, 240);
    FrameRenderer fr(scene, o);
    std::vector<double> tv, kept, lifted, paths;
    const size_t L = scene.lights.size();
    std::vector<int> first_seen(L, -1), first_vpl_seen(L, -1), matters_at(L, -1), first_vpl_matters(L, -1), run(L, 0);
    std::vector<uint8_t> had(L, 0);  // per light, bit k: it had paths k frames ago
    std::vector<double> max_p(L, 0.0);
    for (int f = 0; f < frames; ++f) {
      const CameraDesc pose = walk.at(walk.start_time() + float(f) / walk.fps);
      fr.render_frame(pose);
      if (f > 0) {
        tv.push_back(fr.stats().pdf_change);
        kept.push_back(fr.stats().vpls_kept);
        lifted.push_back(double(fr.stats().lights_lifted));
      }
      paths.push_back(double(fr.stats().vpl_paths));
      const std::vector<uint8_t> seen = unoccluded_lights(scene, fr.accel(), pose.eye, 4);
      // Per light, its VPLs in the frame (with --accept: those kept, not the paths traced)
      std::vector<uint32_t> light_paths(L, 0);
      for (const auto& set : fr.last_vpls().sets)
        for (const Vpl& v : set) ++light_paths[v.light];
      const auto P = fr.light_pdf();
      const FrameEstimate& est = fr.last_estimate();
      const double total = double(est.total());
      for (size_t l = 0; l < L; ++l) {
        if (seen[l] && first_seen[l] < 0) first_seen[l] = f;
        if (first_seen[l] >= 0) max_p[l] = std::max(max_p[l], P[l]);
        if (first_seen[l] >= 0 && first_vpl_seen[l] < 0 && light_paths[l] > 0) first_vpl_seen[l] = f;
        // The VPLs of frame f come from the PDF before it: a light that matters in frame f's estimate
        // can have VPLs from frame f + 1 on (one frame of latency)
        had[l] = uint8_t(((had[l] << 1) | (light_paths[l] > 0 ? 1 : 0)) & 7);
        run[l] = total > 0 && double(est.sum[l]) / total >= 0.01 ? run[l] + 1 : 0;
        if (matters_at[l] < 0 && run[l] == 3 && f - 2 >= 5) {
          matters_at[l] = f - 2;
          if (had[l] & 2) first_vpl_matters[l] = f - 1;  // it had paths in the frame after the first
          else if (had[l] & 1) first_vpl_matters[l] = f;
        } else if (matters_at[l] >= 0 && first_vpl_matters[l] < 0 && light_paths[l] > 0) {
          first_vpl_matters[l] = f;
        }
      }
    }
    std::vector<double> wait_seen, wait_matters;
    size_t never_seen = 0, newly = 0, never_matters = 0, mattering = 0;
    for (size_t l = 0; l < L; ++l) {
      if (first_seen[l] > 0 && max_p[l] >= 0.01) {
        ++newly;
        if (first_vpl_seen[l] < 0) ++never_seen;
        else wait_seen.push_back(double(std::max(0, first_vpl_seen[l] - first_seen[l])));
      }
      if (matters_at[l] >= 0) {
        // A light that had VPLs already when it came to matter waits 0 frames
        ++mattering;
        if (first_vpl_matters[l] < 0 && matters_at[l] + 1 < frames) ++never_matters;
        else if (first_vpl_matters[l] >= 0) wait_matters.push_back(double(first_vpl_matters[l] - matters_at[l] - 1));
      }
    }
    auto mx = [](const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); };
    std::printf("| %s | %d | %.3f / %.3f | %.1f%% / %.1f%% | %.2f | %.1f | %zu, %.0f / %.0f / %.0f, %zu | %zu, %.0f / %.0f / %.0f, %zu |\n",
                name, frames, median(tv), percentile(tv, 0.9), 100 * median(kept), 100 * percentile(kept, 0.1),
                std::accumulate(lifted.begin(), lifted.end(), 0.0) / double(std::max<size_t>(lifted.size(), 1)), median(paths),
                newly, median(wait_seen), percentile(wait_seen, 0.9), mx(wait_seen), never_seen, mattering,
                median(wait_matters), percentile(wait_matters, 0.9), mx(wait_matters), never_matters);
    std::fflush(stdout);
  }
}

// Along soda's tour while moving (10 frames a second, 320x240): the shown frame against a path-traced
// master at twelve poses, with variants of the settings (the temporal reuse among them), and the
// frames' mean against the master's.
void bench_motion() {
  Scene scene = load_scene(scene_path("soda"));
  const CameraPath& tour = scene.find_camera_path("tour");
  const int w = 320, h = 240;
  const double fps = 10;
  const int frames = tour.frame_count(fps);
  const double master_s = g_quick ? 10 : g_master_seconds;
  std::vector<int> at;
  for (int k = 0; k < 12; ++k) at.push_back(20 + (frames - 21) * k / 11);
  fs::create_directories(g_out);
  std::vector<Image> masters;
  for (int f : at) {
    const fs::path file = fs::path(g_out) / fmt::format("soda-tour-{:04d}-master-{}x{}.exr", f, w, h);
    if (fs::exists(file)) {
      masters.push_back(read_image(file));
      continue;
    }
    CameraDesc pose = tour.at(tour.start_time() + float(double(f) / fps));
    pose.name = fmt::format("tour-{}", f);
    scene.cameras.push_back(pose);
    RenderOptions o;
    o.width = w;
    o.height = h;
    o.integrator = IntegratorKind::Path;
    o.light_sampler = LightSamplerKind::Cache;
    o.camera = pose.name;
    o.spp = 0;
    o.time_seconds = master_s;
    o.seed = 12345;
    masters.push_back(render(scene, o).image());
    write_image(file, masters.back());
  }
  std::printf("\n### Moving along soda's tour (10 frames a second, 320x240; masters: path tracer with the cache, %g s each)\n\n",
              master_s);
  struct Variant {
    const char* name;
    std::function<void(IgiSettings&)> set;
  };
  const std::vector<Variant> variants = {
      {"default", [](IgiSettings&) {}},
      {"reuse", [](IgiSettings& g) { g.reuse = true; }},
      {"whole paths from 0.3%", [](IgiSettings& g) { g.vpl_whole = 0.003; }},
      {"64 paths", [](IgiSettings& g) { g.vpl_paths = 64; }},
  };
  std::printf("| variant | RMSE median (of %zu poses) | RMSE per pose | frame mean / master median | per pose | ms / frame median |\n|---|---|---|---|---|---|\n",
              at.size());
  for (const Variant& v : variants) {
    RenderOptions o = igi_options(w, h);
    v.set(o.igi);
    FrameRenderer fr(scene, o);
    std::vector<double> rmse, ratio, ms;
    size_t k = 0;
    for (int f = 0; f <= at.back(); ++f) {
      const Image& img = fr.render_frame(tour.at(tour.start_time() + float(double(f) / fps)));
      ms.push_back(fr.stats().ms_total);
      if (k < at.size() && f == at[k]) {
        const ImageComparison c = compare_images(img, masters[k]);
        rmse.push_back(c.rmse);
        ratio.push_back(c.mean_a / c.mean_b);
        ++k;
      }
    }
    std::string per_rmse, per_ratio;
    for (size_t q = 0; q < at.size(); ++q) {
      per_rmse += fmt::format("{}{:.3f}", q ? " " : "", rmse[q]);
      per_ratio += fmt::format("{}{:.2f}", q ? " " : "", ratio[q]);
    }
    std::printf("| %s | %.4f | %s | %.3f | %s | %.0f |\n", v.name, median(rmse), per_rmse.c_str(), median(ratio), per_ratio.c_str(),
                median(ms));
    std::fflush(stdout);
  }
}

void bench_cluster() {
  std::printf("\n### Light clusters against per-light counts (ellipse: 1,173 small lights; 320x240 frames)\n\n");
  std::printf("| mode | paths | active lights | VPL paths kept | flicker CoV | RMSE vs master (320x240) |\n|---|---|---|---|---|---|\n");
  Scene scene = load_scene(scene_path("ellipse"));
  const std::string camera = "office";
  const Image master = path_master(scene, camera, 320, 240, g_quick ? 20 : 60);
  for (uint32_t paths : {16u, 32u}) {
    for (uint32_t clusters : {0u, paths / 2, paths}) {
      RenderOptions o = igi_options(320, 240);
      o.igi.vpl_paths = paths;
      o.igi.clusters = clusters;
      FrameRenderer fr(scene, o);
      const CameraDesc pose = scene.cameras[scene.find_camera(camera)];
      std::vector<Image> frames;
      std::vector<double> kept, active;
      for (int f = 0; f < 10 + (g_quick ? 15 : 40); ++f) {
        const Image& img = fr.render_frame(pose);
        if (f < 10) continue;
        frames.push_back(img);
        kept.push_back(fr.stats().vpls_kept);
        active.push_back(double(fr.stats().active_lights));
      }
      std::printf("| %s | %u | %.0f | %.1f%% | %.2f%% | %.4f |\n",
                  clusters ? fmt::format("{} BVH clusters", clusters).c_str() : "per light", paths, median(active),
                  100 * median(kept), 100 * flicker(frames), compare_images(frames.back(), master).rmse);
      std::fflush(stdout);
    }
  }
}

// soda with daylight (generate building --preset soda --daylight; `dark`: every room's lamps off).
std::string daylight_scene_path(bool dark) {
  fs::create_directories(g_scenes);
  const fs::path json = fs::path(g_scenes) / (dark ? "soda-daylight-dark.json" : "soda-daylight.json");
  if (!fs::exists(json)) {
    BuildingParams p = building_preset("soda");
    p.daylight.enabled = true;
    if (dark) p.lights_off_share = 1;
    write_building(generate_building(p, 1), json);
  }
  return json.string();
}

void bench_daylight() {
  std::printf("\n### Daylight on soda (2 threads, default settings; tour: every 3rd frame)\n\n");
  std::printf("| scene | view | resolution | frames | fps median | fps 5th pct | frame ms median / 95th pct | estimate share | "
              "paths on sun + sky | flicker CoV | frame mean / master |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const bool dark : {false, true}) {
    Scene scene = load_scene(daylight_scene_path(dark));
    const CameraPath& tour = scene.find_camera_path("tour");
    for (const std::string view : {"office", "corridor", "tour"}) {
      const bool is_tour = view == "tour";
      const int step = 3, tour_frames = int(tour.duration() * tour.fps) / step + 1;
      const int frames = is_tour ? (g_quick ? 60 : tour_frames) : (g_quick ? 40 : 80);
      const CameraDesc still = scene.cameras[scene.find_camera(is_tour ? "office" : view)];
      FrameRenderer fr(scene, igi_options(640, 480));
      std::vector<Image> kept;
      std::vector<double> daylight_share;
      Run r = run_frames(fr, frames, is_tour ? 0 : 20, [&](int f) {
        if (!is_tour && f >= 20) kept.push_back(fr.frame_image());  // the frame before this one (still camera)
        double all = 0, day = 0;
        for (uint32_t l = 0; l < fr.last_vpls().light_paths.size(); ++l) {
          all += fr.last_vpls().light_paths[l];
          if (is_infinite_light(scene.lights[l])) day += fr.last_vpls().light_paths[l];
        }
        if (f > 0 && all > 0) daylight_share.push_back(day / all);
        return is_tour ? tour.at(tour.start_time() + float(f * step) / tour.fps) : still;
      });
      std::vector<double> fps, share;
      for (size_t i = 0; i < r.ms.size(); ++i) {
        fps.push_back(1000 / r.ms[i]);
        share.push_back(r.est_ms[i] / r.ms[i]);
      }
      std::string cov = "-", energy = "-";
      if (!is_tour) {
        cov = fmt::format("{:.2f}%", 100 * flicker(kept));
        // One stable frame at 160x120 after the warm-up against a path-traced master of the view
        RenderOptions o = igi_options(160, 120);
        FrameRenderer small(scene, o);
        const Image& frame = render_stable_frame(small, still);
        const Image master = path_master(scene, view, 160, 120, g_master_seconds);
        const ImageComparison d = compare_images(frame, master);
        energy = fmt::format("{:.3f}", d.mean_a / d.mean_b);
      }
      std::printf("| soda%s | %s | 640x480 | %zu | %.2f | %.2f | %.0f / %.0f | %.1f%% | %.1f%% | %s | %s |\n",
                  dark ? ", lamps off" : "", view.c_str(), r.ms.size(), median(fps), percentile(fps, 0.05), median(r.ms),
                  percentile(r.ms, 0.95), 100 * median(share), 100 * median(daylight_share), cov.c_str(), energy.c_str());
      std::fflush(stdout);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::set<std::string> only;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--scenes" && i + 1 < argc) g_scenes = argv[++i];
    else if (a == "--out" && i + 1 < argc) g_out = argv[++i];
    else if (a == "--quick") g_quick = true;
    else if (a == "--walks" && i + 1 < argc) g_walks = argv[++i];
    else if (a == "--master-seconds" && i + 1 < argc) g_master_seconds = std::atof(argv[++i]);
    else if (a == "--seeds" && i + 1 < argc) g_seeds = std::clamp(std::atoi(argv[++i]), 1, 64);
    else if (a == "--accept" && i + 1 < argc) g_accept = uint32_t(std::clamp(std::atoi(argv[++i]), 1, 64));
    else if (a == "--direct" && i + 1 < argc) g_direct = std::clamp(std::atoi(argv[++i]), 0, 1 << 20);
    else if (a == "--only" && i + 1 < argc) {
      std::string list = argv[++i];
      size_t p = 0;
      while (p <= list.size()) {
        size_t q = list.find(',', p);
        if (q == std::string::npos) q = list.size();
        only.insert(list.substr(p, q - p));
        p = q + 1;
      }
    } else {
      std::fprintf(stderr, "usage: bench_igi [--scenes DIR] [--out DIR] [--only fps,figure6,flicker,walks,motion,cluster,daylight,flickerdiag,estcache] [--quick] [--master-seconds S] [--walks tour,corridor-walk,rooms] [--seeds N] [--accept K] [--direct D]\n");
      return 2;
    }
  }
  auto want = [&](const char* name) { return only.empty() || only.count(name); };
  std::printf("bench_igi: %s\n", g_quick ? "quick" : "full");
  if (want("fps")) bench_fps();
  if (want("flicker")) bench_flicker();
  if (want("walks") || only.count("tour")) bench_walks();
  if (only.count("flickerdiag")) bench_flicker_diagnosis();
  if (only.count("estcache")) bench_estimate_cache();
  if (want("cluster")) bench_cluster();
  if (want("figure6")) bench_figure6();
  if (want("motion")) bench_motion();
  if (want("daylight")) bench_daylight();
  return 0;
}
