#include "integrators/integrator.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/error.h"
#include "integrators/bdpt/bdpt.h"
#include "integrators/path/path.h"
#include "lights/emission.h"

namespace candela {

void RayCounters::merge(const RayCounters& o) {
  camera_rays += o.camera_rays;
  bounce_rays += o.bounce_rays;
  shadow_rays += o.shadow_rays;
  nee_rays += o.nee_rays;
  nee_rays_unoccluded += o.nee_rays_unoccluded;
  samples += o.samples;
  nonfinite += o.nonfinite;
  if (light_selected.size() < o.light_selected.size()) light_selected.resize(o.light_selected.size(), 0);
  for (size_t i = 0; i < o.light_selected.size(); ++i) light_selected[i] += o.light_selected[i];
}

std::vector<std::string> integrator_names() { return enum_names<IntegratorKind>(); }

IntegratorKind parse_integrator(std::string_view name) {
  if (const std::optional<IntegratorKind> kind = find_enum<IntegratorKind>(name)) return *kind;
  throw_user_error("unknown integrator '{}' (choose one of: {})", name, fmt::join(integrator_names(), ", "));
}

std::unique_ptr<Integrator> create_integrator(IntegratorKind kind, const RenderContext& ctx) {
  switch (kind) {
    case IntegratorKind::Path:
      return std::make_unique<PathIntegrator>(ctx);
    case IntegratorKind::Bdpt:
      return std::make_unique<BDPTIntegrator>(ctx);
    case IntegratorKind::Igi:
      break;
  }
  throw_user_error("integrator 'igi' renders frames through the frame loop (render_igi), not tiles of samples");
}

std::optional<Ray> infinite_emission_ray(const Scene& scene, const Accel& accel, const InfiniteLeSample& s, uint64_t& rays) {
  Ray ray;
  ray.d = s.d;
  ray.o = s.o;
  if (s.at_portal) {
    const Vec3f n = scene.portals[s.portal].n;
    Ray out;
    out.o = offset_ray_origin(s.o, -n);
    out.d = s.wi;
    ++rays;
    if (accel.occluded(out)) return std::nullopt;
    ray.o = offset_ray_origin(s.o, n);
  }
  return ray;
}

}  // namespace candela
