#include "render/frame_renderer.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <optional>

#include "core/error.h"
#include "core/fpmode.h"
#include "core/sampling.h"
#include "integrators/estimate/estimate.h"
#include "integrators/igi/vpl_accept.h"
#include "lights/emission.h"
#include "lights/lightsamplers.h"
#include "render/wire.h"
#include "scene/daylight.h"

namespace candela {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// VPL acceptance (--vpl-accept): the view points each candidate VPL is measured at
constexpr int kAcceptViewPoints = 256;

bool same_pose(const CameraDesc& a, const CameraDesc& b) {
  return a.eye == b.eye && a.target == b.target && a.up == b.up && a.vfov_degrees == b.vfov_degrees;
}

// A distributed frame's tile, shaded into its message: with `filter`, the tile and the apron its filter
// reads (no estimation paths there: the neighbour traces those) into a window of G-buffer, filtered into
// `image` and sent as final pixels; without, shaded into `gbuffer` and sent as G-buffer pixels. Then its
// credits (in `grid`'s cells) and its counters.
Bytes shade_tile_message(const RenderContext& ctx, const VplFrame& vpls, const IgiShadeSettings& ss, const TileRect& tile,
                         const RenderContext* est, const CellGrid& grid, const FilterSettings* filter, GBuffer& gbuffer,
                         Image& image) {
  RayCounters rays(0), est_rays(0);
  double est_seconds = 0;
  TileCredit credit;
  credit.grid = grid;
  WireWriter out;
  if (filter) {
    thread_local GBuffer window;
    window.resize(filter_apron(tile, filter->n, image.width, image.height));
    IgiShadeSettings ts = ss;
    ts.estimate_tile = tile;
    igi_shade_tile(ctx, vpls, ts, TileRect{window.x0, window.y0, window.x0 + window.width, window.y0 + window.height},
                   window, est, &credit, rays, est_rays, est_seconds);
    discontinuity_filter(window, *filter, tile, image);
    write_pixel_tile(out, image, tile);
  } else {
    igi_shade_tile(ctx, vpls, ss, tile, gbuffer, est, &credit, rays, est_rays, est_seconds);
    write_gbuffer_tile(out, gbuffer, tile);
  }
  credit.finish();
  write_tile_credit(out, credit);
  out.put_vector(flatten(rays));
  out.put_vector(flatten(est_rays));
  out.put(est_seconds);
  return out.take();
}

}  // namespace

Light switched_off(Light l) {
  std::visit(
      [](auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, AreaLight>) v.radiance = Vec3f(0.0f);
        else if constexpr (std::is_same_v<T, DistantLight>) v.irradiance = Vec3f(0.0f);
        else if constexpr (std::is_same_v<T, InfiniteLight>) v.scale = 0.0f;
        else v.intensity = Vec3f(0.0f);
      },
      l);
  return l;
}

FrameRenderer::FrameRenderer(Scene& scene, const RenderOptions& options) : scene_(scene), options_(options) {
  validate_options(options_);
  validate_igi_settings(options_.igi);
  auto t0 = Clock::now();
  accel_ = std::make_unique<Accel>(scene_);
  accel_seconds_ = ms_since(t0) / 1000;
  original_lights_ = scene_.lights;
  light_bvh_ = std::make_shared<const BVHLightSampler>(scene_);
  enabled_.assign(scene_.lights.size(), 1);
  pdf_ = LightPdf(base_weights());
  set_options(options_);
}

FrameRenderer::~FrameRenderer() = default;

void FrameRenderer::set_options(const RenderOptions& options) {
  validate_options(options);
  validate_igi_settings(options.igi);
  options_ = options;
  if (options_.igi.clusters == 0) {
    if (clusters_for_ != 0 || clusters_.size() != scene_.lights.size()) clusters_ = per_light_clusters(scene_.lights.size());
    clusters_for_ = 0;
  } else if (clusters_for_ != options_.igi.clusters) {
    clusters_ = bvh_cut_clusters(scene_, options_.igi.clusters);
    clusters_for_ = options_.igi.clusters;
  }
  ++scene_version_;  // restarts refinement
}

