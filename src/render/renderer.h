// The render driver: tiles, progressive passes, time limits, cancellation, progress, and the stats.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "film/film.h"
#include "integrators/guide/guide.h"
#include "integrators/integrator.h"
#include "lights/importance.h"
#include "render/igi_settings.h"
#include "render/tile_farm.h"
#include "scene/scene.h"

namespace candela {

struct RenderOptions {
  int width = 640, height = 480;
  int spp = 16;               // samples per pixel to take (0: no limit, --time decides)
  double time_seconds = 0;    // wall-time limit for the passes (0: none); whichever limit comes first
  int tile_size = 32;         // pixels; a multiple of 4 (camera packets are 4x4 blocks of the image)
  int threads = 0;            // 0: all hardware threads
  uint64_t seed = 0;
  int max_depth = 5;          // pbrt-v4's maxdepth
  IntegratorKind integrator = IntegratorKind::Path;
  LightSamplerKind light_sampler = LightSamplerKind::Power;
  std::string camera;         // camera name; empty: the scene's first camera
  int packet_width = 0;       // 8 or 16; 0: the widest Embree runs natively (16 falls back to 8)
  // View-importance light selection (importance, importance-bvh): PDF mode and estimation rate.
  ImportanceOptions importance;
  IgiSettings igi;
  LightCacheSettings cache;    // the cache light sampler's grid and mixture
  GuideSettings guide;         // the path tracer's guiding of its bounces (integrators/guide/guide.h)
  std::string importance_in;   // load the estimate from this file instead of running the estimation pass
  std::string importance_out;  // save the estimate to this file
  bool progress = false;      // draw a progress bar with ETA on stderr
  const std::atomic<bool>* cancel = nullptr;  // set asynchronously (Ctrl-C): finish running tiles, stop
  // Called after every pass (on the calling thread) with the image so far (film plus splats), the
  // samples every pixel has, and the seconds since rendering began, the estimation pass included but
  // not the BVH build; the time spent inside the callback is not counted. For error-over-time curves
  // and checkpoints.
  std::function<void(const Image& image, uint32_t spp, double seconds)> on_pass;
  // Distribution (render/tile_farm.h; dist/ runs it on Open MPI): with a farm of several processes,
  // the estimation pass and every pass's tiles run on the workers, and the server (rank 0) keeps the
  // film. The image is bit-identical to a single-process render with the same options.
  TileFarm* farm = nullptr;
  // Checkpoints: after a whole pass, at most every checkpoint_seconds, the film (and BDPT's splats,
  // the counters, the passes) go atomically to `checkpoint` (on the server). `resume` continues
  // from such a file: the same samples as an uninterrupted render, so the same image. checkpoint_key
  // names what the image depends on (the caller's scene and options); a file with another key is
  // refused.
  std::string checkpoint;
  double checkpoint_seconds = 60;
  std::string resume;
  std::string checkpoint_key;
};

struct RenderResult {
  Film film{0, 0};
  Image splats;                  // light splatted onto the image (BDPT), empty for other integrators
  // The rendered image: the film's per-pixel means plus the splats.
  Image image() const;
  RayCounters counters;
  uint32_t passes = 0;
  uint32_t spp_completed = 0;    // samples every pixel has (pixels of an interrupted pass may have more)
  double load_seconds = 0;       // reading the scene: set by the caller that loaded it (0: not measured)
  double accel_seconds = 0;      // BVH build
  double render_seconds = 0;     // light-sampler preparation (the estimation pass) plus the passes
  double cpu_seconds = 0;        // CPU time of this process over the same span (all threads, user + system)
  double estimate_seconds = 0;   // the view-importance estimation pass alone (0 when not used)
  RayCounters estimate_counters; // rays of the estimation pass (not in `counters`)
  double cache_build_seconds = 0;  // cache: building the cells from the learnt credits (after the pass)
  LightCacheStats cache;           // cache: cells, entries, memory
  double guide_build_seconds = 0;  // guide: building the cells' distributions after the training passes
  GuideStats guide;                // guide: cells, trees, memory, training samples
  size_t active_lights = 0;      // lights the light sampler can choose
  double cut_share = 0;          // threshold mode: estimated share of the image carried by lights cut
  bool interrupted = false;      // stopped by cancel
  uint32_t resumed_spp = 0;      // samples per pixel the --resume checkpoint already had
  uint64_t camera_rays_this_run = 0;  // camera rays traced by this run alone (`counters` adds the checkpoint's)
  int processes = 1;             // processes that rendered (the farm's size)
  FarmStats farm;                // distributed: what the farm sent and how busy the server was (this render's share)
  std::string camera;
  // What ran, as the stats and the summary print it: the kinds' names, or for IGI "igi" and "vpl-" and
  // the VPL PDF's name
  std::string light_sampler, integrator;
};

// Checks the options and throws UserError naming the bad one.
void validate_options(const RenderOptions& options);

// Renders `scene` with `options`. Deterministic: the same seed gives a bit-identical film for any
// thread count and tile size (for a fixed sample count).
RenderResult render(const Scene& scene, const RenderOptions& options);

// Stats file (--stats): samples, wall time, rays by kind, rays/s, per-light selection counts, dropped
// non-finite samples. Written atomically.
void write_stats_json(const std::string& path, const Scene& scene, const RenderOptions& options,
                      const RenderResult& result);

}  // namespace candela
