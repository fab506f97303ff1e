#include "lights/emission.h"

#include <algorithm>

#include "core/sampling.h"
#include "lights/lights.h"
#include "scene/interaction.h"

namespace candela {


Vec3f light_le(const Scene& scene, uint32_t light, const Vec3f& n_light, const Vec3f& w) {
  const Light& l = scene.lights[light];
  if (is_infinite_light(l)) return Vec3f(0.0f);  // emission sampling of lights at infinity: not yet
  if (const auto* pl = std::get_if<PointLight>(&l)) return pl->intensity;
  if (const auto* sl = std::get_if<SpotLight>(&l))
    return sl->intensity * smooth_step(sl->cos_outer, sl->cos_inner, dot(w, sl->direction));
  const auto& a = std::get<AreaLight>(l);
  return dot(n_light, w) > 0 ? a.radiance : Vec3f(0.0f);
}

std::optional<LightLeSample> sample_le(const Scene& scene, uint32_t light, Vec2f u1, Vec2f u2) {
  const Light& l = scene.lights[light];
  if (is_infinite_light(l)) return std::nullopt;  // not yet: BDPT and IGI refuse such scenes
  LightLeSample s;
  if (const auto* pl = std::get_if<PointLight>(&l)) {
    s.o = pl->position;
    s.d = sample_uniform_sphere(u2);
    s.Le = pl->intensity;
    s.pdf_pos = 1;
    s.pdf_dir = kInv4Pi;
    s.delta_position = true;
  } else if (const auto* sl = std::get_if<SpotLight>(&l)) {
    // pbrt-v4's SpotLight::SampleLe: uniform over the whole cone up to the outer angle.
    if (!(sl->cos_outer < 1)) return std::nullopt;
    s.o = sl->position;
    s.d = normalize(Frame(sl->direction).to_world(sample_uniform_cone(u2, sl->cos_outer)));
    s.Le = sl->intensity * smooth_step(sl->cos_outer, sl->cos_inner, dot(s.d, sl->direction));
    s.pdf_pos = 1;
    s.pdf_dir = uniform_cone_pdf(sl->cos_outer);
    s.delta_position = true;
  } else {
    const auto& a = std::get<AreaLight>(l);
    if (!(a.area > 0) || a.count == 0) return std::nullopt;
    // Point uniformly by area (the triangle by its area share, then uniformly on it)
    float ux = u1.x;
    uint32_t k = pick_area_light_triangle(scene, a, ux);
    uint32_t tri = scene.area_triangles[a.first + k];
    Vec2f b = sample_uniform_triangle({ux, u1.y});
    SurfacePoint sp = surface_point(scene, a.mesh, tri, b.x, b.y);
    // Cosine-weighted direction on the front side (the emitting side)
    Vec3f local = sample_cosine_hemisphere(u2);
    s.o = sp.p;
    s.d = normalize(Frame(sp.ng).to_world(local));
    s.n_light = sp.ng;
    s.Le = a.radiance;
    s.pdf_pos = 1.0f / a.area;
    s.pdf_dir = cosine_hemisphere_pdf(dot(s.d, sp.ng));
    s.delta_position = false;
  }
  if (!(s.pdf_dir > 0) || !std::isfinite(s.pdf_dir) || is_black(s.Le)) return std::nullopt;
  return s;
}

LightLePdf pdf_le(const Scene& scene, uint32_t light, const Vec3f& /*p_light*/, const Vec3f& n_light, const Vec3f& w) {
  const Light& l = scene.lights[light];
  LightLePdf r;
  if (is_infinite_light(l)) return r;
  if (std::holds_alternative<PointLight>(l)) {
    r.pdf_pos = 1;
    r.pdf_dir = kInv4Pi;
  } else if (const auto* sl = std::get_if<SpotLight>(&l)) {
    r.pdf_pos = 1;
    r.pdf_dir = sl->cos_outer < 1 && dot(w, sl->direction) >= sl->cos_outer ? uniform_cone_pdf(sl->cos_outer) : 0.0f;
  } else {
    const auto& a = std::get<AreaLight>(l);
    r.pdf_pos = a.area > 0 ? 1.0f / a.area : 0.0f;
    r.pdf_dir = cosine_hemisphere_pdf(dot(w, n_light));
  }
  return r;
}

}  // namespace candela