void FrameRenderer::reset() {
  frame_ = 0;
  pdf_ = LightPdf(base_weights());
  path_deal_ = direct_deal_ = VplDeal();
  fresh_.clear();
  history_.clear();
  still_frames_ = 0;
  vpls_ = VplFrame{};
  ring_filled_ = 0;
  ring_.clear();
  estimate_ = FrameEstimate{};
  cache_grid_ = CellGrid{};
  cache_cells_ = LearntCells{};
  cache_sampler_.reset();
  prev_path_lights_.clear();
  prev_refinement_ = 0;
  accept_threshold_ = 0;
  accum_count_ = 0;
  have_last_ = false;
  ++scene_version_;
}

void FrameRenderer::set_light_enabled(uint32_t light, bool on) {
  CANDELA_CHECK(light < scene_.lights.size());
  if (bool(enabled_[light]) == on) return;
  enabled_[light] = on ? 1 : 0;
  scene_.lights[light] = on ? original_lights_[light] : switched_off(original_lights_[light]);
  ++scene_version_;
}

void FrameRenderer::set_time_of_day(double hours) {
  if (const std::string problem = candela::set_time_of_day(scene_, hours); !problem.empty())
    throw_user_error("{}: {}", scene_.source, problem);
  const uint32_t sun = scene_.daylight->sun;
  original_lights_[sun] = scene_.lights[sun];
  if (!enabled_[sun]) scene_.lights[sun] = switched_off(original_lights_[sun]);
  ++scene_version_;
}

void FrameRenderer::set_material_color(uint32_t material, const Vec3f& color) {
  CANDELA_CHECK(material < scene_.materials.size());
  scene_.materials[material].base_color = color;
  ++scene_version_;
}

std::vector<double> FrameRenderer::enabled_power() const {
  std::vector<double> power(scene_.lights.size(), 0.0);
  for (size_t i = 0; i < power.size(); ++i)
    if (enabled_[i]) power[i] = double(light_power(scene_, scene_.lights[i]));
  return power;
}

std::vector<float> FrameRenderer::base_weights() const {
  return base_light_weights(scene_light_powers(scene_), enabled_);
}

std::vector<double> FrameRenderer::vpl_distribution() const {
  return vpl_distribution(double(options_.igi.vpl_paths), path_deal_, nullptr);
}

std::vector<double> FrameRenderer::direct_distribution() const {
  const IgiSettings& s = options_.igi;
  if (s.vpl_direct == 0 || s.vpl_pdf != VplPdf::Importance) return {};
  return vpl_distribution(double(s.vpl_direct), direct_deal_, nullptr);
}

// What the steps of one frame share: whether the view is still, the refinement, the estimate's part
struct FrameRenderer::FramePlan {
  bool still = false;        // the pose and scene of the last frame
  bool same_view = false;    // still, with refinement on and the same size: this frame refines
  uint32_t refinement = 0;   // the refinement index (0: a fresh frame)
  uint32_t vpl_seed_index = 0;
  bool estimating = false;   // estimation paths run in this frame's tiles
  bool use_cache = false;    // and pick their lights with the estimate's light cache
  bool filtered_in_tiles = false;  // distributed: the workers filtered their tiles and sent final pixels
  Vec3f eye{0.0f};           // the pose's (the sun's and the sky's paths favour the portals near it)
};

const Image& FrameRenderer::render_frame(const CameraDesc& pose) {
  const auto t_frame = Clock::now();
  stats_ = FrameStats();
  stats_.frame = frame_;
  stats_.rays = RayCounters(0);
  stats_.estimate_rays = RayCounters(0);
  FramePlan plan = plan_frame(pose);
  const Camera camera(pose, options_.width, options_.height);
  place_vpls(camera, plan);                            // 1-2
  std::vector<TileCredit> credits = shade_tiles(camera, plan);  // 3
  filter_frame(camera, pose, plan);                    // 4
  fold_estimate(plan, credits);                        // 5
  average_refinement(plan);
  have_last_ = true;
  last_pose_ = pose;
  last_version_ = scene_version_;
  ++frame_;
  stats_.ms_total = ms_since(t_frame);
  return image_;
}

// Refinement: the same view as the last frame accumulates fresh VPL sets
FrameRenderer::FramePlan FrameRenderer::plan_frame(const CameraDesc& pose) {
  const IgiSettings& s = options_.igi;
  FramePlan plan;
  plan.eye = pose.eye;
  plan.still = have_last_ && same_pose(pose, last_pose_) && last_version_ == scene_version_;
  still_frames_ = plan.still ? still_frames_ + 1 : 0;
  plan.same_view = s.refine && plan.still && image_.width == options_.width && image_.height == options_.height;
  plan.refinement = plan.same_view ? accum_count_ : 0;
  plan.vpl_seed_index = plan.refinement;
  if (s.reseed_vpls) plan.vpl_seed_index = uint32_t(frame_ + 1);
  return plan;
}

