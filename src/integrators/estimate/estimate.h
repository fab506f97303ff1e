// The view-importance estimation pass (Wald, Benthin & Slusallek 2003, sec. 4, step 1): a crude eye
// path tracer at a low sampling rate credits each light with its unbiased contribution to the whole
// image, path throughput included (so indirect light counts), through next-event samples and through
// emitters hit by BSDF-sampled rays.
#pragma once

#include <string>

#include "integrators/integrator.h"
#include "lights/importance.h"
#include "lights/lightcache.h"

namespace candela {

struct EstimateSettings {
  double paths_per_pixel = 1.0;  // >= 1: that many paths per pixel (rounded); < 1: a hashed subset of pixels
  int tile_size = 32;
};

// The distribution the estimation pass selects lights with, for the strategy `for_sampler` the estimate
// will serve. For `importance` (the paper's PDF): half power, half uniform, so every light has a
// non-zero probability and none is missed for being dim. For `importance-bvh`: the plain light BVH, so
// that the estimate tests the visibility of exactly the lights the tree would spend shadow rays on
// (the near ones behind walls) and the visibility weights can take them out; the BVH gives zero only
// to lights that cannot reach the point, so every contribution can still be credited.
LightSampler estimation_light_sampler(const Scene& scene, LightSamplerKind for_sampler);

// Estimation paths of one tile, added to `est`. ctx.light_sampler is the estimation distribution;
// ctx.settings.seed is the estimate's own seed (independent of the render's).
void estimate_tile(const RenderContext& ctx, const TileRect& tile, double paths_per_pixel, LightImportance& est,
                   RayCounters& counters);

// The whole image: tiles in parallel, their estimates added in tile order, so the result is the same
// for any thread count and equals adding per-tile estimates in tile order.
LightImportance estimate_light_importance(const RenderContext& ctx, const EstimateSettings& settings,
                                          RayCounters& counters);

// What the light cache's learning pass gives: the view's global estimate (as above) and the credits
// of every cell the estimation paths reached.
struct CacheLearning {
  LightImportance global;
  CellCredit cells;
  CellGrid grid;
};

// The estimation pass as tile jobs, for a driver that runs them elsewhere (render/: other processes):
// the tiles, the paths per pixel, and for the cache its grid. Each tile's part is computed alone
// (estimate_part); adding the parts in tile order (merge_part) gives exactly what
// estimate_light_importance and learn_light_cache give.
struct EstimatePlan {
  std::vector<TileRect> tiles;
  double paths_per_pixel = 1;
  bool cells = false;  // learn the light cache's cells on `grid`
  CellGrid grid;
};
EstimatePlan plan_estimate(const RenderContext& ctx, const EstimateSettings& settings, const LightCacheSettings* cache);
struct EstimatePart {
  LightImportance importance;
  CellCredit cells;
  RayCounters counters{0};
};
// Tile `tile` of the plan (flush-to-zero set on the calling thread first, so a part does not depend on
// what the thread did before).
EstimatePart estimate_part(const RenderContext& ctx, const EstimatePlan& plan, size_t tile);
void merge_part(const EstimatePart& part, LightImportance& total, CellCredit* cells, RayCounters& counters);

// Median distance from the camera to the first hits of a 32 x 24 grid of rays through pixel centres
// (rays that hit nothing are left out; 0 when none hits).
float median_first_hit_distance(const RenderContext& ctx);

// The estimation pass with the cache's sink: the same paths as estimate_light_importance (ctx's light
// sampler and seed), tiles in parallel, merged in tile order. The grid's cell size is settings.cell_size,
// or cell_factor x the median first-hit distance.
CacheLearning learn_light_cache(const RenderContext& ctx, const EstimateSettings& settings,
                                const LightCacheSettings& cache, RayCounters& counters);

}  // namespace candela
