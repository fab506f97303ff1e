#include "lights/lights.h"

#include <algorithm>
#include <cmath>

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

namespace {

// A shadow ray's end towards a light at infinity: beyond the scene's bounding sphere as seen from p.
Vec3f beyond_scene(const Scene& scene, const Vec3f& p, const Vec3f& wi) {
  const SceneSphere s = scene_sphere(scene);
  return p + wi * (2 * (length(p - s.center) + s.radius));
}

std::optional<LightLiSample> sample_distant(const Scene& scene, const DistantLight& d, const LightSampleContext& ctx,
                                            Vec2f u) {
  LightLiSample s;
  s.delta = d.delta();
  if (s.delta) {
    s.wi = d.direction;
    s.L = d.irradiance;
    s.pdf = 1;
  } else {
    s.wi = normalize(Frame(d.direction).to_world(sample_uniform_cone(u, d.cos_max)));
    s.L = d.radiance();
    s.pdf = uniform_cone_pdf(d.cos_max);
  }
  s.p_light = beyond_scene(scene, ctx.p, s.wi);
  if (is_black(s.L) || !std::isfinite(s.pdf)) return std::nullopt;
  return s;
}

float environment_pdf(const Environment& env, const Vec3f& w) {
  if (env.is_constant()) return kInv4Pi;
  const float sin_theta = std::sqrt(w.x * w.x + w.z * w.z);  // accurate near the poles, unlike sqrt(1 - y^2)
  if (!(sin_theta > 0)) return 0.0f;
  const float density_uv = env.distribution.pmf(environment_texel(env, w)) * float(env.width) * float(env.height);
  return density_uv / (2 * kPi * kPi * sin_theta);
}

std::optional<LightLiSample> sample_environment(const Scene& scene, const Environment& env,
                                                const LightSampleContext& ctx, Vec2f u) {
  LightLiSample s;
  if (env.is_constant()) {
    s.wi = sample_uniform_sphere(u);
    s.pdf = kInv4Pi;
    s.L = env.constant * env.scale;
  } else {
    float ur = 0;
    const auto texel = env.distribution.sample(u.x, &ur);
    if (!texel) return std::nullopt;
    const uint32_t x = texel->index % uint32_t(env.width), y = texel->index / uint32_t(env.width);
    const float v = (float(y) + u.y) / float(env.height);
    s.wi = environment_direction(env, (float(x) + ur) / float(env.width), v);
    // The chosen texel's radiance and density (environment_texel(wi) may round to a neighbour on an edge)
    const float sin_theta = std::sin(kPi * v);
    s.pdf = sin_theta > 0 ? texel->pmf * float(env.width) * float(env.height) / (2 * kPi * kPi * sin_theta) : 0.0f;
    s.L = env.texels[texel->index] * env.scale;
  }
  s.p_light = beyond_scene(scene, ctx.p, s.wi);
  if (!(s.pdf > 0) || !std::isfinite(s.pdf) || is_black(s.L)) return std::nullopt;
  return s;
}

}  // namespace

float pdf_li_infinite(const Scene& scene, uint32_t light, const Vec3f& wi) {
  const Light& l = scene.lights[light];
  if (const auto* d = std::get_if<DistantLight>(&l))
    return !d->delta() && dot(wi, d->direction) >= d->cos_max ? uniform_cone_pdf(d->cos_max) : 0.0f;
  if (const auto* e = std::get_if<InfiniteLight>(&l)) return environment_pdf(scene.environments[e->environment], wi);
  return 0.0f;
}

Vec3f infinite_le(const Scene& scene, uint32_t light, const Vec3f& wi) {
  const Light& l = scene.lights[light];
  if (const auto* d = std::get_if<DistantLight>(&l))
    return !d->delta() && dot(wi, d->direction) >= d->cos_max ? d->radiance() : Vec3f(0.0f);
  if (const auto* e = std::get_if<InfiniteLight>(&l))
    return environment_radiance(scene.environments[e->environment], wi) * e->scale;
  return Vec3f(0.0f);
}

std::optional<LightLiSample> sample_li(const Scene& scene, uint32_t light, const LightSampleContext& ctx, Vec2f u) {
  const Light& l = scene.lights[light];
  if (const auto* d = std::get_if<DistantLight>(&l)) return sample_distant(scene, *d, ctx, u);
  if (const auto* e = std::get_if<InfiniteLight>(&l)) {
    auto s = sample_environment(scene, scene.environments[e->environment], ctx, u);
    if (s) s->L *= e->scale;
    if (s && is_black(s->L)) return std::nullopt;
    return s;
  }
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
  if (!a) return pdf_li_infinite(scene, light, normalize(p_light - ctx.p));
  Vec3f d = p_light - ctx.p;
  float dist2 = length_squared(d);
  float cos_light = -dot(n_light, d) / std::sqrt(dist2);
  if (!(cos_light > 0) || !(dist2 > 0)) return 0.0f;
  return dist2 / (cos_light * a->area);
}

}  // namespace candela
