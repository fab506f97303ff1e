// The interactive frame loop: Instant Global Illumination with the view-importance estimate folded in
// frame by frame (Wald, Benthin & Slusallek 2003, sec. 5), on a renderer that persists across frames.
//
// One frame, in order:
//   1. the VPL distribution from the light PDF the previous frames left (one frame of latency);
//   2. the VPLs: counts per light (or cluster) by error diffusion, paths from per-light seeds;
//   3. the tiles, in parallel: camera packets, shading from the VPLs of each pixel's interleave set
//      (shadow packets), and for a share of pixels an estimation path from the same primary hit,
//      credited into a per-tile sparse, fixed-point estimate;
//   4. the discontinuity filter (distributed: in the tiles, each shading the apron its filter reads),
//      and the frame rounded to the 8-byte pixels a distributed frame sends;
//   5. the per-tile estimates merged in tile order and folded into the PDF with temporal smoothing,
//      for the next frame.
// A frame is a pure function of (scene, pose, frame state, settings, seed): it does not depend on the
// thread count or the tile size. The scene may be edited between frames (lights on and off, material
// colours): nothing is rebuilt, and the next frame shows the change.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "accel/accel.h"
#include "camera/camera.h"
#include "core/error.h"
#include "film/image.h"
#include "integrators/igi/igi.h"
#include "integrators/igi/vpl.h"
#include "lights/frame_estimate.h"
#include "lights/lightbvh.h"
#include "render/local_farm.h"
#include "render/renderer.h"
#include "scene/scene.h"

namespace candela {

// What one frame did and cost (the walk command's CSV).
struct FrameStats {
  uint64_t frame = 0;
  double ms_total = 0, ms_estimate = 0, ms_vpls = 0, ms_shading = 0, ms_filter = 0;
  double ms_tiles = 0;        // the tiles' wall time: shading, estimation paths and (distributed) the filter
  double ms_cache = 0;        // the estimate's light cache: merging, smoothing and rebuilding the cells (in ms_estimate)
  size_t vpls = 0;            // VPLs in all sets
  size_t vpls_direct = 0;     // the direct budget's light VPLs (IgiSettings::vpl_direct; in `vpls`)
  size_t vpl_candidates = 0;  // with vpl_accept: the paths' VPLs traced before the view kept `vpls -
                              // vpls_direct` of them
  size_t vpl_paths = 0;       // light paths traced
  size_t active_lights = 0;   // lights with at least one path or light VPL this frame
  double pdf_change = 0;      // total-variation distance between the PDF before and after this frame's update
  double vpls_kept = 0;       // share of this frame's paths identical to the previous frame's (same light, same seed)
  size_t lights_lifted = 0;   // lights the fast attack lifted to their fresh share in this frame's PDF update
  size_t history_pixels = 0;  // temporal reuse: pixels that blended in their reprojected history
  bool history_held = false;  // temporal reuse: a settled still view, every pixel as in the frame before
  size_t apron_pixels = 0;    // distributed: pixels shaded twice, as the apron a tile's own filter reads (their
                              // camera and shadow rays are in `rays`: a frame's camera rays are W x H + this)
  uint32_t accumulated = 1;   // frames in the refinement average shown (1: no refinement)
  RayCounters rays = RayCounters(0);  // camera, mirror, shadow rays of the frame; VPL path rays in bounce_rays
  RayCounters estimate_rays = RayCounters(0);  // the estimation paths' rays
};

class FrameRenderer {
 public:
  // Builds the ray-tracing structure once. `scene` must outlive the renderer; edits go through the
  // methods below. Options: resolution, tile size, seed, max depth, packet width and options.igi.
  FrameRenderer(Scene& scene, const RenderOptions& options);
  ~FrameRenderer();

  // Renders the next frame at `pose` and returns it (valid until the next call). With refinement on,
  // frames at an unchanged pose, scene and settings average fresh VPL sets; any change restarts from
  // the stable frame.
  const Image& render_frame(const CameraDesc& pose);
  const FrameStats& stats() const { return stats_; }

