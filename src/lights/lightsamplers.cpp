#include "lights/lightsamplers.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>

#include "core/error.h"

namespace candela {

std::vector<float> scene_light_powers(const Scene& scene) {
  std::vector<float> w(scene.lights.size());
  for (size_t i = 0; i < w.size(); ++i) w[i] = light_power(scene, scene.lights[i]);
  return w;
}

std::vector<float> base_light_weights(std::span<const float> power, std::span<const uint8_t> enabled) {
  CANDELA_CHECK(enabled.empty() || enabled.size() == power.size());
  auto is_on = [&](size_t i) { return enabled.empty() || enabled[i] != 0; };
  double total = 0;
  size_t on = 0;
  for (size_t i = 0; i < power.size(); ++i)
    if (is_on(i)) {
      total += double(power[i]);
      ++on;
    }
  std::vector<float> w(power.size(), 0.0f);
  for (size_t i = 0; i < power.size(); ++i)
    if (is_on(i)) w[i] = float(0.5 * (total > 0 ? double(power[i]) / total : 0.0) + 0.5 / double(std::max<size_t>(on, 1)));
  return w;
}

PowerLightSampler::PowerLightSampler(const Scene& scene) : TableLightSampler(scene_light_powers(scene)) {}

std::vector<std::string> light_sampler_names() { return enum_names<LightSamplerKind>(); }

LightSamplerKind parse_light_sampler(std::string_view name) {
  if (const std::optional<LightSamplerKind> kind = find_enum<LightSamplerKind>(name)) return *kind;
  throw_user_error("unknown light sampler '{}' (choose one of: {})", name, fmt::join(light_sampler_names(), ", "));
}

bool light_sampler_needs_estimate(LightSamplerKind kind) {
  return kind == LightSamplerKind::Importance || kind == LightSamplerKind::ImportanceBvh || kind == LightSamplerKind::Cache;
}

LightSampler create_light_sampler(LightSamplerKind kind, const Scene& scene, const LightSamplerInputs& inputs,
                                  ImportanceWeights* weights_used) {
  const std::string label = name(kind);
  if (kind == LightSamplerKind::Uniform) return LightSampler(label, UniformLightSampler(scene.lights.size()));
  if (kind == LightSamplerKind::Power) return LightSampler(label, PowerLightSampler(scene));
  if (kind == LightSamplerKind::Bvh) return LightSampler(label, BVHLightSampler(scene));
  // The strategies built from a view-importance estimate
  if (!inputs.estimate) throw_user_error("light sampler '{}' needs a view-importance estimate", label);
  const std::vector<float> power = scene_light_powers(scene);
  // The floor's base: half power, half uniform (the estimation pass's own distribution), so that
  // neither dim lights near the camera nor bright ones far away are starved.
  const std::vector<float> base = base_light_weights(power);
  if (kind == LightSamplerKind::Cache) {
    if (!inputs.cells) throw_user_error("--importance-in: the light sampler 'cache' learns its cells in its own pass and cannot use a saved estimate (use --light-sampler importance-bvh)");
    // The global table is the importance PDF in its unbiased mode (every light keeps the base's
    // share of the floor); the fallback BVH is importance-bvh's.
    ImportanceOptions unbiased = inputs.importance;
    unbiased.mode = ImportanceMode::Unbiased;
    unbiased.floor = inputs.cache.global_floor;
    ImportanceWeights g = importance_weights(*inputs.estimate, base, unbiased);
    ImportanceWeights v = visibility_weights(*inputs.estimate, power, unbiased);
    LightSampler s(label, LightCacheSampler(scene, inputs.grid, *inputs.cells, g.weights, v.weights, inputs.cache));
    if (weights_used) *weights_used = std::move(g);
    return s;
  }
  if (kind == LightSamplerKind::Importance) {
    ImportanceWeights w = importance_weights(*inputs.estimate, base, inputs.importance);
    LightSampler s(label, TableLightSampler(w.weights));
    if (weights_used) *weights_used = std::move(w);
    return s;
  }
  // importance-bvh: the light BVH over per-light weights that carry what the estimate knows.
  ImportanceWeights w = inputs.importance.bvh_weights == ImportanceBVHWeights::Share
                            ? importance_weights(*inputs.estimate, power, inputs.importance)
                            : visibility_weights(*inputs.estimate, power, inputs.importance);
  LightSampler s(label, BVHLightSampler(scene, w.weights));
  if (weights_used) *weights_used = std::move(w);
  return s;
}

std::optional<SampledLight> MixtureLightSampler::sample(float u, const LightSampleContext& ctx) const {
  std::optional<SampledLight> s;
  // The chosen branch already knows its own pmf; only the other one is evaluated (one tree descent
  // fewer when the BVH chose)
  if (u < w_) {
    s = bvh_->sample(std::min(u / w_, kOneMinusEpsilon), ctx);
    if (s) s->pmf = w_ * s->pmf + (1 - w_) * table_.pmf(ctx, s->light);
  } else {
    s = table_.sample(std::min((u - w_) / (1 - w_), kOneMinusEpsilon), ctx);
    if (s) s->pmf = w_ * bvh_->pmf(ctx, s->light) + (1 - w_) * s->pmf;
  }
  if (!s || !(s->pmf > 0)) return std::nullopt;
  return s;
}

float MixtureLightSampler::pmf(const LightSampleContext& ctx, uint32_t light) const {
  return w_ * bvh_->pmf(ctx, light) + (1 - w_) * table_.pmf(ctx, light);
}

}  // namespace candela
