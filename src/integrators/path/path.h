// Unidirectional path tracer: next-event estimation with multiple importance sampling against BSDF
// sampling (power heuristic), Russian roulette, maximum depth counted as pbrt-v4 counts maxdepth. With a
// guide (RenderContext::guide), bounces at non-specular vertices of guided cells are drawn from the
// guide's and the BSDF's one-sample mixture, whose density then stands in for the BSDF's everywhere.
#pragma once

#include "integrators/integrator.h"
#include "lights/frame_estimate.h"
#include "lights/importance.h"
#include "lights/lightcache.h"

namespace candela {

class PathIntegrator final : public Integrator {
 public:
  explicit PathIntegrator(const RenderContext& ctx) : ctx_(ctx) {}
  void render_tile(const TileRect& tile, uint32_t sample_begin, uint32_t sample_end, Film& film,
                   RayCounters& counters) const override;
  void render_tile_learning(const TileRect& tile, uint32_t sample_begin, uint32_t sample_end, Film& film,
                            RayCounters& counters, const PassLearning& learning) const override;

  // Radiance along a camera ray whose first hit is already known. `sampler` is positioned after the
  // camera dimensions. When `credit` is given, every light's share of the result is credited to it
  // (luminance; next-event samples also with their unoccluded value): the view-importance estimation
  // pass of Wald et al. 2003 is this path tracer with a credit sink.
  Vec3f li(const Ray& camera_ray, const Hit& first_hit, Sampler& sampler, RayCounters& counters,
           LightImportance* credit = nullptr) const;
  // The same path with the frame loop's sparse, fixed-point per-tile credit (lights/frame_estimate.h),
  // which is not credited for emitters the camera sees directly.
  Vec3f li(const Ray& camera_ray, const Hit& first_hit, Sampler& sampler, RayCounters& counters,
           TileCredit* credit) const;
  // The light cache's learning pass: the estimate's credits plus each shadow ray's value at its cell.
  Vec3f li(const Ray& camera_ray, const Hit& first_hit, Sampler& sampler, RayCounters& counters,
           CacheLearningSink* credit) const;
  // What the render's passes learn: each shadow ray's value at its cell (the cache's refinement) and
  // each sampled bounce's incident radiance (the guide's training), as `credit` asks.
  Vec3f li(const Ray& camera_ray, const Hit& first_hit, Sampler& sampler, RayCounters& counters,
           PassLearning* credit) const;

 private:
  template <typename Sink>
  void render_tile_impl(const TileRect& tile, uint32_t sample_begin, uint32_t sample_end, Film& film,
                        RayCounters& counters, Sink* sink) const;
  template <typename Credit>
  Vec3f li_impl(const Ray& camera_ray, const Hit& first_hit, Sampler& sampler, RayCounters& counters,
                Credit* credit) const;

  RenderContext ctx_;
};

}  // namespace candela
