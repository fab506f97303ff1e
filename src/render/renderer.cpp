#include "render/renderer.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "accel/accel.h"
#include "camera/camera.h"
#include "core/error.h"
#include "core/fpmode.h"
#include "core/files.h"
#include "core/memory.h"
#include "integrators/estimate/estimate.h"
#include "lights/lightsamplers.h"
#include "core/sampling.h"

namespace candela {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Progress bar with ETA, drawn on stderr by whichever thread finishes a tile (at most every 100 ms).
class Progress {
 public:
  Progress(bool enabled, double time_limit, uint64_t total_work)
      : enabled_(enabled), time_limit_(time_limit), total_(total_work), start_(Clock::now()) {}
  void advance(uint64_t work) {
    uint64_t done = done_.fetch_add(work) + work;
    if (!enabled_) return;
    std::unique_lock lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return;
    double t = seconds_since(start_);
    if (t - last_ < 0.1 && done < total_) return;
    last_ = t;
    double frac = total_ > 0 ? double(done) / double(total_) : 0.0;
    if (time_limit_ > 0) frac = std::max(frac, std::min(1.0, t / time_limit_));
    double eta = frac > 0 ? t * (1 - frac) / frac : 0.0;
    int filled = int(frac * 30);
    std::fprintf(stderr, "\r[%-30.*s] %5.1f%%  %6.1fs elapsed  ETA %6.1fs ", filled,
                 "==============================", 100 * frac, t, eta);
    std::fflush(stderr);
  }
  void finish() {
    if (enabled_) std::fprintf(stderr, "\n");
  }

 private:
  bool enabled_;
  double time_limit_;
  uint64_t total_;
  Clock::time_point start_;
  std::atomic<uint64_t> done_{0};
  std::mutex mutex_;
  double last_ = -1;
};

}  // namespace

Image RenderResult::image() const {
  Image img = film.image();
  if (splats.width == img.width && splats.height == img.height)
    for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] += splats.pixels[i];
  return img;
}

void validate_options(const RenderOptions& o) {
  if (o.width <= 0 || o.height <= 0 || o.width > 16384 || o.height > 16384)
    throw_user_error("--resolution: {}x{} is not a valid image size (1..16384 per side)", o.width, o.height);
  if (o.spp < 0) throw_user_error("--spp: {} is negative", o.spp);
  if (!(o.time_seconds >= 0) || !std::isfinite(o.time_seconds)) throw_user_error("--time: {} is not a valid duration", o.time_seconds);
  if (o.spp == 0 && o.time_seconds == 0) throw_user_error("--spp 0 needs a --time limit");
  if (o.tile_size < 4 || o.tile_size % 4 != 0 || o.tile_size > 1024)
    throw_user_error("--tile-size: {} must be a multiple of 4 between 4 and 1024", o.tile_size);
  if (o.threads < 0) throw_user_error("--threads: {} is negative", o.threads);
  if (o.max_depth < 0) throw_user_error("--max-depth: {} is negative", o.max_depth);
  if (o.packet_width != 0 && o.packet_width != 8 && o.packet_width != 16)
    throw_user_error("--packet: {} must be 8 or 16", o.packet_width);
}

