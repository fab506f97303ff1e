// Sampling the lights of a scene from a shading point (next-event estimation), and the emitted
// radiance of area lights hit by BSDF-sampled rays and of lights at infinity reached by rays that leave
// the scene. Lights are the closed set in scene.h (point, spot, area, distant, environment); dispatch
// is by std::visit, no virtual calls.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "core/math.h"
#include "scene/scene.h"

namespace candela {

// Where light arrives: the shading point, and its geometric normal (zero when there is no surface).
struct LightSampleContext {
  Vec3f p;
  Vec3f n;
};

struct LightLiSample {
  Vec3f L;        // radiance arriving at ctx.p from the light (before visibility)
  Vec3f wi;       // unit direction from ctx.p towards the light
  float pdf = 0;  // solid-angle density of wi at ctx.p given this light; 1 for delta lights
  Vec3f p_light;  // point on the light (lights at infinity: a point beyond the scene's bounding sphere)
  Vec3f n_light;  // its unit front-face normal (zero for point, spot, distant and environment lights)
  bool delta = false;
};

// Samples a point on light `light` as seen from ctx. u is uniform in [0,1)^2 (area lights choose the
// triangle by area with u.x and reuse its remainder). Lights at infinity sample a direction: a distant
// light uniformly in its cone (a delta direction when cos_max = 1), a constant environment uniformly
// on the sphere, a map by its texels' alias table (luminance x solid angle), uniformly inside the
// chosen texel (pbrt-v4's ImageInfiniteLight does the same over an equal-area square). Empty when the
// light sends nothing towards ctx.p (back side of a one-sided emitter, outside a spot cone, zero
// distance, a black texel).
std::optional<LightLiSample> sample_li(const Scene& scene, uint32_t light, const LightSampleContext& ctx, Vec2f u);

// Solid-angle density with which sample_li(light, ctx) produces the point p_light with normal n_light
// (area lights only; 0 for delta lights, which BSDF sampling cannot hit).
float pdf_li(const Scene& scene, uint32_t light, const LightSampleContext& ctx, const Vec3f& p_light,
             const Vec3f& n_light);

// For lights at infinity: the solid-angle density with which sample_li(light, ctx) produces the unit
// direction wi (0 outside a distant light's cone, for delta directions and for other lights), and the
// radiance arriving along -wi from the light, for a ray leaving the scene in direction wi (zero outside
// a distant light's cone and for delta directions).
//
// Portals (Scene::portals, windows): where a portal faces ctx.p, an environment light sends half of
// its samples through the portals (one chosen by its solid angle's estimate from ctx.p, then a point
// uniformly on it), the other half by its map, and its density is that mixture's (the portal part
// summed over every portal the direction crosses). Unbiased whether or not the portals cover every
// opening (light that enters elsewhere keeps the map's half); it only needs the portals to be open.
float pdf_li_infinite(const Scene& scene, uint32_t light, const LightSampleContext& ctx, const Vec3f& wi);
Vec3f infinite_le(const Scene& scene, uint32_t light, const Vec3f& wi);

// A light at infinity's own direction sampling, without portals (the sun: its cone, or its delta
// direction with pdf 1 and L its irradiance; an environment: its map or uniformly), L the radiance
// along -wi with the light's scale; and its density (0 for delta directions). What emission sampling
// (lights/emission.h) draws directions from.
std::optional<LightLiSample> sample_infinite_direction(const Scene& scene, uint32_t light, Vec2f u);
float infinite_direction_pdf(const Scene& scene, uint32_t light, const Vec3f& wi);


// Index k (into the light's triangles) of the triangle of area light `a` whose area-CDF cell holds u,
// with u remapped to [0, 1) inside that cell: choosing triangles by area, as every sampler of the light
// must.
uint32_t pick_area_light_triangle(const Scene& scene, const AreaLight& a, float& u);

// Radiance an area light emits at a point with front normal n towards direction w (unit, away from the
// surface): its radiance on the front side, zero behind.
inline Vec3f area_emission(const Scene& scene, uint32_t light, const Vec3f& n, const Vec3f& w) {
  const auto& a = std::get<AreaLight>(scene.lights[light]);
  return dot(n, w) > 0 ? a.radiance : Vec3f(0.0f);
}

}  // namespace candela