// 1-2. VPLs from the PDF the previous frames left
void FrameRenderer::place_vpls(const Camera& camera, const FramePlan& plan) {
  const RenderOptions& o = options_;
  const IgiSettings& s = o.igi;
  const auto t = Clock::now();
  const std::vector<double> p = hold_shares(vpl_distribution(double(s.vpl_paths), path_deal_, &path_deal_), path_deal_);
  // The direct budget's light VPLs (importance only: the power IGI is the 2002 system's)
  const bool direct = s.vpl_direct > 0 && s.vpl_pdf == VplPdf::Importance;
  const std::vector<double> pd =
      direct ? hold_shares(vpl_distribution(double(s.vpl_direct), direct_deal_, &direct_deal_), direct_deal_)
             : std::vector<double>{};
  VplSettings vs;
  const bool accept = s.vpl_accept > 1 && s.vpl_pdf == VplPdf::Importance;
  vs.paths = s.vpl_paths;
  vs.copies = accept ? s.vpl_accept : 1;  // the candidates: each dealt path traced k times
  vs.sets = s.interleave * s.interleave;
  vs.max_depth = o.max_depth;
  vs.seed = o.seed;
  vs.refinement = plan.vpl_seed_index;
  vs.counts = s.vpl_counts;
  vs.p_as_is = !path_deal_.held.empty();
  if (direct) {
    vs.direct = s.vpl_direct;
    vs.direct_p = pd;
  }
  if (!scene_.portals.empty()) vs.portal_pmf = portal_pmf_near(scene_, plan.eye);
  // Hysteresis against the previous frame's counts, when its VPLs came from the same seeds
  const std::vector<uint32_t> previous = vpls_.cluster_paths;
  const std::vector<uint32_t> previous_direct = vpls_.cluster_direct;
  if (plan.vpl_seed_index == prev_refinement_ && previous.size() == clusters_.size()) vs.previous_counts = previous;
  if (plan.vpl_seed_index == prev_refinement_ && previous_direct.size() == clusters_.size())
    vs.direct_previous_counts = previous_direct;
  // Inside a cluster, lights are chosen by power (static), so that a path stays on its light and keeps
  // its weight while the PDF moves
  vpls_ = generate_vpls(scene_, *accel_, clusters_, p, vs, s.clusters > 0 ? enabled_power() : std::vector<double>{});
  if (accept) {
    // k times the paths, each with 1/k of the weight; the VPLs kept by what they add to the view, as
    // many as the budget alone places in expectation (integrators/igi/vpl_accept.h)
    const std::vector<ViewPoint> points = view_points(scene_, *accel_, camera, o.width, o.height, kAcceptViewPoints,
                                                      hash_values(o.seed, plan.vpl_seed_index), o.max_depth);
    AcceptSettings as;
    as.paths_per_path = s.vpl_accept;
    as.min_accept = s.vpl_accept_min;
    as.clamp_distance = s.clamp_distance;
    as.max_depth = o.max_depth;
    as.seed = o.seed;
    as.refinement = plan.vpl_seed_index;
    as.held_threshold = accept_threshold_;
    const AcceptStats st = accept_vpls(scene_, *accel_, points, vpls_, as);
    accept_threshold_ = st.threshold;
    stats_.rays.shadow_rays += st.shadow_rays;
    stats_.vpl_candidates = st.candidates;
  }
  stats_.ms_vpls = ms_since(t);
  stats_.vpls = vpls_.vpl_count;
  for (uint32_t c : vpls_.cluster_paths) stats_.vpl_paths += c;
  for (size_t l = 0; l < vpls_.light_paths.size(); ++l)
    stats_.active_lights += vpls_.light_paths[l] > 0 || (!vpls_.light_direct.empty() && vpls_.light_direct[l] > 0) ? 1 : 0;
  for (uint32_t c : vpls_.cluster_direct) stats_.vpls_direct += c;
  stats_.rays.bounce_rays += vpls_.rays;
  // The paths kept from the last frame (same light, same seed)
  size_t kept = 0;
  if (plan.vpl_seed_index == prev_refinement_ && prev_path_lights_.size() == vpls_.path_lights.size())
    for (size_t c = 0; c < vpls_.path_lights.size(); ++c) {
      const auto &a = vpls_.path_lights[c], &b = prev_path_lights_[c];
      for (size_t k = 0; k < std::min(a.size(), b.size()); ++k) kept += a[k] == b[k] ? 1 : 0;
    }
  stats_.vpls_kept = stats_.vpl_paths > 0 ? double(kept) / double(stats_.vpl_paths) : 0.0;
  prev_path_lights_ = vpls_.path_lights;
  prev_refinement_ = plan.vpl_seed_index;
}

