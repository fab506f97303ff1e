#include "integrators/integrator.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/error.h"
#include "integrators/bdpt/bdpt.h"
#include "integrators/path/path.h"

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

std::vector<std::string> integrator_names() { return {"path", "bdpt", "igi"}; }

std::unique_ptr<Integrator> create_integrator(const std::string& name, const RenderContext& ctx) {
  if (name == "path") return std::make_unique<PathIntegrator>(ctx);
  if (name == "bdpt") return std::make_unique<BDPTIntegrator>(ctx);
  if (name == "igi") throw_user_error("integrator 'igi' renders frames through the frame loop (render_igi), not tiles of samples");
  throw_user_error("unknown integrator '{}' (choose one of: {})", name, fmt::join(integrator_names(), ", "));
}

}  // namespace candela
