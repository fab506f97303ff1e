#include "render/renderer.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <sys/resource.h>

#include <zlib.h>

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

// Format 3 holds the guide's training sums (2 added them, or the CRC, on two branches) and ends with
// the CRC-32 (zlib) of every byte before it: a damaged file is refused, not resumed into wrong pixels.
constexpr const char* kCheckpointMagic = "candela-checkpoint-3";

uint32_t crc32_of(std::span<const std::byte> bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  // zlib takes at most 4 GB per call
  for (size_t at = 0; at < bytes.size();) {
    const size_t n = std::min<size_t>(bytes.size() - at, 1u << 30);
    crc = crc32(crc, reinterpret_cast<const Bytef*>(bytes.data() + at), uInt(n));
    at += n;
  }
  return uint32_t(crc);
}

// The estimation pass on the farm's workers: each tile's part comes back to the server, which adds
// the parts in tile order (as the single-process pass does) and sends the merged estimate, and the
// cache's credits, to everyone.
LightImportance distributed_estimate(TileFarm& farm, const RenderContext& ctx, const EstimatePlan& plan,
                                     CellCredit* cells, RayCounters& counters) {
  const size_t lights = ctx.scene.lights.size();
  LightImportance total(lights);
  std::vector<std::optional<EstimatePart>> pending(plan.tiles.size());
  size_t next = 0;
  farm.run(
      plan.tiles.size(), [](size_t) { return Bytes{}; },
      [&](size_t t, std::span<const std::byte>) {
        const EstimatePart part = estimate_part(ctx, plan, t);
        WireWriter w;
        write_importance(w, part.importance);
        write_cells(w, part.cells);
        w.put_vector(flatten(part.counters));
        return w.take();
      },
      [&](size_t t, std::span<const std::byte> bytes) {
        WireReader r(bytes);
        EstimatePart part;
        part.importance = read_importance(r, lights);
        part.cells = read_cells(r);
        part.counters = unflatten(r.get_vector<uint64_t>());
        pending[t] = std::move(part);
        for (; next < pending.size() && pending[next]; ++next) {
          merge_part(*pending[next], total, cells, counters);
          pending[next].reset();
        }
      },
      [] { return false; });
  if (cells) cells->finish();
  WireWriter w;
  if (farm.server()) {
    CANDELA_CHECK(next == pending.size());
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

struct Checkpoint {
  uint32_t done = 0, passes = 0, pass_size = 1;
  double seconds = 0;
  Bytes film;
  std::vector<uint64_t> splats;
  std::vector<uint64_t> counters;
  std::vector<GuideCredit::Entry> guide;  // the guide's training sums so far (empty without guiding)
};

void write_checkpoint(const std::string& path, const std::string& key, int width, int height, const Checkpoint& c) {
  WireWriter w;
  w.put_string(kCheckpointMagic);
  w.put_string(key);
  w.put(int32_t(width));
  w.put(int32_t(height));
  w.put(c.done);
  w.put(c.passes);
  w.put(c.pass_size);
  w.put(c.seconds);
  w.put_bytes(c.film);
  w.put_vector(c.splats);
  w.put_vector(c.counters);
  w.put_vector(c.guide);
  w.put(crc32_of(w.bytes()));
  const Bytes& b = w.bytes();
  write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(b.data()), b.size()));
}

