#include "render/renderer.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <span>
#include <filesystem>
#include <fstream>
#include <optional>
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
#include "render/checkpoint.h"
#include "render/local_farm.h"
#include "render/wire.h"

namespace candela {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// CPU time of the whole process (all threads, user and system), for comparisons on a loaded machine
double process_cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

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
  if (o.width <= 0 || o.height <= 0 || o.width > kMaxImageSide || o.height > kMaxImageSide)
    throw_user_error("--resolution: {}x{} is not a valid image size (1..{} per side)", o.width, o.height, kMaxImageSide);
  if (o.spp < 0) throw_user_error("--spp: {} is negative", o.spp);
  if (!(o.time_seconds >= 0) || !std::isfinite(o.time_seconds)) throw_user_error("--time: {} is not a valid duration", o.time_seconds);
  if (o.spp == 0 && o.time_seconds == 0) throw_user_error("--spp 0 needs a --time limit");
  if (o.tile_size < 4 || o.tile_size % 4 != 0 || o.tile_size > 1024)
    throw_user_error("--tile-size: {} must be a multiple of 4 between 4 and 1024", o.tile_size);
  if (o.threads < 0) throw_user_error("--threads: {} is negative", o.threads);
  if (o.max_depth < 0) throw_user_error("--max-depth: {} is negative", o.max_depth);
  if (o.packet_width != 0 && o.packet_width != 8 && o.packet_width != 16)
    throw_user_error("--packet: {} must be 8 or 16", o.packet_width);
  if (!(o.guide.alpha >= 0 && o.guide.alpha <= 0.95f)) throw_user_error("--guide-alpha: {} is not in [0, 0.95]", o.guide.alpha);
  if (!(o.guide.cell_size >= 0) || !std::isfinite(o.guide.cell_size))
    throw_user_error("--guide-cell: {} is not a valid cell size", o.guide.cell_size);
  if (!(o.guide.cell_factor > 0) || !std::isfinite(o.guide.cell_factor))
    throw_user_error("--guide-cell-factor: {} must be positive", o.guide.cell_factor);
}

namespace {

// The estimation pass (Wald et al. 2003, sec. 4 step 1) as tile jobs on the farm: each tile's part
// is added to the total in tile order, as the single-process pass does (integrators/estimate), so the
// estimate does not depend on which thread or process ran a tile. In one process the tiles go in
// chunks of 8, which keeps a few dense estimates in memory even for tens of thousands of lights;
// distributed, all at once, and the merged estimate (and the cache's credits) go to every process.
LightImportance estimate_on_farm(TileFarm& farm, const RenderContext& ctx, const EstimatePlan& plan, CellCredit* cells,
                                 RayCounters& counters) {
  const size_t lights = ctx.scene.lights.size();
  const bool ship = farm.distributed();
  LightImportance total(lights);
  const size_t chunk = ship ? std::max<size_t>(plan.tiles.size(), 1) : 8;
  std::vector<std::optional<EstimatePart>> parts(plan.tiles.size());
  std::vector<uint8_t> ready(plan.tiles.size(), 0);
  size_t next = 0;
  for (size_t first = 0; first < plan.tiles.size(); first += chunk) {
    const size_t count = std::min(chunk, plan.tiles.size() - first);
    farm.run(
        count, [](size_t) { return Bytes{}; },
        [&](size_t k, std::span<const std::byte>) {
          EstimatePart part = estimate_part(ctx, plan, first + k);
          if (!ship) {
            parts[first + k] = std::move(part);
            return Bytes{};
          }
          WireWriter w;
          write_importance(w, part.importance);
          write_cells(w, part.cells);
          w.put_vector(flatten(part.counters));
          return w.take();
        },
        [&](size_t k, std::span<const std::byte> bytes) {
          const size_t t = first + k;
          if (ship) {
            WireReader r(bytes);
            EstimatePart part;
            part.importance = read_importance(r, lights);
            part.cells = read_cells(r);
            part.counters = unflatten(r.get_vector<uint64_t>());
            parts[t] = std::move(part);
          }
          ready[t] = 1;
          for (; next < parts.size() && ready[next]; ++next) {
            merge_part(*parts[next], total, cells, counters);
            parts[next].reset();
          }
        },
        [] { return false; });
  }
  if (cells) cells->finish();
  if (!ship) return total;
  WireWriter w;
  if (farm.server()) {
    CANDELA_CHECK(next == parts.size());
    write_importance(w, total);
    if (cells) write_cells(w, *cells);
  }
  Bytes merged = w.take();
  farm.broadcast(merged);
  WireReader r(merged);
  total = read_importance(r, lights);
  if (cells) {
    *cells = read_cells(r);
    cells->finish();
  }
  return total;
}

// The server's guide sums to every process (nothing in one process).
void share_guide_sums(TileFarm& farm, GuideCredit& credit) {
  if (!farm.distributed()) return;
  WireWriter w;
  w.put_vector(std::vector<GuideCredit::Entry>(credit.entries().begin(), credit.entries().end()));
  Bytes b = w.take();
  farm.broadcast(b);
  WireReader r(b);
  credit.clear();
  for (const GuideCredit::Entry& e : r.get_vector<GuideCredit::Entry>()) credit.append(e);
}

// One offline render, as the steps render() lists; the members are what the steps hand on.
class RenderJob {
 public:
  RenderJob(const Scene& scene, const RenderOptions& options)
      : scene_(scene),
        o_(options),
        farm_(farm_or_local(options.farm, local_farm_)),
        server_(farm_.server()),
        counters_([n = scene.lights.size()] { return RayCounters(n); }) {}