  // Forgets the frame state (PDF, VPL counts, refinement; the frame index restarts at 0), keeping the
  // acceleration structure, the settings and the scene edits: the next frames are those of a new
  // renderer on the edited scene.
  void reset();

  // Edits, taking effect in the next frame.
  void set_light_enabled(uint32_t light, bool on);
  bool light_enabled(uint32_t light) const { return enabled_[light] != 0; }
  void set_material_color(uint32_t material, const Vec3f& color);
  // The sun and the sky moved to clock time `hours` (scene/daylight.h's set_time_of_day; a sun switched
  // off stays off); throws UserError (naming the scene) when its sun is not placed by date and time.
  void set_time_of_day(double hours);
  // New settings (the viewer's switches); a new resolution restarts nothing but the refinement.
  void set_options(const RenderOptions& options);
  const RenderOptions& options() const { return options_; }

  // Frame state, for tests and measurements.
  uint64_t frame_index() const { return frame_; }
  std::span<const double> light_pdf() const { return pdf_.p(); }
  // The distribution the next frame's VPLs are placed with (per light, sums to one), before the shares
  // held from the last frame (IgiSettings::vpl_hold) replace those that moved less than the hold.
  std::vector<double> vpl_distribution() const;
  // And of the direct budget's light VPLs (empty when it is off: IgiSettings::vpl_direct)
  std::vector<double> direct_distribution() const;
  const VplFrame& last_vpls() const { return vpls_; }
  const FrameEstimate& last_estimate() const { return estimate_; }
  const GBuffer& gbuffer() const { return gbuffer_; }
  // The last frame on its own, before the refinement average (equal to render_frame's result when
  // refinement is off or restarted).
  const Image& frame_image() const { return frame_image_; }
  const Accel& accel() const { return *accel_; }
  double accel_seconds() const { return accel_seconds_; }

 private:
  std::vector<float> base_weights() const;    // half power, half uniform over the enabled lights
  std::vector<double> enabled_power() const;  // light_power of the enabled lights, 0 for the others
  // What one VPL distribution left for the next frame's (hysteresis): the lights it tempered (active),
  // those it gave a whole path first (they stay candidates for one), and the shares its counts were
  // dealt from (IgiSettings::vpl_hold). The paths have one, the direct budget's light VPLs another.
  struct VplDeal {
    std::vector<uint8_t> active, whole;
    std::vector<double> held;
  };
  // The next frame's VPL distribution for a budget of `paths`, from the last frame's deal; the active
  // and whole sets it used into `deal_out` (when given)
  std::vector<double> vpl_distribution(double paths, const VplDeal& last, VplDeal* deal_out) const;
  // p held where it stays within vpl_hold of the shares `deal` holds; deal.held follows
  std::vector<double> hold_shares(std::vector<double> p, VplDeal& deal) const;
  // The steps of render_frame, in order (the header's list)
  struct FramePlan;
  FramePlan plan_frame(const CameraDesc& pose);
  void place_vpls(const Camera& camera, const FramePlan& plan);
  std::vector<TileCredit> shade_tiles(const Camera& camera, FramePlan& plan);
  FilterSettings filter_settings() const;
  void filter_frame(const Camera& camera, const CameraDesc& pose, const FramePlan& plan);
  void fold_estimate(const FramePlan& plan, const std::vector<TileCredit>& credits);
  void rebuild_estimate_cache(const CellCredit& frame_cells, double alpha);
  void average_refinement(const FramePlan& plan);

  Scene& scene_;
  RenderOptions options_;
  ThreadFarm local_farm_;  // the tiles' farm without a distributed one
  std::unique_ptr<Accel> accel_;
  double accel_seconds_ = 0;
  std::shared_ptr<const BVHLightSampler> light_bvh_;  // the estimate's local light choice (static, by power)
  LightClusters clusters_;
  size_t clusters_for_ = 0;      // the cluster count clusters_ was built for
  std::vector<Light> original_lights_;
  std::vector<uint8_t> enabled_;
  uint64_t scene_version_ = 0;

