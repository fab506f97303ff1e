#include "lights/lights.h"

#include <algorithm>

#include "core/sampling.h"
#include "scene/interaction.h"

namespace candela {

uint32_t pick_area_light_triangle(const Scene& scene, const AreaLight& a, float& u) {
  const float* cdf = scene.area_cdf.data() + a.first;
  uint32_t k = uint32_t(std::upper_bound(cdf, cdf + a.count, u) - cdf);
  k = std::min(k, a.count - 1);
  float lo = k == 0 ? 0.0f : cdf[k - 1];
  float w = cdf[k] - lo;
  u = w > 0 ? std::min((u - lo) / w, kOneMinusEpsilon) : 0.0f;
  return k;
}

std::optional<LightLiSample> sample_li(const Scene& scene, uint32_t light, const LightSampleContext& ctx, Vec2f u) {
  const Light& l = scene.lights[light];
  if (const auto* pl = std::get_if<PointLight>(&l)) {
    Vec3f d = pl->position - ctx.p;
    float dist2 = length_squared(d);
    if (!(dist2 > 0)) return std::nullopt;
    LightLiSample s;
    s.wi = d / std::sqrt(dist2);
    s.L = pl->intensity / dist2;
    s.pdf = 1;
    s.p_light = pl->position;
    s.delta = true;
    return s;
  }
  if (const auto* sl = std::get_if<SpotLight>(&l)) {
    Vec3f d = sl->position - ctx.p;
    float dist2 = length_squared(d);
    if (!(dist2 > 0)) return std::nullopt;
    Vec3f wi = d / std::sqrt(dist2);
    float falloff = smooth_step(sl->cos_outer, sl->cos_inner, dot(-wi, sl->direction));
    if (falloff <= 0) return std::nullopt;
    LightLiSample s;
    s.wi = wi;
    s.L = sl->intensity * (falloff / dist2);
    s.pdf = 1;
    s.p_light = sl->position;
    s.delta = true;
    return s;
  }
  const auto& a = std::get<AreaLight>(l);
  float ux = u.x;
  uint32_t k = pick_area_light_triangle(scene, a, ux);
  uint32_t tri = scene.area_triangles[a.first + k];
  Vec2f b = sample_uniform_triangle({ux, u.y});
  SurfacePoint sp = surface_point(scene, a.mesh, tri, b.x, b.y);
  Vec3f d = sp.p - ctx.p;
  float dist2 = length_squared(d);
  if (!(dist2 > 0)) return std::nullopt;
  Vec3f wi = d / std::sqrt(dist2);
  float cos_light = -dot(sp.ng, wi);
  if (cos_light <= 0) return std::nullopt;  // one-sided: ctx.p is behind the emitter
  LightLiSample s;
  s.wi = wi;
  s.L = a.radiance;
  s.pdf = dist2 / (cos_light * a.area);
  s.p_light = sp.p;
  s.n_light = sp.ng;
  s.delta = false;
  if (!std::isfinite(s.pdf)) return std::nullopt;
  return s;
}

float pdf_li(const Scene& scene, uint32_t light, const LightSampleContext& ctx, const Vec3f& p_light,
             const Vec3f& n_light) {
  const auto* a = std::get_if<AreaLight>(&scene.lights[light]);
  if (!a) return 0.0f;
  Vec3f d = p_light - ctx.p;
  float dist2 = length_squared(d);
  float cos_light = -dot(n_light, d) / std::sqrt(dist2);
  if (!(cos_light > 0) || !(dist2 > 0)) return 0.0f;
  return dist2 / (cos_light * a->area);
}

}  // namespace candela
