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

// ---- Portals (windows): sampling the environment through them ----

// The share of environment samples sent through the portals, where a portal faces the point.
constexpr float kPortalShare = 0.5f;

// A portal's weight for choosing it from p: its solid angle's estimate A cos / d^2 (d^2 clamped below
// by A / 4, so that a point at the window does not make it infinite), 0 from its outer side.
float portal_weight(const Portal& f, const Vec3f& p) {
  const Vec3f d = p - f.center;
  const float cos_d = dot(f.n, d);
  if (!(cos_d > 0)) return 0.0f;
  const float d2 = std::max(length_squared(d), 0.25f * f.area);
  return f.area * cos_d / (d2 * std::sqrt(d2));
}

float portals_total(const Scene& scene, const Vec3f& p) {
  float total = 0;
  for (const Portal& q : scene.portals) total += portal_weight(q, p);
  return total;
}

// The portal strategy's solid-angle density of wi at p (total: portals_total(p) > 0): for each portal
// the ray crosses, its choice probability times distance^2 / (cos A).
float portals_pdf(const Scene& scene, const Vec3f& p, const Vec3f& wi, float total) {
  float pdf = 0;
  for (const Portal& f : scene.portals) {
    const float w = portal_weight(f, p);
    if (!(w > 0)) continue;
    const float cos_wi = dot(wi, f.n);
    if (!(cos_wi < 0)) continue;  // from the inner side outwards only
    const float t = dot(f.corners[0] - p, f.n) / cos_wi;
    if (!(t > 0)) continue;
    const Vec3f h = p + wi * t - f.corners[0];
    const float a = dot(h, f.e1) / length_squared(f.e1), b = dot(h, f.e2) / length_squared(f.e2);
    if (a < 0 || a > 1 || b < 0 || b > 1) continue;
    pdf += (w / total) * (t * t) / (-cos_wi * f.area);
  }
  return pdf;
}

// A direction from p through a portal, chosen by portal_weight, then a uniform point on it.
std::optional<Vec3f> sample_portals(const Scene& scene, const Vec3f& p, Vec2f u, float total) {
  float target = u.x * total;
  for (size_t k = 0; k < scene.portals.size(); ++k) {
    const Portal& f = scene.portals[k];
    const float w = portal_weight(f, p);
    if (!(w > 0)) continue;
    if (target < w || k + 1 == scene.portals.size()) {
      const float a = std::clamp(target / w, 0.0f, kOneMinusEpsilon);
      const Vec3f d = f.corners[0] + f.e1 * a + f.e2 * u.y - p;
      const float len = length(d);
      if (!(len > 0)) return std::nullopt;
      return d / len;
    }
    target -= w;
  }
  return std::nullopt;
}

// The environment's own direction sampling (map or uniform), without portals; L without the light's scale.
std::optional<LightLiSample> sample_environment_map(const Environment& env, Vec2f u) {
  LightLiSample s;
  if (env.is_constant()) {
    s.wi = sample_uniform_sphere(u);
    s.pdf = kInv4Pi;
    s.L = env.constant * env.scale;
    return s;
  }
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
  return s;
}

std::optional<LightLiSample> sample_environment(const Scene& scene, const Environment& env,
                                                const LightSampleContext& ctx, Vec2f u) {
  LightLiSample s;
  // Through a portal with probability q where one faces the point, else by the map (or uniformly)
  const float total = scene.portals.empty() ? 0.0f : portals_total(scene, ctx.p);
  const float q = total > 0 ? kPortalShare : 0.0f;
  if (q > 0 && u.x < q) {
    auto wi = sample_portals(scene, ctx.p, {std::min(u.x / q, kOneMinusEpsilon), u.y}, total);
    if (!wi) return std::nullopt;
    s.wi = *wi;
    s.L = environment_radiance(env, s.wi);
    s.pdf = environment_pdf(env, s.wi);
  } else {
    if (q > 0) u.x = std::min((u.x - q) / (1 - q), kOneMinusEpsilon);
    auto m = sample_environment_map(env, u);
    if (!m) return std::nullopt;
    s = *m;
  }
  if (q > 0) s.pdf = q * portals_pdf(scene, ctx.p, s.wi, total) + (1 - q) * s.pdf;
  s.p_light = beyond_scene(scene, ctx.p, s.wi);
  if (!(s.pdf > 0) || !std::isfinite(s.pdf) || is_black(s.L)) return std::nullopt;
  return s;
}

}  // namespace

float pdf_li_infinite(const Scene& scene, uint32_t light, const LightSampleContext& ctx, const Vec3f& wi) {
  const Light& l = scene.lights[light];
  if (const auto* d = std::get_if<DistantLight>(&l))
    return d->in_cone(wi) ? uniform_cone_pdf(d->cos_max) : 0.0f;
  if (const auto* e = std::get_if<InfiniteLight>(&l)) {
    const float map = environment_pdf(scene.environments[e->environment], wi);
    const float total = scene.portals.empty() ? 0.0f : portals_total(scene, ctx.p);
    if (!(total > 0)) return map;
    return kPortalShare * portals_pdf(scene, ctx.p, wi, total) + (1 - kPortalShare) * map;
  }
  return 0.0f;
}

std::optional<LightLiSample> sample_infinite_direction(const Scene& scene, uint32_t light, Vec2f u) {
  const Light& l = scene.lights[light];
  std::optional<LightLiSample> s;
  if (const auto* d = std::get_if<DistantLight>(&l)) {
    s = sample_distant(scene, *d, LightSampleContext{scene_sphere(scene).center, Vec3f(0.0f)}, u);
  } else if (const auto* e = std::get_if<InfiniteLight>(&l)) {
    s = sample_environment_map(scene.environments[e->environment], u);
    if (s) s->L *= e->scale;
  }
  if (!s || !(s->pdf > 0) || !std::isfinite(s->pdf) || is_black(s->L)) return std::nullopt;
  return s;
}

float infinite_direction_pdf(const Scene& scene, uint32_t light, const Vec3f& wi) {
  const Light& l = scene.lights[light];
  if (const auto* d = std::get_if<DistantLight>(&l))
    return d->in_cone(wi) ? uniform_cone_pdf(d->cos_max) : 0.0f;
  if (const auto* e = std::get_if<InfiniteLight>(&l)) return environment_pdf(scene.environments[e->environment], wi);
  return 0.0f;
}

Vec3f infinite_le(const Scene& scene, uint32_t light, const Vec3f& wi) {
  const Light& l = scene.lights[light];
  if (const auto* d = std::get_if<DistantLight>(&l))
    return d->in_cone(wi) ? d->radiance() : Vec3f(0.0f);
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
  if (!a) return pdf_li_infinite(scene, light, ctx, normalize(p_light - ctx.p));
  Vec3f d = p_light - ctx.p;
  float dist2 = length_squared(d);
  float cos_light = -dot(n_light, d) / std::sqrt(dist2);
  if (!(cos_light > 0) || !(dist2 > 0)) return 0.0f;
  return dist2 / (cos_light * a->area);
}

}  // namespace candela
