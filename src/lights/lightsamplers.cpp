#include "lights/lightsamplers.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/error.h"

namespace candela {

PowerLightSampler::PowerLightSampler(const Scene& scene) {
  std::vector<float> w(scene.lights.size());
  for (size_t i = 0; i < w.size(); ++i) w[i] = light_power(scene, scene.lights[i]);
  table_ = AliasTable(w);
}

std::vector<std::string> light_sampler_names() { return {"uniform", "power"}; }

LightSampler create_light_sampler(const std::string& name, const Scene& scene) {
  if (name == "uniform") return LightSampler(name, UniformLightSampler(scene.lights.size()));
  if (name == "power") return LightSampler(name, PowerLightSampler(scene));
  throw_user_error("unknown light sampler '{}' (choose one of: {})", name, fmt::join(light_sampler_names(), ", "));
}

}  // namespace candela