RenderResult render(const Scene& scene, const RenderOptions& options) {
  validate_options(options);
  RenderResult result;
  const CameraDesc& cam_desc = options.camera.empty() ? scene.cameras.at(0) : scene.cameras[scene.find_camera(options.camera)];
  result.camera = cam_desc.name;
  if (!light_sampler_needs_estimate(options.light_sampler)) create_light_sampler(options.light_sampler, scene);  // name check
  result.integrator = options.integrator;

  std::optional<tbb::global_control> limit;
  if (options.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, size_t(options.threads));

  auto t_build = Clock::now();
  Accel accel(scene);
  result.accel_seconds = seconds_since(t_build);

  Camera camera(cam_desc, options.width, options.height);
  IntegratorSettings settings;
  settings.max_depth = options.max_depth;
  settings.seed = options.seed;
  settings.packet_width = options.packet_width != 0 ? options.packet_width : (Accel::native_packet_width() >= 16 ? 16 : 8);

  // Light selection. The view-importance strategies first run the estimation pass (Wald et al. 2003,
  // sec. 4 step 1), which counts towards the render time.
  auto t0 = Clock::now();
  LightSamplerInputs inputs;
  inputs.importance = options.importance;
  LightImportance estimate;
  CacheLearning learning;
  result.estimate_counters = RayCounters(0);
  if (light_sampler_needs_estimate(options.light_sampler)) {
    if (!options.importance_in.empty()) {
      estimate = LightImportance::load(options.importance_in, scene.lights.size());
    } else {
      LightSampler estimation = estimation_light_sampler(scene, options.light_sampler);
      IntegratorSettings est_settings = settings;
      est_settings.seed = hash_values(options.seed, 0xe5717a7eull);  // independent of the render's samples
      RenderContext est_ctx{scene, accel, camera, estimation, est_settings};
      EstimateSettings es;
      es.paths_per_pixel = options.importance.paths_per_pixel;
      es.tile_size = options.tile_size;
      if (options.light_sampler == "cache") {
        learning = learn_light_cache(est_ctx, es, options.cache, result.estimate_counters);
        estimate = std::move(learning.global);
        inputs.cells = &learning.cells;
        inputs.grid = learning.grid;
        inputs.cache = options.cache;
      } else {
        estimate = estimate_light_importance(est_ctx, es, result.estimate_counters);
      }
    }
    result.estimate_seconds = seconds_since(t0);
    if (!options.importance_out.empty()) estimate.save(options.importance_out);
    inputs.estimate = &estimate;
  }
  ImportanceWeights kept;
  const auto t_cache = Clock::now();
  LightSampler light_sampler = create_light_sampler(options.light_sampler, scene, inputs, &kept);
  if (const LightCacheSampler* cache = light_sampler.cache()) {
    result.cache_build_seconds = seconds_since(t_cache);
    result.cache = cache->stats();
  }
  result.light_sampler = light_sampler.name();
  result.active_lights = inputs.estimate ? kept.active : scene.lights.size();
  result.cut_share = kept.cut_share;
  RenderContext ctx{scene, accel, camera, light_sampler, settings};
  std::unique_ptr<Integrator> integrator = create_integrator(options.integrator, ctx);
  // The light cache's progressive refinement: the render's shadow rays of its first refine_spp samples
  // per pixel are added to the learnt cells after every whole pass, and the next pass samples from the
  // rebuilt cache (the integrator sees light_sampler by reference). Each pass's samples use a
  // distribution fixed before the pass, built from other samples: every pass is unbiased, and so is
  // their average. Credits are fixed point, so the result does not depend on the tile order.
  const bool refine = light_sampler.cache() && options.cache.refine_spp > 0 && options.integrator == "path";
  std::vector<CellCredit> pass_cells;
  const CellCredit learnt_only = refine ? learning.cells : CellCredit{};

  result.film = Film(options.width, options.height);
  const std::vector<TileRect> tiles = make_tiles(options.width, options.height, options.tile_size);
  tbb::enumerable_thread_specific<RayCounters> counters([&] { return RayCounters(scene.lights.size()); });

  const uint64_t pixels = uint64_t(options.width) * uint64_t(options.height);
  Progress progress(options.progress, options.time_seconds, options.spp > 0 ? pixels * uint64_t(options.spp) : 0);
  double callback_seconds = 0;  // time spent in on_pass, excluded from the time limit and the stats
  auto elapsed = [&] { return seconds_since(t0) - callback_seconds; };
  auto out_of_time = [&] { return options.time_seconds > 0 && elapsed() >= options.time_seconds; };
  auto cancelled = [&] { return options.cancel && options.cancel->load(std::memory_order_relaxed); };

  // Progressive passes of 1, 1, 2, 4, ... samples (at most 16), so a time limit or Ctrl-C stops soon
  // and an interrupted render still has every pixel sampled about equally.
  uint32_t done = 0, pass_size = 1;
  std::atomic<bool> stop{false};
  while ((options.spp == 0 || done < uint32_t(options.spp)) && !stop) {
    uint32_t n = pass_size;
    if (options.spp > 0) n = std::min(n, uint32_t(options.spp) - done);
    std::atomic<size_t> tiles_done{0};
    const bool learning_pass = refine && done < options.cache.refine_spp;
    if (learning_pass) pass_cells.assign(tiles.size(), CellCredit{});
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, tiles.size(), 1),
        [&](const tbb::blocked_range<size_t>& range) {
          enable_flush_to_zero();
          for (size_t t = range.begin(); t != range.end(); ++t) {
            if (stop.load(std::memory_order_relaxed)) return;
            if (cancelled() || out_of_time()) {
              stop = true;
              return;
            }
            if (learning_pass) integrator->render_tile_learning(tiles[t], done, done + n, result.film, counters.local(), inputs.grid, pass_cells[t]);
            else integrator->render_tile(tiles[t], done, done + n, result.film, counters.local());
            tiles_done.fetch_add(1);
            progress.advance(uint64_t(tiles[t].width()) * uint64_t(tiles[t].height()) * n);
          }
        },
        tbb::simple_partitioner());
    ++result.passes;
    if (tiles_done == tiles.size()) done += n;
    if (learning_pass && tiles_done == tiles.size() && !stop) {
      const auto t_refine = Clock::now();
      for (const CellCredit& c : pass_cells) learning.cells.merge(c);
      learning.cells.finish();
      pass_cells.clear();
      light_sampler = LightSampler(light_sampler.name(), light_sampler.cache()->with_cells(scene, LearntCells::from_credits(learning.cells, &learnt_only), options.cache));
      result.cache_build_seconds += seconds_since(t_refine);
      result.cache = light_sampler.cache()->stats();
    }
    if (pass_size < 16 && result.passes >= 2) pass_size *= 2;
    if (options.on_pass) {
      auto t_cb = Clock::now();
      result.splats = integrator->splat_image_for_samples(result.film.total_samples());
      options.on_pass(result.image(), done, elapsed());
      callback_seconds += seconds_since(t_cb);
    }
  }
  progress.finish();
  result.render_seconds = elapsed();
  result.splats = integrator->splat_image_for_samples(result.film.total_samples());
  result.spp_completed = done;
  result.interrupted = cancelled();
  result.counters = RayCounters(scene.lights.size());
  counters.combine_each([&](const RayCounters& c) { result.counters.merge(c); });
  return result;
}