  void check_options();
  void build();
  void choose_lights();
  void prepare_guide();
  void restore_checkpoint();
  void run_passes();
  RenderResult finish();

 private:
  bool plan_pass(uint32_t& n);
  size_t render_tiles(uint32_t n, bool refine_pass, bool guide_pass);
  void rebuild_guide(bool whole_pass);
  void refine_cache();
  void after_pass(bool whole_pass);
  double elapsed() const { return resumed_seconds_ + seconds_since(t0_) - callback_seconds_; }
  bool out_of_time() const { return o_.time_seconds > 0 && elapsed() >= o_.time_seconds; }
  bool cancelled() const { return o_.cancel && o_.cancel->load(std::memory_order_relaxed); }
  void gather_splats();
  RayCounters gather_counters();

  const Scene& scene_;
  const RenderOptions& o_;
  ThreadFarm local_farm_;
  TileFarm& farm_;
  const bool server_;
  RenderResult result_;
  FarmStats farm_before_;
  const CameraDesc* cam_desc_ = nullptr;
  std::optional<Checkpoint> resumed_;
  std::optional<tbb::global_control> limit_;
  std::optional<Accel> accel_;
  std::optional<Camera> camera_;
  IntegratorSettings settings_;
  Clock::time_point t0_;
  double cpu0_ = 0;
  // Light selection
  LightSamplerInputs inputs_;
  LightImportance estimate_;
  CacheLearning learning_;
  std::optional<LightSampler> light_sampler_;
  std::optional<RenderContext> ctx_;
  // Path guiding (integrators/guide/guide.h)
  bool guiding_ = false;
  PathGuide guide_;
  GuideCredit guide_credit_;  // every training pass's sums
  std::vector<GuideCredit> pass_guide_;
  CellGrid guide_grid_;
  std::unique_ptr<Integrator> integrator_;
  // The light cache's refinement
  bool refine_ = false;
  std::vector<CellCredit> pass_cells_;
  CellCredit learnt_only_;
  // Passes
  std::vector<TileRect> tiles_;
  tbb::enumerable_thread_specific<RayCounters> counters_;
  uint32_t done_ = 0, pass_size_ = 1;
  double resumed_seconds_ = 0;
  // Distributed splats on the server: what it last set its splat film to (the resumed checkpoint's at first),
  // and the splats of its own tiles so far, apart from the workers' (which come as their running sums)
  std::vector<uint64_t> splat_set_, splat_mine_;
  std::optional<RayCounters> resumed_counters_;
  std::optional<Progress> progress_;
  double callback_seconds_ = 0;  // time spent in on_pass and checkpoints, excluded from the time limit and the stats
  Clock::time_point last_checkpoint_;
  bool stop_ = false;
};

// Option cross-checks, and the checkpoint to resume (read on the server)
void RenderJob::check_options() {
  validate_options(o_);
  result_.processes = farm_.size();
  farm_before_ = farm_.stats();
  cam_desc_ = o_.camera.empty() ? &scene_.cameras.at(0) : &scene_.cameras[scene_.find_camera(o_.camera)];
  result_.camera = cam_desc_->name;
  result_.integrator = name(o_.integrator);
  if (farm_.distributed() && o_.cache.refine_spp > 0 && o_.light_sampler == LightSamplerKind::Cache)
    throw_user_error("--cache-refine: not available in a distributed render yet");
  if (!o_.resume.empty() && o_.cache.refine_spp > 0 && o_.light_sampler == LightSamplerKind::Cache)
    throw_user_error("--resume: cannot continue a render with --cache-refine (its cells are not in the checkpoint)");
  if (o_.light_sampler == LightSamplerKind::Cache && !o_.importance_in.empty())
    throw_user_error("--importance-in: the light sampler 'cache' learns its cells in its own pass and cannot use a saved "
                     "estimate (use --light-sampler importance-bvh)");
  if (!o_.resume.empty() && server_) resumed_ = read_checkpoint(o_.resume, o_.checkpoint_key, o_.width, o_.height);
}

// The threads, the ray-tracing structure, the camera and the integrator's settings
void RenderJob::build() {
  if (o_.threads > 0) limit_.emplace(tbb::global_control::max_allowed_parallelism, size_t(o_.threads));
  const auto t_build = Clock::now();
  accel_.emplace(scene_);
  result_.accel_seconds = seconds_since(t_build);
  camera_.emplace(*cam_desc_, o_.width, o_.height);
  settings_.max_depth = o_.max_depth;
  settings_.seed = o_.seed;
  settings_.packet_width = o_.packet_width != 0 ? o_.packet_width : (Accel::native_packet_width() >= 16 ? 16 : 8);
}

// Light selection. The view-importance strategies first run the estimation pass (Wald et al. 2003,
// sec. 4 step 1), which counts towards the render time; the cache learns its cells in the same pass.
void RenderJob::choose_lights() {
  t0_ = Clock::now();
  cpu0_ = process_cpu_seconds();
  inputs_.importance = o_.importance;
  result_.estimate_counters = RayCounters(0);
  if (light_sampler_needs_estimate(o_.light_sampler)) {
    if (!o_.importance_in.empty()) {
      estimate_ = LightImportance::load(o_.importance_in, scene_.lights.size());
    } else {
      LightSampler estimation = estimation_light_sampler(scene_, o_.light_sampler);
      IntegratorSettings est_settings = settings_;
      est_settings.seed = hash_values(o_.seed, 0xe5717a7eull);  // independent of the render's samples
      RenderContext est_ctx{scene_, *accel_, *camera_, estimation, est_settings};
      EstimateSettings es;
      es.paths_per_pixel = o_.importance.paths_per_pixel;
      es.tile_size = o_.tile_size;
      const bool cache = o_.light_sampler == LightSamplerKind::Cache;
      const EstimatePlan plan = plan_estimate(est_ctx, es, cache ? &o_.cache : nullptr);
      learning_.grid = plan.grid;
      estimate_ = estimate_on_farm(farm_, est_ctx, plan, plan.cells ? &learning_.cells : nullptr, result_.estimate_counters);
      if (cache && !plan.cells) learning_.cells.finish();  // no cells to learn (one light): finished empty
      if (cache) {
        inputs_.cells = &learning_.cells;
        inputs_.grid = learning_.grid;
        inputs_.cache = o_.cache;
      }
    }
    result_.estimate_seconds = seconds_since(t0_);
    if (!o_.importance_out.empty() && server_) estimate_.save(o_.importance_out);
    inputs_.estimate = &estimate_;
  }
  ImportanceWeights kept;
  const auto t_cache = Clock::now();
  light_sampler_.emplace(create_light_sampler(o_.light_sampler, scene_, inputs_, &kept));
  if (const LightCacheSampler* cache = light_sampler_->cache()) {
    result_.cache_build_seconds = seconds_since(t_cache);
    result_.cache = cache->stats();
  }
  result_.light_sampler = light_sampler_->name();
  result_.active_lights = inputs_.estimate ? kept.active : scene_.lights.size();
  result_.cut_share = kept.cut_share;
  ctx_.emplace(RenderContext{scene_, *accel_, *camera_, *light_sampler_, settings_});
}

// Path guiding (integrators/guide/guide.h): the render's first train_spp samples per pixel train the
// guide, rebuilt after every whole pass; the integrator sees `guide` through ctx. As with the cache's
// refinement, every pass samples a guide fixed before it and built from other samples, so every pass
// is unbiased, and the fixed-point sums make it independent of the tile order and the processes.
// Then the integrator, and the cache's progressive refinement: the render's shadow rays of its first
// refine_spp samples per pixel are added to the learnt cells after every whole pass, and the next pass
// samples from the rebuilt cache (the integrator sees light_sampler by reference).
void RenderJob::prepare_guide() {
  guiding_ = o_.guide.enabled && o_.integrator == IntegratorKind::Path;
  if (guiding_) {
    const auto t_guide = Clock::now();
    guide_grid_.size = o_.guide.cell_size > 0 ? o_.guide.cell_size : o_.guide.cell_factor * median_first_hit_distance(*ctx_);
    if (!(guide_grid_.size > 0)) guide_grid_.size = 1;  // nothing in view: any size
    guide_ = PathGuide(guide_grid_, guide_credit_, o_.guide);
    if (resumed_) {
      for (const GuideCredit::Entry& e : resumed_->guide) guide_credit_.append(e);
      guide_credit_.finish();
    }
    if (farm_.distributed()) {  // the resumed sums to every process
      share_guide_sums(farm_, guide_credit_);
      guide_credit_.finish();
    }
    if (!guide_credit_.empty()) guide_ = PathGuide(guide_grid_, guide_credit_, o_.guide);
    result_.guide_build_seconds = seconds_since(t_guide);
    result_.guide = guide_.stats();
  }
  ctx_->guide = &guide_;
  integrator_ = create_integrator(o_.integrator, *ctx_);
  refine_ = light_sampler_->cache() && o_.cache.refine_spp > 0 && o_.integrator == IntegratorKind::Path;
  if (refine_) learnt_only_ = learning_.cells;
}

// The film, and what a resumed checkpoint had: film, splats, counters, samples and passes
void RenderJob::restore_checkpoint() {
  result_.film = Film(o_.width, o_.height);
  tiles_ = make_tiles(o_.width, o_.height, o_.tile_size);
  resumed_counters_.emplace(scene_.lights.size());
  if (resumed_) {
    result_.film.set_tile_bytes(TileRect{0, 0, o_.width, o_.height}, resumed_->film);
    if (SplatFilm* sf = integrator_->splat_film()) {
      if (resumed_->splats.size() != 3 * size_t(o_.width) * size_t(o_.height))
        throw_user_error("{}: --resume: the checkpoint has no splats for this integrator", o_.resume);
      sf->set_raw(resumed_->splats);
    }
    resumed_counters_->merge(unflatten(resumed_->counters));
    done_ = resumed_->done;
    result_.passes = resumed_->passes;
    pass_size_ = resumed_->pass_size;
    resumed_seconds_ = resumed_->seconds;
    result_.resumed_spp = done_;
  }
  const uint64_t pixels = uint64_t(o_.width) * uint64_t(o_.height);
  progress_.emplace(o_.progress && server_, o_.time_seconds, o_.spp > 0 ? pixels * uint64_t(std::max(0, o_.spp - int(done_))) : 0);
  last_checkpoint_ = Clock::now();
}

// Progressive passes of 1, 1, 2, 4, ... samples (at most 16), so a time limit or Ctrl-C stops soon
// and an interrupted render still has every pixel sampled about equally.
void RenderJob::run_passes() {
  uint32_t n = 0;
  while (plan_pass(n)) {
    const bool refine_pass = refine_ && done_ < o_.cache.refine_spp;
    const bool guide_pass = guiding_ && done_ < o_.guide.train_spp;
    const size_t tiles_done = render_tiles(n, refine_pass, guide_pass);
    ++result_.passes;
    const bool whole_pass = tiles_done == tiles_.size();
    if (whole_pass) done_ += n;
    if (guide_pass) rebuild_guide(whole_pass);
    if (refine_pass && whole_pass && !stop_) refine_cache();
    if (pass_size_ < 16 && result_.passes >= 2) pass_size_ *= 2;
    after_pass(whole_pass);
  }
}

// The pass plan, decided by the server and followed by every process: go on?, the samples done, the
// pass size. Sets the pass's samples per pixel.
bool RenderJob::plan_pass(uint32_t& n) {
  uint32_t plan[3] = {(o_.spp == 0 || done_ < uint32_t(o_.spp)) && !stop_ && !cancelled() && !out_of_time(), done_, pass_size_};
  farm_.broadcast_value(plan);
  done_ = plan[1];
  pass_size_ = plan[2];
  n = pass_size_;
  if (o_.spp > 0) n = std::min(n, uint32_t(o_.spp) - done_);
  return plan[0] != 0;
}

// One pass's tiles on the farm; returns the tiles done (on the server). Distributed, a tile's film
// pixels go to the worker and come back with, in a training pass, its guide sums (no cache refinement
// there: refused in check_options); in one process the tiles render into the film directly.
size_t RenderJob::render_tiles(uint32_t n, bool refine_pass, bool guide_pass) {
  const bool ship = farm_.distributed();
  Film& film = result_.film;
  if (refine_pass) pass_cells_.assign(tiles_.size(), CellCredit{});
  if (guide_pass) pass_guide_.assign(tiles_.size(), GuideCredit{});
  const uint32_t s0 = done_;
  const size_t tiles_done = farm_.run(
      tiles_.size(), [&](size_t t) { return film.tile_bytes(tiles_[t]); },
      [&](size_t t, std::span<const std::byte> in) {
        enable_flush_to_zero();
        if (ship) film.set_tile_bytes(tiles_[t], in);
        GuideCredit shipped;
        if (refine_pass || guide_pass) {
          // What tile t's samples learn in this pass
          PassLearning l;
          if (refine_pass) {
            l.cells = &pass_cells_[t];
            l.cell_grid = inputs_.grid;
          }
          l.guide = guide_pass ? (ship ? &shipped : &pass_guide_[t]) : nullptr;
          l.guide_grid = guide_grid_;
          integrator_->render_tile_learning(tiles_[t], s0, s0 + n, film, counters_.local(), l);
        } else {
          integrator_->render_tile(tiles_[t], s0, s0 + n, film, counters_.local());
        }
        if (!ship) return Bytes{};
        WireWriter w;
        w.put_bytes(film.tile_bytes(tiles_[t]));
        if (guide_pass) w.put_vector(std::vector<GuideCredit::Entry>(shipped.entries().begin(), shipped.entries().end()));
        return w.take();
      },
      [&](size_t t, std::span<const std::byte> out) {
        if (ship) {
          WireReader r(out);
          film.set_tile_bytes(tiles_[t], r.get_bytes());
          if (guide_pass)
            for (const GuideCredit::Entry& e : r.get_vector<GuideCredit::Entry>()) pass_guide_[t].append(e);
        }
        progress_->advance(uint64_t(tiles_[t].width()) * uint64_t(tiles_[t].height()) * n);
      },
      [&] { return cancelled() || out_of_time(); });
  if (server_ && tiles_done < tiles_.size()) stop_ = true;
  return tiles_done;
}

// The pass's sums into the guide's, and the guide rebuilt for the next pass (on every process: the
// server's merged part goes to all)
void RenderJob::rebuild_guide(bool whole_pass) {
  const auto t_guide = Clock::now();
  uint32_t rebuild = whole_pass && !stop_;
  GuideCredit part;
  if (server_)
    for (const GuideCredit& c : pass_guide_) part.merge(c);
  part.finish();
  if (farm_.distributed()) {
    farm_.broadcast_value(rebuild);
    if (rebuild) share_guide_sums(farm_, part);
  }
  pass_guide_.clear();
  if (rebuild) {
    guide_credit_.merge_finished(part);
    guide_ = PathGuide(guide_grid_, guide_credit_, o_.guide);
    result_.guide = guide_.stats();
  }
  result_.guide_build_seconds += seconds_since(t_guide);
}

// The pass's shadow rays into the learnt cells, and the cache rebuilt for the next pass. Each pass's
// samples use a distribution fixed before the pass, built from other samples: every pass is unbiased,
// and so is their average. Credits are fixed point, so the result does not depend on the tile order.
void RenderJob::refine_cache() {
  const auto t_refine = Clock::now();
  for (const CellCredit& c : pass_cells_) learning_.cells.merge(c);
  learning_.cells.finish();
  pass_cells_.clear();
  *light_sampler_ = LightSampler(light_sampler_->name(),
                                 light_sampler_->cache()->with_cells(scene_, LearntCells::from_credits(learning_.cells, &learnt_only_), o_.cache));
  result_.cache_build_seconds += seconds_since(t_refine);
  result_.cache = light_sampler_->cache()->stats();
}

// After a whole pass: the image so far to on_pass, and a checkpoint when one is due
void RenderJob::after_pass(bool whole_pass) {
  const bool checkpoint_due = !o_.checkpoint.empty() && whole_pass && seconds_since(last_checkpoint_) >= o_.checkpoint_seconds;
  uint32_t after[2] = {o_.on_pass != nullptr, checkpoint_due};
  farm_.broadcast_value(after);
  if (!after[0] && !after[1]) return;
  const auto t_cb = Clock::now();
  gather_splats();
  RayCounters all = after[1] ? gather_counters() : RayCounters(0);
  if (server_ && after[1]) {
    all.merge(*resumed_counters_);
    Checkpoint c;
    c.done = done_;
    c.passes = result_.passes;
    c.pass_size = pass_size_;
    c.seconds = elapsed();
    c.film = result_.film.tile_bytes(TileRect{0, 0, o_.width, o_.height});
    if (SplatFilm* sf = integrator_->splat_film()) c.splats = sf->raw();
    c.counters = flatten(all);
    c.guide.assign(guide_credit_.entries().begin(), guide_credit_.entries().end());
    write_checkpoint(o_.checkpoint, o_.checkpoint_key, o_.width, o_.height, c);
    last_checkpoint_ = Clock::now();
  }
  if (server_ && after[0]) {
    result_.splats = integrator_->splat_image_for_samples(result_.film.total_samples());
    o_.on_pass(result_.image(), done_, elapsed());
  }
  callback_seconds_ += seconds_since(t_cb);
}

// The farm's splats on the server: the checkpoint's, the server's own tiles' and the workers' running
// sums (fixed point: integer sums in any order give the same film). The server's film holds what was set
// last plus what its own tiles splatted since, so its own part grows by the difference.
void RenderJob::gather_splats() {
  SplatFilm* sf = integrator_->splat_film();
  if (!farm_.distributed() || !sf) return;
  std::vector<uint64_t> sums = sf->raw();
  if (server_) {
    if (splat_set_.empty()) {
      splat_set_ = resumed_ && !resumed_->splats.empty() ? resumed_->splats : std::vector<uint64_t>(sums.size(), 0);
      splat_mine_.assign(sums.size(), 0);
    }
    for (size_t i = 0; i < sums.size(); ++i) {
      splat_mine_[i] += sums[i] - splat_set_[i];
      sums[i] = (resumed_ && !resumed_->splats.empty() ? resumed_->splats[i] : 0) + splat_mine_[i];
    }
  }
  farm_.sum_to_server(sums);
  if (server_) {
    sf->set_raw(sums);
    splat_set_ = std::move(sums);
  }
}

// Every process's counters, summed on the server
RayCounters RenderJob::gather_counters() {
  RayCounters mine(scene_.lights.size());
  counters_.combine_each([&](const RayCounters& c) { mine.merge(c); });
  if (!farm_.distributed()) return mine;
  std::vector<uint64_t> v = flatten(mine);
  farm_.sum_to_server(v);
  return unflatten(v);
}

// The image (film plus splats), the counters, and what the farm did
RenderResult RenderJob::finish() {
  progress_->finish();
  result_.render_seconds = elapsed();
  result_.cpu_seconds = process_cpu_seconds() - cpu0_;
  gather_splats();
  result_.splats = integrator_->splat_image_for_samples(result_.film.total_samples());
  result_.spp_completed = done_;
  result_.interrupted = cancelled();
  result_.counters = gather_counters();
  result_.camera_rays_this_run = result_.counters.camera_rays;
  result_.counters.merge(*resumed_counters_);
  if (farm_.distributed()) {
    const FarmStats now = farm_.stats();
    result_.farm.tiles = now.tiles - farm_before_.tiles;
    result_.farm.tiles_by_rank = now.tiles_by_rank;
    for (size_t k = 0; k < std::min(now.tiles_by_rank.size(), farm_before_.tiles_by_rank.size()); ++k)
      result_.farm.tiles_by_rank[k] -= farm_before_.tiles_by_rank[k];
    result_.farm.bytes_to_workers = now.bytes_to_workers - farm_before_.bytes_to_workers;
    result_.farm.bytes_to_server = now.bytes_to_server - farm_before_.bytes_to_server;
    result_.farm.run_seconds = now.run_seconds - farm_before_.run_seconds;
    result_.farm.server_busy_seconds = now.server_busy_seconds - farm_before_.server_busy_seconds;
  }
  return std::move(result_);
}

}  // namespace

