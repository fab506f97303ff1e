// Light selection: which light a shading point sends its next-event ray to.
//
// One interface with sample / pmf twins (pbrt-v4's LightSampler): sample(u, ctx) returns a light and the
// probability it was chosen with, and pmf(ctx, light) returns that same probability for any light.
// Failure is an empty optional, never a silent zero. Strategies form a closed set held in a
// std::variant; adding one means adding an alternative, a LightSamplerKind with its name, and a case in
// create_light_sampler.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "core/enum_names.h"
#include "core/sampling.h"
#include "lights/importance.h"
#include "lights/lightbvh.h"
#include "lights/lightcache.h"
#include "lights/lights.h"
#include "scene/scene.h"

namespace candela {

struct SampledLight {
  uint32_t light;
  float pmf;  // probability of choosing `light` (discrete)
};

// Every light with equal probability.
class UniformLightSampler {
 public:
  explicit UniformLightSampler(size_t light_count) : n_(uint32_t(light_count)) {}
  std::optional<SampledLight> sample(float u, const LightSampleContext&) const {
    if (n_ == 0) return std::nullopt;
    uint32_t i = std::min(uint32_t(u * float(n_)), n_ - 1);
    return SampledLight{i, 1.0f / float(n_)};
  }
  float pmf(const LightSampleContext&, uint32_t light) const { return light < n_ ? 1.0f / float(n_) : 0.0f; }

 private:
  uint32_t n_;
};

// Lights in proportion to arbitrary fixed weights (the view-importance PDF of Wald et al. 2003, and the
// estimation pass's own distribution), through an alias table.
class TableLightSampler {
 public:
  explicit TableLightSampler(std::span<const float> weights) : table_(weights) {}
  std::optional<SampledLight> sample(float u, const LightSampleContext&) const {
    auto s = table_.sample(u);
    if (!s) return std::nullopt;
    return SampledLight{s->index, s->pmf};
  }
  float pmf(const LightSampleContext&, uint32_t light) const { return table_.pmf(light); }

 private:
  AliasTable table_;
};

// Lights in proportion to emitted power (light_power), through the alias table.
class PowerLightSampler : public TableLightSampler {
 public:
  explicit PowerLightSampler(const Scene& scene);
};

// A mixture: with probability `bvh_weight` the light BVH's choice at the shading point, otherwise the
// table's (the interactive estimate's light choice, Wald et al. 2003 sec. 5.3: importance-sampled from
// the previous PDF, while the BVH part gives every light near the point a real chance, so that a room
// coming into view is discovered within a frame or two). The BVH is borrowed and must outlive this.
class MixtureLightSampler {
 public:
  MixtureLightSampler(std::span<const float> weights, const BVHLightSampler& bvh, float bvh_weight)
      : table_(weights), bvh_(&bvh), w_(bvh_weight) {}
  std::optional<SampledLight> sample(float u, const LightSampleContext& ctx) const;
  float pmf(const LightSampleContext& ctx, uint32_t light) const;
  // Context-free twins: the table alone.
  std::optional<SampledLight> sample_emitter(float u) const { return table_.sample(u, LightSampleContext{}); }
  float pmf_emitter(uint32_t light) const { return table_.pmf(LightSampleContext{}, light); }

 private:
  TableLightSampler table_;
  const BVHLightSampler* bvh_;
  float w_;
};

class LightSampler {
 public:
  using Impl = std::variant<UniformLightSampler, PowerLightSampler, TableLightSampler, BVHLightSampler,
                            MixtureLightSampler, LightCacheSampler>;
  LightSampler(std::string name, Impl impl) : name_(std::move(name)), impl_(std::move(impl)) {}

  // u uniform in [0, 1); ctx is the shading point (strategies that ignore it are cheaper, not wrong).
  std::optional<SampledLight> sample(float u, const LightSampleContext& ctx) const {
    return std::visit([&](const auto& s) { return s.sample(u, ctx); }, impl_);
  }
  float pmf(const LightSampleContext& ctx, uint32_t light) const {
    return std::visit([&](const auto& s) { return s.pmf(ctx, light); }, impl_);
  }