Checkpoint read_checkpoint(const std::string& path, const std::string& key, int width, int height) {
  const std::string data = read_regular_file(path, "the --resume checkpoint");
  const auto bytes = std::as_bytes(std::span<const char>(data.data(), data.size()));
  try {
    std::string magic;
    try {
      magic = WireReader(bytes).get_string();
    } catch (const std::runtime_error&) {
    }
    if (magic == "candela-checkpoint-1")
      throw_user_error("{}: --resume: the checkpoint was written by an older Candela, without a checksum; render again", path);
    if (magic == "candela-checkpoint-2")
      throw_user_error("{}: --resume: the checkpoint was written by an older Candela (format 2); render again", path);
    if (magic != kCheckpointMagic) throw_user_error("{}: --resume: not a Candela checkpoint (format '{}')", path, kCheckpointMagic);
    // The checksum before anything else is believed
    if (bytes.size() < sizeof(uint32_t)) throw std::runtime_error("too short");
    const auto body = bytes.first(bytes.size() - sizeof(uint32_t));
    uint32_t stored = 0;
    std::memcpy(&stored, bytes.data() + body.size(), sizeof stored);
    if (crc32_of(body) != stored) throw_user_error("{}: --resume: the checkpoint is damaged (its checksum does not match)", path);
    WireReader r(body);
    r.get_string();
    if (r.get_string() != key)
      throw_user_error("{}: --resume: the checkpoint is of another render (scene, camera, size, seed or sampling options differ)", path);
    const int32_t w = r.get<int32_t>(), h = r.get<int32_t>();
    if (w != width || h != height) throw_user_error("{}: --resume: the checkpoint is {}x{}, the render {}x{}", path, w, h, width, height);
    Checkpoint c;
    c.done = r.get<uint32_t>();
    c.passes = r.get<uint32_t>();
    c.pass_size = r.get<uint32_t>();
    c.seconds = r.get<double>();
    const auto film = r.get_bytes();
    c.film.assign(film.begin(), film.end());
    c.splats = r.get_vector<uint64_t>();
    c.counters = r.get_vector<uint64_t>();
    c.guide = r.get_vector<GuideCredit::Entry>();
    if (!r.done() || c.film.size() != size_t(width) * size_t(height) * Film::kPixelBytes || c.pass_size == 0 || c.pass_size > 16)
      throw std::runtime_error("malformed");
    return c;
  } catch (const std::runtime_error& e) {
    if (dynamic_cast<const UserError*>(&e)) throw;
    throw_user_error("{}: --resume: the checkpoint is damaged ({})", path, e.what());
  }
}

}  // namespace