// 3. Tiles: shading, and the estimate from the same primary hits; returns the tiles' credits
std::vector<TileCredit> FrameRenderer::shade_tiles(const Camera& camera, FramePlan& plan) {
  const auto t = Clock::now();
  const RenderOptions& o = options_;
  const IgiSettings& s = o.igi;
  const int w = o.width, h = o.height;
  IntegratorSettings is;
  is.max_depth = o.max_depth;
  is.seed = hash_values(o.seed, 0x161ull);
  is.packet_width = o.packet_width != 0 ? o.packet_width : (Accel::native_packet_width() >= 16 ? 16 : 8);
  const LightSampler none("none", UniformLightSampler(scene_.lights.size()));
  RenderContext ctx{scene_, *accel_, camera, none, is};
  const double est_fraction =
      s.estimate_fraction > 0 ? s.estimate_fraction : std::min(1.0, double(s.estimate_paths) / (double(w) * double(h)));
  plan.estimating = s.vpl_pdf == VplPdf::Importance && est_fraction > 0;
  // The estimate's light choice: importance-sampled from the previous PDF, mixed with the light BVH
  // (weight estimate_floor), which gives every light that can reach the point a minimum probability
  // so that none stays unseen forever (sec. 5.3), and the lights near it a real one
  std::vector<float> est_w(scene_.lights.size(), 0.0f);
  if (plan.estimating) {
    const auto P = pdf_.p();
    for (size_t i = 0; i < est_w.size(); ++i) est_w[i] = enabled_[i] ? float(P[i]) : 0.0f;
  }
  const LightSampler mixture("estimation", MixtureLightSampler(est_w, *light_bvh_, float(s.estimate_floor)));
  // With the light cache: from the second frame on, the cells learnt so far choose (their floor mixes
  // the same PDF and the BVH); the grid is fixed at the first frame, relative to what it sees
  plan.use_cache = plan.estimating && s.estimate_cache;
  if (plan.use_cache && !(cache_grid_.size > 0)) {
    RenderContext probe{scene_, *accel_, camera, mixture, is};
    const float d = median_first_hit_distance(probe);
    cache_grid_.size = o.cache.cell_size > 0 ? o.cache.cell_size : (d > 0 ? o.cache.cell_factor * d : 0.0f);
  }
  const LightSampler& est_sampler = plan.use_cache && cache_sampler_ ? *cache_sampler_ : mixture;
  IntegratorSettings es = is;
  es.seed = hash_values(o.seed, 0xe57ull, frame_);
  RenderContext est_ctx{scene_, *accel_, camera, est_sampler, es};
  IgiShadeSettings ss;
  ss.interleave = s.interleave;
  ss.clamp_distance = s.clamp_distance;
  ss.max_depth = o.max_depth;
  ss.sample_index = plan.refinement;
  if (s.reuse) {
    // The history covers every interleave set and N^2 positions inside the pixel: rotate the sets and
    // jitter the camera frame by frame, the position with the set (so that at a still view a frame
    // repeats the one N^2 frames before it); refinement frames jitter by their own index
    ss.set_offset = int(frame_ % uint64_t(s.interleave * s.interleave));
    if (plan.refinement == 0) ss.sample_index = uint32_t(ss.set_offset) + 1;
  }
  ss.estimate_fraction = plan.estimating ? est_fraction : 0.0;
  ss.estimate_seed = es.seed;
  if (gbuffer_.width != w || gbuffer_.height != h) gbuffer_.resize(w, h);
  const std::vector<TileRect> tiles = make_tiles(w, h, o.tile_size);
  std::vector<TileCredit> credits(tiles.size());
  if (plan.use_cache)
    for (TileCredit& c : credits) c.grid = cache_grid_;
  struct Local {
    RayCounters rays = RayCounters(0), est_rays = RayCounters(0);
    double est_seconds = 0;
  };
  tbb::enumerable_thread_specific<Local> locals;
  // The tiles on the farm. In one process the tiles write the G-buffer and credits in place, and step 4
  // filters the whole frame. Distributed (render/tile_farm.h), a worker shades its tile and the apron
  // the filter reads around it (without estimation paths: the neighbour traces those), filters the tile
  // and sends back its final pixels (8 bytes each), credits and counters; the frame equals one process's,
  // which shades each pixel the same way and rounds its frame to the same pixels. With temporal reuse,
  // whose reprojection reads the whole G-buffer, the workers send their G-buffer pixels instead and the
  // server filters. Every rank places the same VPLs and keeps the same frame state (the merged estimate
  // is broadcast in step 5).
  TileFarm& farm = farm_or_local(o.farm, local_farm_);
  const bool ship = farm.distributed();
  plan.filtered_in_tiles = ship && !s.reuse;
  const FilterSettings fs = filter_settings();
  if (image_.width != w || image_.height != h) image_ = Image(w, h);
  const RenderContext* est = plan.estimating ? &est_ctx : nullptr;
  Local server_local;
  farm.run(
      tiles.size(), [](size_t) { return Bytes{}; },
      [&](size_t i, std::span<const std::byte>) {
        enable_flush_to_zero();
        if (!ship) {
          Local& l = locals.local();
          igi_shade_tile(ctx, vpls_, ss, tiles[i], gbuffer_, est, &credits[i], l.rays, l.est_rays, l.est_seconds);
          credits[i].finish();
          return Bytes{};
        }
        return shade_tile_message(ctx, vpls_, ss, tiles[i], est, plan.use_cache ? cache_grid_ : CellGrid{},
                                  plan.filtered_in_tiles ? &fs : nullptr, gbuffer_, image_);
      },
      [&](size_t i, std::span<const std::byte> b) {
        if (!ship) return;
        WireReader r(b);
        if (plan.filtered_in_tiles) read_pixel_tile(r, image_, tiles[i]);
        else read_gbuffer_tile(r, gbuffer_, tiles[i]);
        credits[i] = read_tile_credit(r);
        server_local.rays.merge(unflatten(r.get_vector<uint64_t>()));
        server_local.est_rays.merge(unflatten(r.get_vector<uint64_t>()));
        server_local.est_seconds += r.get<double>();
      },
      [] { return false; });
  if (plan.filtered_in_tiles)
    for (const TileRect& tile : tiles) {
      const TileRect a = filter_apron(tile, fs.n, w, h);
      stats_.apron_pixels += size_t(a.width()) * size_t(a.height()) - size_t(tile.width()) * size_t(tile.height());
    }
  // The workers' estimation time, spread as if over the server's threads (for the stats)
  if (ship) locals.local() = server_local;
  const double shade_ms = ms_since(t);
  stats_.ms_tiles = shade_ms;
  double est_thread_seconds = 0;
  size_t threads = 0;
  locals.combine_each([&](const Local& l) {
    stats_.rays.merge(l.rays);
    stats_.estimate_rays.merge(l.est_rays);
    est_thread_seconds += l.est_seconds;
    ++threads;
  });
  // Estimation runs inside the tiles; its wall share is its thread time over the threads that worked.
  stats_.ms_estimate = threads > 0 ? std::min(shade_ms, 1000 * est_thread_seconds / double(threads)) : 0.0;
  stats_.ms_shading = shade_ms - stats_.ms_estimate;
  return credits;
}

