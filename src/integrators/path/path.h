// Unidirectional path tracer: next-event estimation with multiple importance sampling against BSDF
// sampling (power heuristic), Russian roulette, maximum depth counted as pbrt-v4 counts maxdepth.
#pragma once

#include "integrators/integrator.h"

namespace candela {

class PathIntegrator final : public Integrator {
 public:
  explicit PathIntegrator(const RenderContext& ctx) : ctx_(ctx) {}
  void render_tile(const TileRect& tile, uint32_t sample_begin, uint32_t sample_end, Film& film,
                   RayCounters& counters) const override;

  // Radiance along a camera ray whose first hit is already known. `sampler` is positioned after the
  // camera dimensions. Exposed for tests.
  Vec3f li(const Ray& camera_ray, const Hit& first_hit, Sampler& sampler, RayCounters& counters) const;

 private:
  RenderContext ctx_;
};

}  // namespace candela