void write_stats_json(const std::string& path, const Scene& scene, const RenderOptions& options,
                      const RenderResult& r) {
  nlohmann::json j;
  const RayCounters& c = r.counters;
  j["scene"] = scene.source;
  j["camera"] = r.camera;
  j["integrator"] = r.integrator;
  j["light_sampler"] = r.light_sampler;
  j["resolution"] = {options.width, options.height};
  j["seed"] = options.seed;
  j["max_depth"] = options.max_depth;
  j["spp"] = r.spp_completed;
  j["samples"] = c.samples;
  j["passes"] = r.passes;
  j["interrupted"] = r.interrupted;
  j["wall_seconds"] = {{"load", r.load_seconds}, {"accel_build", r.accel_seconds}, {"render", r.render_seconds}, {"estimate", r.estimate_seconds}};
  const RayCounters& e = r.estimate_counters;
  j["estimate"] = {{"seconds", r.estimate_seconds},
                   {"share_of_render_time", r.render_seconds > 0 ? r.estimate_seconds / r.render_seconds : 0.0},
                   {"paths", e.samples},
                   {"rays", {{"camera", e.camera_rays}, {"bounce", e.bounce_rays}, {"shadow", e.shadow_rays}}},
                   {"active_lights", r.active_lights},
                   {"cut_share", r.cut_share}};
  j["rays"] = {{"camera", c.camera_rays}, {"bounce", c.bounce_rays}, {"shadow", c.shadow_rays}, {"total", c.total_rays()}};
  j["light_shadow_rays"] = {{"total", c.nee_rays},
                            {"unoccluded", c.nee_rays_unoccluded},
                            {"unoccluded_share", c.nee_rays > 0 ? double(c.nee_rays_unoccluded) / double(c.nee_rays) : 0.0}};
  if (r.light_sampler == "cache")
    j["cache"] = {{"cells", r.cache.cells},
                  {"bvh_floor_cells", r.cache.bvh_floor_cells},
                  {"bvh_only_cells", r.cache.bvh_only_cells},
                  {"entries", r.cache.entries},
                  {"bytes", r.cache.bytes},
                  {"bytes_per_cell", r.cache.cells > 0 ? double(r.cache.bytes) / double(r.cache.cells) : 0.0},
                  {"cell_size", r.cache.cell_size},
                  {"build_seconds", r.cache_build_seconds}};
  // Over the whole render time, the estimation pass's rays included.
  j["rays_per_second"] =
      r.render_seconds > 0 ? double(c.total_rays() + r.estimate_counters.total_rays()) / r.render_seconds : 0.0;
  j["nonfinite_samples_dropped"] = c.nonfinite;
  j["triangles"] = scene.triangle_count();
  j["peak_memory_bytes"] = peak_memory_bytes();
  LightCounts lc = count_lights(scene);
  j["lights"] = {{"total", lc.total()}, {"point", lc.point}, {"spot", lc.spot}, {"area", lc.area}};
  j["light_selected"] = c.light_selected;

  write_file_atomic(path, j.dump(1) + "\n");
}

}  // namespace candela
