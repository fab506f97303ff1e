#include "integrators/estimate/estimate.h"

#include <tbb/parallel_for.h>

#include <cmath>

#include "core/fpmode.h"
#include "core/sampling.h"
#include "integrators/path/path.h"

namespace candela {

LightSampler estimation_light_sampler(const Scene& scene, LightSamplerKind for_sampler) {
  // Measured (docs/BENCHMARKS.md): importance-bvh against bvh on soda 1.09 -> 1.32, oacmpdm2 1.11 ->
  // 1.50, ellipse 1.08 -> 1.12; ties elsewhere.
  if (for_sampler == LightSamplerKind::ImportanceBvh || for_sampler == LightSamplerKind::Cache)
    return create_light_sampler(LightSamplerKind::Bvh, scene);
  // Half power, half uniform (Wald et al. 2003, sec. 4)
  return LightSampler("estimation", TableLightSampler(base_light_weights(scene_light_powers(scene))));
}

namespace {

template <typename Sink>
void estimate_tile_into(const RenderContext& ctx, const TileRect& tile, double paths_per_pixel, LightImportance& est,
                        Sink* sink, RayCounters& counters) {
  const PathIntegrator path(ctx);
  const uint32_t n = paths_per_pixel >= 1 ? uint32_t(std::lround(paths_per_pixel)) : 1;
  const bool subset = paths_per_pixel < 1;
  for (uint32_t s = 0; s < n; ++s) {
    for_each_camera_ray(ctx, tile, s, [&](const CameraSample& cs) {
      ++counters.camera_rays;
      // A fixed subset of pixels at rates below one path per pixel.
      if (subset && double(hash_values(ctx.settings.seed, cs.x, cs.y, 0x5e7) >> 11) * 0x1p-53 >= paths_per_pixel) return;
      ++counters.samples;
      ++est.paths;
      Sampler sampler(ctx.settings.seed, uint32_t(cs.x), uint32_t(cs.y), s, 1);
      path.li(cs.ray, cs.hit, sampler, counters, sink);
    });
  }
}

}  // namespace

void estimate_tile(const RenderContext& ctx, const TileRect& tile, double paths_per_pixel, LightImportance& est,
                   RayCounters& counters) {
  estimate_tile_into(ctx, tile, paths_per_pixel, est, &est, counters);
}

EstimatePart estimate_part(const RenderContext& ctx, const EstimatePlan& plan, size_t tile) {
  enable_flush_to_zero();
  EstimatePart part;
  part.importance = LightImportance(ctx.scene.lights.size());
  if (plan.cells) {
    CacheLearningSink sink{&part.importance, &part.cells, plan.grid};
    estimate_tile_into(ctx, plan.tiles[tile], plan.paths_per_pixel, part.importance, &sink, part.counters);
  } else {
    estimate_tile(ctx, plan.tiles[tile], plan.paths_per_pixel, part.importance, part.counters);
  }
  return part;
}

void merge_part(const EstimatePart& part, LightImportance& total, CellCredit* cells, RayCounters& counters) {
  total.merge(part.importance);
  if (cells) cells->merge(part.cells);
  counters.merge(part.counters);
}

namespace {

// The whole image: chunks of tiles run in parallel; each chunk's per-tile parts are then added in tile
// order. Memory stays at a few dense estimates even for tens of thousands of lights. With plan.cells,
// every shadow ray is also credited to its cell (the light cache's sink).
LightImportance estimate_image(const RenderContext& ctx, const EstimatePlan& plan, CellCredit* cells, RayCounters& counters) {
  LightImportance total(ctx.scene.lights.size());
  const size_t chunk = 8;
  std::vector<EstimatePart> parts(chunk);
  for (size_t first = 0; first < plan.tiles.size(); first += chunk) {
    const size_t count = std::min(chunk, plan.tiles.size() - first);
    tbb::parallel_for(size_t(0), count, [&](size_t k) { parts[k] = estimate_part(ctx, plan, first + k); });
    for (size_t k = 0; k < count; ++k) merge_part(parts[k], total, cells, counters);
  }
  return total;
}

}  // namespace

EstimatePlan plan_estimate(const RenderContext& ctx, const EstimateSettings& settings, const LightCacheSettings* cache) {
  EstimatePlan plan;
  plan.tiles = make_tiles(ctx.camera.width(), ctx.camera.height(), settings.tile_size);
  plan.paths_per_pixel = settings.paths_per_pixel;
  // With one light every distribution is the same: no cells (the cache's sampler is the BVH, trivially)
  if (cache && ctx.scene.lights.size() > 1) {
    plan.cells = true;
    plan.grid.size = cache->cell_size > 0 ? cache->cell_size : cache->cell_factor * median_first_hit_distance(ctx);
    if (!(plan.grid.size > 0)) plan.grid.size = 1;  // nothing in view: any size, the cells stay empty
    // The cells learn per region of the scene, not per pixel: small images get more paths per pixel
    const double pixels = double(ctx.camera.width()) * double(ctx.camera.height());
    plan.paths_per_pixel = std::max(settings.paths_per_pixel, std::ceil(double(cache->min_paths) / pixels));
  }
  return plan;
}

LightImportance estimate_light_importance(const RenderContext& ctx, const EstimateSettings& settings,
                                          RayCounters& counters) {
  return estimate_image(ctx, plan_estimate(ctx, settings, nullptr), nullptr, counters);
}

float median_first_hit_distance(const RenderContext& ctx) {
  const Camera& cam = ctx.camera;
  std::vector<float> d;
  for (int j = 0; j < 24; ++j)
    for (int i = 0; i < 32; ++i) {
      const float x = (float(i) + 0.5f) / 32.0f * float(cam.width()), y = (float(j) + 0.5f) / 24.0f * float(cam.height());
      Ray r = cam.generate_ray(x, y);
      Hit h = ctx.accel.intersect(r);
      if (h.valid() && std::isfinite(h.t)) d.push_back(h.t * length(r.d));
    }
  if (d.empty()) return 0;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

CacheLearning learn_light_cache(const RenderContext& ctx, const EstimateSettings& settings,
                                const LightCacheSettings& cache, RayCounters& counters) {
  const EstimatePlan plan = plan_estimate(ctx, settings, &cache);
  CacheLearning out;
  out.grid = plan.grid;
  out.global = estimate_image(ctx, plan, plan.cells ? &out.cells : nullptr, counters);
  out.cells.finish();
  return out;
}

}  // namespace candela