RenderResult render(const Scene& scene, const RenderOptions& options) {
  validate_options(options);
  TileFarm* farm = options.farm && options.farm->distributed() ? options.farm : nullptr;
  const bool server = !farm || farm->server();
  RenderResult result;
  result.processes = farm ? farm->size() : 1;
  const FarmStats farm_before = farm ? farm->stats() : FarmStats{};
  const CameraDesc& cam_desc = options.camera.empty() ? scene.cameras.at(0) : scene.cameras[scene.find_camera(options.camera)];
  result.camera = cam_desc.name;
  if (!light_sampler_needs_estimate(options.light_sampler)) create_light_sampler(options.light_sampler, scene);  // name check
  result.integrator = options.integrator;
  if (farm && options.cache.refine_spp > 0 && options.light_sampler == "cache")
    throw_user_error("--cache-refine: not available in a distributed render yet");
  if (!options.resume.empty() && options.cache.refine_spp > 0 && options.light_sampler == "cache")
    throw_user_error("--resume: cannot continue a render with --cache-refine (its cells are not in the checkpoint)");
  if (options.light_sampler == "cache" && !options.importance_in.empty())
    throw_user_error("--importance-in: the light sampler 'cache' learns its cells in its own pass and cannot use a saved "
                     "estimate (use --light-sampler importance-bvh)");
  std::optional<Checkpoint> resumed;
  if (!options.resume.empty() && server)
    resumed = read_checkpoint(options.resume, options.checkpoint_key, options.width, options.height);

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
  const double cpu0 = process_cpu_seconds();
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
      const bool cache = options.light_sampler == "cache";
      if (farm) {
        const EstimatePlan plan = plan_estimate(est_ctx, es, cache ? &options.cache : nullptr);
        learning.grid = plan.grid;
        estimate = distributed_estimate(*farm, est_ctx, plan, plan.cells ? &learning.cells : nullptr, result.estimate_counters);
      } else if (cache) {
        learning = learn_light_cache(est_ctx, es, options.cache, result.estimate_counters);
        estimate = std::move(learning.global);
      } else {
        estimate = estimate_light_importance(est_ctx, es, result.estimate_counters);
      }
      if (cache) {
        inputs.cells = &learning.cells;
        inputs.grid = learning.grid;
        inputs.cache = options.cache;
      }
    }
    result.estimate_seconds = seconds_since(t0);
    if (!options.importance_out.empty() && server) estimate.save(options.importance_out);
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
  // Path guiding (integrators/guide/guide.h): the render's first train_spp samples per pixel train the
  // guide, rebuilt after every whole pass; the integrator sees `guide` through ctx. As with the cache's
  // refinement, every pass samples a guide fixed before it and built from other samples, so every pass
  // is unbiased, and the fixed-point sums make it independent of the tile order and the processes.
  const bool guiding = options.guide.enabled && options.integrator == "path";
  PathGuide guide;
  GuideCredit guide_credit;  // every training pass's sums
  std::vector<GuideCredit> pass_guide;
  CellGrid guide_grid;
  if (guiding) {
    const auto t_guide = Clock::now();
    guide_grid.size = options.guide.cell_size > 0 ? options.guide.cell_size : options.guide.cell_factor * median_first_hit_distance(ctx);
    if (!(guide_grid.size > 0)) guide_grid.size = 1;  // nothing in view: any size
    guide = PathGuide(guide_grid, guide_credit, options.guide);
    if (resumed) {
      for (const GuideCredit::Entry& e : resumed->guide) guide_credit.append(e);
      guide_credit.finish();
    }
    if (farm) {  // the resumed sums to every process
      WireWriter w;
      w.put_vector(std::vector<GuideCredit::Entry>(guide_credit.entries().begin(), guide_credit.entries().end()));
      Bytes b = w.take();
      farm->broadcast(b);
      WireReader r(b);
      guide_credit.clear();
      for (const GuideCredit::Entry& e : r.get_vector<GuideCredit::Entry>()) guide_credit.append(e);
      guide_credit.finish();
    }
    if (!guide_credit.empty()) guide = PathGuide(guide_grid, guide_credit, options.guide);
    result.guide_build_seconds = seconds_since(t_guide);
    result.guide = guide.stats();
  }
  ctx.guide = &guide;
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

  // Progressive passes of 1, 1, 2, 4, ... samples (at most 16), so a time limit or Ctrl-C stops soon
  // and an interrupted render still has every pixel sampled about equally.
  uint32_t done = 0, pass_size = 1;
  double resumed_seconds = 0;
  std::vector<uint64_t> splat_base;  // the resumed checkpoint's splats (a server that renders none adds the workers')
  RayCounters resumed_counters(scene.lights.size());
  if (resumed) {
    result.film.set_tile_bytes(TileRect{0, 0, options.width, options.height}, resumed->film);
    if (SplatFilm* sf = integrator->splat_film()) {
      if (resumed->splats.size() != 3 * size_t(options.width) * size_t(options.height))
        throw_user_error("{}: --resume: the checkpoint has no splats for this integrator", options.resume);
      sf->set_raw(resumed->splats);
      splat_base = resumed->splats;
    }
    resumed_counters.merge(unflatten(resumed->counters));
    done = resumed->done;
    result.passes = resumed->passes;
    pass_size = resumed->pass_size;
    resumed_seconds = resumed->seconds;
    result.resumed_spp = done;
  }

  const uint64_t pixels = uint64_t(options.width) * uint64_t(options.height);
  Progress progress(options.progress && server, options.time_seconds,
                    options.spp > 0 ? pixels * uint64_t(std::max(0, options.spp - int(done))) : 0);
  double callback_seconds = 0;  // time spent in on_pass and checkpoints, excluded from the time limit and the stats
  auto elapsed = [&] { return resumed_seconds + seconds_since(t0) - callback_seconds; };
  auto out_of_time = [&] { return options.time_seconds > 0 && elapsed() >= options.time_seconds; };
  auto cancelled = [&] { return options.cancel && options.cancel->load(std::memory_order_relaxed); };
  auto last_checkpoint = Clock::now();

  // The farm's splats on the server: the workers' sums plus what the checkpoint had
  auto gather_splats = [&] {
    SplatFilm* sf = integrator->splat_film();
    if (!farm || !sf) return;
    std::vector<uint64_t> sums = server ? std::vector<uint64_t>(3 * pixels, 0) : sf->raw();
    farm->sum_to_server(sums);
    if (server) {
      for (size_t i = 0; i < splat_base.size(); ++i) sums[i] += splat_base[i];
      sf->set_raw(sums);
    }
  };
  // Every process's counters, summed on the server
  auto gather_counters = [&] {
    RayCounters mine(scene.lights.size());
    counters.combine_each([&](const RayCounters& c) { mine.merge(c); });
    if (!farm) return mine;
    std::vector<uint64_t> v = flatten(mine);
    farm->sum_to_server(v);
    return unflatten(v);
  };

  std::atomic<bool> stop{false};
  while (true) {
    // The pass plan, decided by the server: go on?, the samples, the pass size
    uint32_t plan[3] = {(options.spp == 0 || done < uint32_t(options.spp)) && !stop && !cancelled() && !out_of_time(), done, pass_size};
    if (farm) {
      farm->broadcast_value(plan);
      done = plan[1];
      pass_size = plan[2];
    }
    if (!plan[0]) break;
    uint32_t n = pass_size;
    if (options.spp > 0) n = std::min(n, uint32_t(options.spp) - done);
    size_t tiles_done = 0;
    const bool refine_pass = refine && done < options.cache.refine_spp;
    const bool guide_pass = guiding && done < options.guide.train_spp;
    const bool learning_pass = refine_pass || guide_pass;
    if (refine_pass) pass_cells.assign(tiles.size(), CellCredit{});
    if (guide_pass) pass_guide.assign(tiles.size(), GuideCredit{});
    // What tile t's samples learn in this pass
    auto learning_of = [&](size_t t, GuideCredit* guide_part) {
      PassLearning l;
      if (refine_pass) {
        l.cells = &pass_cells[t];
        l.cell_grid = inputs.grid;
      }
      l.guide = guide_part;
      l.guide_grid = guide_grid;
      return l;
    };
    if (farm) {
      // A training pass's tiles come back with their guide sums (no refinement here: refused above)
      tiles_done = farm->run(
          tiles.size(), [&](size_t t) { return result.film.tile_bytes(tiles[t]); },
          [&](size_t t, std::span<const std::byte> in) {
            enable_flush_to_zero();
            result.film.set_tile_bytes(tiles[t], in);
            if (!guide_pass) {
              integrator->render_tile(tiles[t], done, done + n, result.film, counters.local());
              return result.film.tile_bytes(tiles[t]);
            }
            GuideCredit part;
            integrator->render_tile_learning(tiles[t], done, done + n, result.film, counters.local(), learning_of(t, &part));
            WireWriter w;
            w.put_bytes(result.film.tile_bytes(tiles[t]));
            w.put_vector(std::vector<GuideCredit::Entry>(part.entries().begin(), part.entries().end()));
            return w.take();
          },
          [&](size_t t, std::span<const std::byte> out) {
            if (guide_pass) {
              WireReader r(out);
              result.film.set_tile_bytes(tiles[t], r.get_bytes());
              for (const GuideCredit::Entry& e : r.get_vector<GuideCredit::Entry>()) pass_guide[t].append(e);
            } else {
              result.film.set_tile_bytes(tiles[t], out);
            }
            progress.advance(uint64_t(tiles[t].width()) * uint64_t(tiles[t].height()) * n);
          },
          [&] { return cancelled() || out_of_time(); });
      if (server && tiles_done < tiles.size()) stop = true;
    } else {
      std::atomic<size_t> finished{0};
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
              if (learning_pass)
                integrator->render_tile_learning(tiles[t], done, done + n, result.film, counters.local(),
                                                 learning_of(t, guide_pass ? &pass_guide[t] : nullptr));
              else integrator->render_tile(tiles[t], done, done + n, result.film, counters.local());
              finished.fetch_add(1);
              progress.advance(uint64_t(tiles[t].width()) * uint64_t(tiles[t].height()) * n);
            }
          },
          tbb::simple_partitioner());
      tiles_done = finished;
    }
    ++result.passes;
    const bool whole_pass = tiles_done == tiles.size();
    if (whole_pass) done += n;
    if (guide_pass) {
      // The pass's sums into the guide's, and the guide rebuilt for the next pass (on every process: the
      // server's merged part goes to all)
      const auto t_guide = Clock::now();
      uint32_t rebuild = whole_pass && !stop;
      GuideCredit part;
      if (server)
        for (const GuideCredit& c : pass_guide) part.merge(c);
      part.finish();
      if (farm) {
        farm->broadcast_value(rebuild);
        if (rebuild) {
          WireWriter w;
          w.put_vector(std::vector<GuideCredit::Entry>(part.entries().begin(), part.entries().end()));
          Bytes b = w.take();
          farm->broadcast(b);
          WireReader r(b);
          part.clear();
          for (const GuideCredit::Entry& e : r.get_vector<GuideCredit::Entry>()) part.append(e);
        }
      }
      pass_guide.clear();
      if (rebuild) {
        guide_credit.merge_finished(part);
        guide = PathGuide(guide_grid, guide_credit, options.guide);
        result.guide = guide.stats();
      }
      result.guide_build_seconds += seconds_since(t_guide);
    }
    if (refine_pass && whole_pass && !stop) {
      const auto t_refine = Clock::now();
      for (const CellCredit& c : pass_cells) learning.cells.merge(c);
      learning.cells.finish();
      pass_cells.clear();
      light_sampler = LightSampler(light_sampler.name(), light_sampler.cache()->with_cells(scene, LearntCells::from_credits(learning.cells, &learnt_only), options.cache));
      result.cache_build_seconds += seconds_since(t_refine);
      result.cache = light_sampler.cache()->stats();
    }
    if (pass_size < 16 && result.passes >= 2) pass_size *= 2;
    // After a whole pass: the image so far to on_pass, and a checkpoint when one is due
    const bool checkpoint_due = !options.checkpoint.empty() && whole_pass &&
                                seconds_since(last_checkpoint) >= options.checkpoint_seconds;
    uint32_t after[2] = {options.on_pass != nullptr, checkpoint_due};
    if (farm) farm->broadcast_value(after);
    if (after[0] || after[1]) {
      auto t_cb = Clock::now();
      gather_splats();
      RayCounters all = after[1] ? gather_counters() : RayCounters(0);
      if (server && after[1]) {
        all.merge(resumed_counters);
        Checkpoint c;
        c.done = done;
        c.passes = result.passes;
        c.pass_size = pass_size;
        c.seconds = elapsed();
        c.film = result.film.tile_bytes(TileRect{0, 0, options.width, options.height});
        if (SplatFilm* sf = integrator->splat_film()) c.splats = sf->raw();
        c.counters = flatten(all);
        c.guide.assign(guide_credit.entries().begin(), guide_credit.entries().end());
        write_checkpoint(options.checkpoint, options.checkpoint_key, options.width, options.height, c);
        last_checkpoint = Clock::now();
      }
      if (server && after[0]) {
        result.splats = integrator->splat_image_for_samples(result.film.total_samples());
        options.on_pass(result.image(), done, elapsed());
      }
      callback_seconds += seconds_since(t_cb);
    }
  }
  progress.finish();
  result.render_seconds = elapsed();
  result.cpu_seconds = process_cpu_seconds() - cpu0;
  gather_splats();
  result.splats = integrator->splat_image_for_samples(result.film.total_samples());
  result.spp_completed = done;
  result.interrupted = cancelled();
  result.counters = gather_counters();
  result.camera_rays_this_run = result.counters.camera_rays;
  result.counters.merge(resumed_counters);
  if (farm) {
    const FarmStats now = farm->stats();
    result.farm.tiles = now.tiles - farm_before.tiles;
    result.farm.tiles_by_rank = now.tiles_by_rank;
    for (size_t k = 0; k < std::min(now.tiles_by_rank.size(), farm_before.tiles_by_rank.size()); ++k)
      result.farm.tiles_by_rank[k] -= farm_before.tiles_by_rank[k];
    result.farm.bytes_to_workers = now.bytes_to_workers - farm_before.bytes_to_workers;
    result.farm.bytes_to_server = now.bytes_to_server - farm_before.bytes_to_server;
    result.farm.run_seconds = now.run_seconds - farm_before.run_seconds;
    result.farm.server_busy_seconds = now.server_busy_seconds - farm_before.server_busy_seconds;
  }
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
  if (r.light_sampler == "cache")
    j["cache"] = {{"cells", r.cache.cells},
                  {"raised_floor_cells", r.cache.raised_floor_cells},
                  {"floor_only_cells", r.cache.floor_only_cells},
                  {"cut_nodes", r.cache.cut_nodes},
                  {"entries", r.cache.entries},
                  {"bytes", r.cache.bytes},
                  {"bytes_per_cell", r.cache.cells > 0 ? double(r.cache.bytes) / double(r.cache.cells) : 0.0},
                  {"cell_size", r.cache.cell_size},
                  {"build_seconds", r.cache_build_seconds}};
  if (options.guide.enabled && r.integrator == "path")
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