FilterSettings FrameRenderer::filter_settings() const {
  FilterSettings fs;
  fs.n = options_.igi.filter ? options_.igi.interleave : 1;
  return fs;
}

// 4. The discontinuity filter (unless the tiles filtered themselves), the frame rounded to the pixels a
// distributed frame sends (render/wire.h), and the temporal reuse (on the server, which has the whole
// G-buffer)
void FrameRenderer::filter_frame(const Camera& camera, const CameraDesc& pose, const FramePlan& plan) {
  const auto t = Clock::now();
  const IgiSettings& s = options_.igi;
  const int w = options_.width, h = options_.height;
  const FilterSettings fs = filter_settings();
  const size_t npix = size_t(w) * size_t(h);
  if (s.reuse) {
    extras_.mean.resize(npix);
    extras_.lo.resize(npix);
    extras_.hi.resize(npix);
  }
  if (farm_or_local(options_.farm, local_farm_).server() && !plan.filtered_in_tiles) {
    tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& r) {
      enable_flush_to_zero();
      discontinuity_filter(gbuffer_, fs, r.begin(), r.end(), image_, s.reuse ? &extras_ : nullptr);
      for (int y = r.begin(); y < r.end(); ++y)
        for (int x = 0; x < w; ++x) image_.at(x, y) = round_pixel(image_.at(x, y));
    });
    if (s.reuse) reuse_history(camera, pose, plan.still, plan.same_view);
  }
  if (!s.reuse) history_.clear();
  stats_.ms_filter = ms_since(t);
}