  // Frame state
  uint64_t frame_ = 0;
  LightPdf pdf_;
  VplDeal path_deal_, direct_deal_;  // the last frame's VPL distributions: the paths', the direct budget's
  std::vector<double> fresh_;    // while moving: the last frame's own estimate shares (lights with enough hits)
  // Temporal reuse (IgiSettings::reuse): per pixel the radiance shown and how many frames it holds,
  // the G-buffer and pose it was seen with, and the scene version and size it is valid for
  void reuse_history(const Camera& camera, const CameraDesc& pose, bool still, bool refining);
  FilterExtras extras_;
  std::vector<Vec3f> history_;
  std::vector<uint8_t> history_n_;
  std::vector<float> history_depth_;  // the G-buffer channels the history was seen with
  std::vector<Vec3f> history_normal_;
  std::vector<uint32_t> history_material_;
  CameraDesc history_pose_;
  uint64_t history_version_ = 0;
  int history_w_ = 0, history_h_ = 0;
  uint64_t still_frames_ = 0;    // frames in a row at the same pose and scene (the estimate averages)
  VplFrame vpls_;
  // Temporal reuse at a still view (reuse_history): the last N^2 frames, one per interleave set, and how
  // many frames in a row the view has been still
  std::vector<Vec3f> ring_;
  size_t ring_filled_ = 0;
  FrameEstimate estimate_;
  // The estimate's light cache (IgiSettings::estimate_cache): the grid fixed at the first frame, the
  // cells' smoothed means, and the sampler built from them for the next frame
  CellGrid cache_grid_;
  LearntCells cache_cells_;
  std::optional<LightSampler> cache_sampler_;
  std::vector<std::vector<uint32_t>> prev_path_lights_;
  uint32_t prev_refinement_ = 0;
  double accept_threshold_ = 0;  // --vpl-accept: the last frame's phi* (vpl_accept.h), held while it fits
  GBuffer gbuffer_;
  Image image_, accum_, frame_image_;
  uint32_t accum_count_ = 0;
  bool have_last_ = false;
  CameraDesc last_pose_;
  uint64_t last_version_ = 0;
  FrameStats stats_;
};

// The light with its emission set to zero (what FrameRenderer::set_light_enabled(l, false) puts in).
Light switched_off(Light light);

// The stable frame at `pose`, what `render --integrator igi` keeps and the viewer's screenshots save
// (so that `render --view` reproduces a screenshot bit for bit): from a fresh frame state (reset; the
// scene edits stay), options.igi.warmup frames without refinement let the estimate settle, then the
// stable frame is rendered with `fr`'s own options and returned. `next` runs before each warm-up frame
// (false: no more warm-up; the stable frame still comes); `rendered` after every frame. `Frames` is a
// FrameRenderer or the viewer's FrameMirror.
template <typename Frames>
const Image& render_stable_frame(Frames& fr, const CameraDesc& pose, const std::function<bool()>& next = {},
                                 const std::function<void()>& rendered = {}) {
  const RenderOptions given = fr.options();
  // The warm-up does not refine; without refinement the settings stay as they are throughout (a change
  // would drop the temporal reuse's history, which walk keeps)
  const bool refine = given.igi.refine;
  if (refine) {
    RenderOptions warm = given;
    warm.igi.refine = false;
    fr.set_options(warm);
  }
  fr.reset();
  for (int i = 0; i < given.igi.warmup && (!next || next()); ++i) {
    fr.render_frame(pose);
    if (rendered) rendered();
  }
  if (refine) fr.set_options(given);
  const Image& img = fr.render_frame(pose);
  if (rendered) rendered();
  return img;
}

// render --integrator igi: `warmup` frames at the pose (the estimate settles), then `spp` frames
// averaged with refinement (spp = 1: the stable frame after the warm-up, the same frame `walk` shows
// at that pose after as many frames).
// `prepare`, when given, runs on the new renderer before the first frame (scene edits).
RenderResult render_igi(Scene& scene, const RenderOptions& options,
                        const std::function<void(FrameRenderer&)>& prepare = {});

}  // namespace candela