  // Context-free twins, for choosing where light paths start (BDPT, VPLs): strategies whose choice
  // depends on the shading point provide sample_emitter / pmf_emitter; the others use their
  // sample / pmf with an empty context.
  std::optional<SampledLight> sample_emitter(float u) const {
    return std::visit(
        [&](const auto& s) {
          if constexpr (requires { s.sample_emitter(u); }) return s.sample_emitter(u);
          else return s.sample(u, LightSampleContext{});
        },
        impl_);
  }
  float pmf_emitter(uint32_t light) const {
    return std::visit(
        [&](const auto& s) {
          if constexpr (requires { s.pmf_emitter(light); }) return s.pmf_emitter(light);
          else return s.pmf(LightSampleContext{}, light);
        },
        impl_);
  }
  const std::string& name() const { return name_; }
  // The light cache, when this is one (for stats).
  const LightCacheSampler* cache() const { return std::get_if<LightCacheSampler>(&impl_); }

 private:
  std::string name_;
  Impl impl_;
};

// What strategies built from a view-importance estimate need (see lights/importance.h).
struct LightSamplerInputs {
  const LightImportance* estimate = nullptr;
  ImportanceOptions importance;
  // cache: the learning pass's cell credits (finished) and grid, and the cache's settings
  const CellCredit* cells = nullptr;
  CellGrid grid;
  LightCacheSettings cache;
};

// light_power(scene, light) of every light, in order.
std::vector<float> scene_light_powers(const Scene& scene);
// The estimation pass's base distribution over lights (Wald et al. 2003, sec. 4): half in proportion to
// power, half uniform over the lights that are on, so that neither dim lights near the camera nor
// bright ones far away are starved. `enabled` holds one flag per light (nonzero: on); empty means every
// light is on. With total = the sum in double, in index order, of double(power[i]) over the lights that
// are on and `on` their number: w[i] = float(0.5 * (total > 0 ? double(power[i]) / total : 0.0) +
// 0.5 / double(max(on, 1))) for a light that is on, 0 for one that is off (its power is not read).
// The one formula of the driver's floor base, the estimation sampler and the frame loop's base.
std::vector<float> base_light_weights(std::span<const float> power, std::span<const uint8_t> enabled = {});

// The light-selection strategies (--light-sampler).
enum class LightSamplerKind : uint8_t { Uniform, Power, Bvh, Importance, ImportanceBvh, Cache };
template <>
struct EnumNames<LightSamplerKind> {
  static constexpr std::array<EnumName<LightSamplerKind>, 6> table{{{LightSamplerKind::Uniform, "uniform"},
                                                                    {LightSamplerKind::Power, "power"},
                                                                    {LightSamplerKind::Bvh, "bvh"},
                                                                    {LightSamplerKind::Importance, "importance"},
                                                                    {LightSamplerKind::ImportanceBvh, "importance-bvh"},
                                                                    {LightSamplerKind::Cache, "cache"}}};
};

// The names --light-sampler accepts, for --help and error messages.
std::vector<std::string> light_sampler_names();
// The strategy named `name`; throws UserError "unknown light sampler 'x' (choose one of: uniform, ...)".
LightSamplerKind parse_light_sampler(std::string_view name);
// True for the strategies that need a view-importance estimate (importance, importance-bvh, cache).
bool light_sampler_needs_estimate(LightSamplerKind kind);
// Builds the strategy for the scene; throws UserError when it needs an estimate and inputs has none.
// `weights_used`, when given, receives what the importance strategies kept (active lights, share cut).
LightSampler create_light_sampler(LightSamplerKind kind, const Scene& scene, const LightSamplerInputs& inputs = {},
                                  ImportanceWeights* weights_used = nullptr);

}  // namespace candela