// 5. Merge the per-tile estimates in tile order, smooth into the PDF for the next frame
void FrameRenderer::fold_estimate(const FramePlan& plan, const std::vector<TileCredit>& credits) {
  const auto t = Clock::now();
  const IgiSettings& s = options_.igi;
  estimate_ = FrameEstimate(scene_.lights.size());
  for (const TileCredit& c : credits) estimate_.merge(c);
  const bool with_cells = plan.use_cache && cache_grid_.size > 0;
  CellCredit frame_cells;
  if (with_cells) {
    // The cells: this frame's tiles merged (fixed point: any order gives the same sums)
    for (const TileCredit& c : credits) frame_cells.merge(c.cells);
    frame_cells.finish();
  }
  TileFarm& farm = farm_or_local(options_.farm, local_farm_);
  if (farm.distributed()) {
    // The server's merged estimate (and cells) to every rank: the next frame's PDF and cache everywhere
    WireWriter out;
    if (farm.server()) {
      write_frame_estimate(out, estimate_);
      write_cells(out, frame_cells);
    }
    Bytes b = out.take();
    farm.broadcast(b);
    WireReader r(b);
    estimate_ = read_frame_estimate(r, scene_.lights.size());
    frame_cells = read_cells(r);
    frame_cells.finish();
  }
  // Temporal smoothing (sec. 5.3): at a still view the frames' estimates average (the PDF settles); while
  // it moves, alpha smooths and the fast attack lifts lights the fresh estimate shows clearly above
  // their smoothed share
  double alpha = s.alpha;
  PdfAttack attack;
  const bool settle = s.still_average && still_frames_ > 0;
  if (settle) alpha = 1.0 / (1.0 / s.alpha + double(still_frames_));
  if (plan.estimating) stats_.pdf_change = pdf_.update(estimate_, alpha, s.fast_attack && !settle ? &attack : nullptr);
  // While the view moves, a light enters the whole-path set on its fresh share too (with as many hits as
  // the attack asks for): the next frame gives it a path even when its smoothed share lags below
  fresh_.clear();
  if (plan.estimating && s.fast_attack && !settle && estimate_.total() > 0) {
    fresh_.assign(scene_.lights.size(), 0.0);
    const double inv = 1.0 / double(estimate_.total());
    for (size_t i = 0; i < fresh_.size(); ++i)
      if (estimate_.hits[i] >= attack.min_hits) fresh_[i] = double(estimate_.sum[i]) * inv;
  }
  stats_.lights_lifted = plan.estimating ? pdf_.lifted() : 0;
  stats_.ms_cache = 0;
  if (with_cells) rebuild_estimate_cache(frame_cells, alpha);
  stats_.ms_estimate += ms_since(t);
}

// The estimate's light cache for the next frame: this frame's cells smoothed into the cells' means
// with the PDF's alpha, and the sampler built from them
void FrameRenderer::rebuild_estimate_cache(const CellCredit& frame_cells, double alpha) {
  const auto t_cache = Clock::now();
  const RenderOptions& o = options_;
  const IgiSettings& s = o.igi;
  cache_cells_.blend(LearntCells::from_credits(frame_cells), alpha, 64);
  std::vector<float> g(scene_.lights.size(), 0.0f);
  const std::vector<float> base = base_weights();
  double base_total = 0;
  for (float b : base) base_total += double(b);
  const auto P = pdf_.p();
  for (size_t i = 0; i < g.size(); ++i)
    if (enabled_[i])
      g[i] = float((1 - s.estimate_floor) * P[i] + s.estimate_floor * (base_total > 0 ? double(base[i]) / base_total : 0.0));
  LightCacheSettings cs = o.cache;
  cs.floor_global = 0.5f;  // half the floor from the PDF: the lights the view needs (the other half, the cell's cut,
                           // finds those a cell has not seen yet: a light switched on, a door)
  cs.dilate = false;    // only the estimation paths use it, and they are where the cells are
  cs.cut_floor = false;  // rebuilt every frame: the floor's tree part from the whole tree, no per-cell cuts
  cs.floor = std::max(cs.floor, float(s.estimate_floor));
  cache_sampler_.emplace(name(LightSamplerKind::Cache), LightCacheSampler(scene_, cache_grid_, cache_cells_, g, light_bvh_, cs));
  stats_.ms_cache = ms_since(t_cache);
}