RenderResult render(const Scene& scene, const RenderOptions& options) {
  RenderJob job(scene, options);
  job.check_options();
  job.build();
  job.choose_lights();
  job.prepare_guide();
  job.restore_checkpoint();
  job.run_passes();
  return job.finish();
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
  if (!options.resume.empty())
    j["resumed"] = {{"spp", r.resumed_spp}, {"camera_rays_this_run", r.camera_rays_this_run}};
  j["wall_seconds"] = {{"load", r.load_seconds}, {"accel_build", r.accel_seconds}, {"render", r.render_seconds}, {"estimate", r.estimate_seconds}};
  j["cpu_seconds"] = r.cpu_seconds;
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
  if (r.light_sampler == name(LightSamplerKind::Cache))
    j["cache"] = {{"cells", r.cache.cells},
                  {"raised_floor_cells", r.cache.raised_floor_cells},
                  {"floor_only_cells", r.cache.floor_only_cells},
                  {"cut_nodes", r.cache.cut_nodes},
                  {"near_nodes", r.cache.near_nodes},
                  {"entries", r.cache.entries},
                  {"bytes", r.cache.bytes},
                  {"bytes_per_cell", r.cache.cells > 0 ? double(r.cache.bytes) / double(r.cache.cells) : 0.0},
                  {"cell_size", r.cache.cell_size},
                  {"build_seconds", r.cache_build_seconds}};
  if (options.guide.enabled && r.integrator == name(IntegratorKind::Path))
    j["guide"] = {{"cells", r.guide.cells},
                  {"radiance_cells", r.guide.radiance_cells},
                  {"learnt_cells", r.guide.learnt_cells},
                  {"nodes", r.guide.nodes},
                  {"leaves", r.guide.leaves},
                  {"training_samples", r.guide.samples},
                  {"train_spp", options.guide.train_spp},
                  {"alpha", options.guide.alpha},
                  {"bytes", r.guide.bytes},
                  {"bytes_per_cell", r.guide.cells > 0 ? double(r.guide.bytes) / double(r.guide.cells) : 0.0},
                  {"cell_size", r.guide.cell_size},
                  {"build_seconds", r.guide_build_seconds}};
  if (r.processes > 1)
    j["distributed"] = {{"processes", r.processes},
                        {"tiles", r.farm.tiles},
                        {"tiles_by_rank", r.farm.tiles_by_rank},
                        {"bytes_to_workers", r.farm.bytes_to_workers},
                        {"bytes_to_server", r.farm.bytes_to_server},
                        {"bytes_per_tile", r.farm.tiles ? double(r.farm.bytes_to_workers + r.farm.bytes_to_server) / double(r.farm.tiles) : 0.0},
                        {"farm_seconds", r.farm.run_seconds},
                        {"server_busy_seconds", r.farm.server_busy_seconds},
                        {"server_busy_share", r.farm.run_seconds > 0 ? r.farm.server_busy_seconds / r.farm.run_seconds : 0.0}};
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