// Refinement average (with the temporal reuse, the history averages instead)
void FrameRenderer::average_refinement(const FramePlan& plan) {
  frame_image_ = image_;
  if (plan.same_view && options_.igi.reuse) {
    ++accum_count_;  // the refinement index of the next fresh VPL set; the history holds the average
  } else if (plan.same_view) {
    for (size_t i = 0; i < accum_.pixels.size(); ++i) accum_.pixels[i] += image_.pixels[i];
    ++accum_count_;
    const float inv = 1.0f / float(accum_count_);
    for (size_t i = 0; i < image_.pixels.size(); ++i) image_.pixels[i] = accum_.pixels[i] * inv;
  } else {
    accum_ = image_;
    accum_count_ = 1;
  }
  stats_.accumulated = accum_count_;
}

void FrameRenderer::reuse_history(const Camera& camera, const CameraDesc& pose, bool still, bool refining) {
  const IgiSettings& s = options_.igi;
  const int w = options_.width, h = options_.height;
  const size_t npix = size_t(w) * size_t(h);
  // The history is of another size, of before a scene edit or a settings change, or not there yet:
  // none (a light switched off is then gone in the next frame)
  const bool usable = history_.size() == npix && history_version_ == scene_version_ && history_w_ == w && history_h_ == h;
  std::vector<Vec3f> next(npix, Vec3f(0.0f));
  std::vector<uint8_t> next_n(npix, 0);
  // At a still view every pixel's history is its own earlier samples (other sets, other positions in
  // the pixel, other VPL sets when refining), each an estimate of the same image: it accumulates as it
  // is, without bound, like refinement (it converges to the refined image; with 8 frames at most, the
  // rotating sets kept the corridor flickering at 5.9%). Without refinement it settles: the last N^2
  // frames are kept, one per interleave set (each set has its own position in the pixel), and once all
  // are there the image is their average, the image of the current VPLs without interleaving. A frame
  // then repeats the one it replaces unless the VPLs changed, so the image stands still, and when the
  // estimate moves a count or a weight the new VPLs fade in over N^2 frames (accumulating on instead,
  // the frames kept converging: 1-3.5% on the flicker measure). While the view moves the history is the
  // radiance the previous frame saw where this frame's point projects to, kept where depth, normal and
  // material agree, at most reuse_frames frames of it, and clamped to what this frame's window of
  // interleave sets says (TAA's neighbourhood clamp: VPLs that changed, lights that moved their share)
  const size_t sets = size_t(s.interleave * s.interleave), phase = size_t(frame_ % sets);
  const bool still_view = usable && still && !refining;
  ring_filled_ = still_view ? ring_filled_ + 1 : 0;
  if (still_view && ring_.size() != sets * npix) ring_.assign(sets * npix, Vec3f(0.0f));
  const bool ring_full = still_view && ring_filled_ >= sets;
  const float inv_sets = 1.0f / float(sets);
  const int cap = still || refining ? 255 : s.reuse_frames;
  const Camera prev(history_pose_, w, h);
  std::atomic<size_t> reused{0}, same_pixels{0};
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& r) {
    enable_flush_to_zero();
    size_t mine = 0, same = 0;
    for (int y = r.begin(); y < r.end(); ++y)
      for (int x = 0; x < w; ++x) {
        const size_t i = gbuffer_.index(x, y);
        Vec3f L = image_.at(x, y);  // this frame, filtered
        int n = 0;
        if (still_view) {
          Vec3f& slot = ring_[phase * npix + i];
          same += slot == L ? 1 : 0;
          slot = L;
        }
        if (ring_full) {
          Vec3f sum(0.0f);
          for (size_t k = 0; k < sets; ++k) sum += ring_[k * npix + i];
          L = sum * inv_sets;
          n = std::min<int>(history_n_[i], cap - 1);
        } else if (usable && still) {
          n = std::min<int>(history_n_[i], cap - 1);
          L = (L + float(n) * history_[i]) / float(n + 1);
        } else if (usable && gbuffer_.material[i] != kInvalidId) {
          // Through the G-buffer: the point the previous frame saw where this one lands (not through mirrors)
          const Vec3f p = gbuffer_.position[i];
          const float direct = length(p - camera.position());
          float px = 0, py = 0;
          if (std::abs(direct - gbuffer_.depth[i]) <= 1e-3f * direct && prev.project(p, px, py)) {
            const size_t j = size_t(int(py)) * size_t(w) + size_t(int(px));
            const float prev_direct = length(p - prev.position());
            if (history_material_[j] == gbuffer_.material[i] && dot(history_normal_[j], gbuffer_.normal[i]) >= 0.9f &&
                std::abs(history_depth_[j] - prev_direct) <= 0.05f * std::max(prev_direct, history_depth_[j])) {
              const Vec3f lo = gbuffer_.emission[i] + gbuffer_.albedo[i] * extras_.lo[i];
              const Vec3f hi = gbuffer_.emission[i] + gbuffer_.albedo[i] * extras_.hi[i];
              const Vec3f past = vmin(vmax(history_[j], lo), hi);
              n = std::min<int>(history_n_[j], cap - 1);
              L = (L + float(n) * past) / float(n + 1);
            }
          }
        }
        mine += n > 0 ? 1 : 0;
        next[i] = L;
        next_n[i] = uint8_t(n + 1);
        image_.at(x, y) = L;
      }
    reused += mine;
    same_pixels += same;
  });
  stats_.history_pixels = reused;
  stats_.history_held = ring_filled_ > sets && same_pixels == npix;
  history_ = std::move(next);
  history_n_ = std::move(next_n);
  history_depth_ = gbuffer_.depth;
  history_normal_ = gbuffer_.normal;
  history_material_ = gbuffer_.material;
  history_pose_ = pose;
  history_version_ = scene_version_;
  history_w_ = w;
  history_h_ = h;
}

RenderResult render_igi(Scene& scene, const RenderOptions& options, const std::function<void(FrameRenderer&)>& prepare) {
  RenderResult result;
  const CameraDesc& pose = options.camera.empty() ? scene.cameras.at(0) : scene.cameras[scene.find_camera(options.camera)];
  result.camera = pose.name;
  result.integrator = name(IntegratorKind::Igi);
  result.light_sampler = std::string("vpl-") + name(options.igi.vpl_pdf);
  std::optional<tbb::global_control> limit;
  if (options.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, size_t(options.threads));
  // The stable frame starts the refinement: the frames after it average fresh VPL sets (with --spp 1
  // there are none, and the frame is walk's at that pose)
  RenderOptions o = options;
  o.igi.refine = options.igi.refine || options.spp != 1;
  FrameRenderer fr(scene, o);
  if (prepare) prepare(fr);
  result.accel_seconds = fr.accel_seconds();
  const auto t0 = Clock::now();
  result.counters = RayCounters(scene.lights.size());
  result.estimate_counters = RayCounters(0);
  auto account = [&] {
    result.counters.merge(fr.stats().rays);
    result.estimate_counters.merge(fr.stats().estimate_rays);
    result.estimate_seconds += fr.stats().ms_estimate / 1000;
    result.active_lights = fr.stats().active_lights;
  };
  // Distributed: rank 0 decides whether to go on (its Ctrl-C, its clock) and every rank follows
  ThreadFarm local;
  TileFarm& farm = farm_or_local(options.farm, local);
  auto agreed = [&](bool go) {
    farm.broadcast_value(go);
    return go;
  };
  auto cancelled_here = [&] { return options.cancel && options.cancel->load(std::memory_order_relaxed); };
  auto cancelled = [&] { return !agreed(!cancelled_here()); };
  const Image* img = &render_stable_frame(fr, pose, [&] { return !cancelled(); }, account);
  // Refinement frames after the stable one
  const uint32_t frames = options.spp > 0 ? uint32_t(options.spp) : 0xffffffffu;  // 0: until --time
  auto out_of_time = [&] { return options.time_seconds > 0 && std::chrono::duration<double>(Clock::now() - t0).count() >= options.time_seconds; };
  for (uint32_t i = 0; i < frames; ++i) {
    if (i > 0) {
      if (cancelled()) break;
      img = &fr.render_frame(pose);
      account();
    }
    result.spp_completed = fr.stats().accumulated;
    ++result.passes;
    if (!agreed(!out_of_time())) break;
  }
  result.render_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  result.interrupted = cancelled_here();
  result.film = Film(img->width, img->height);
  for (int y = 0; y < img->height; ++y)
    for (int x = 0; x < img->width; ++x) result.film.add_sample(x, y, img->at(x, y));
  return result;
}

}  // namespace candela
