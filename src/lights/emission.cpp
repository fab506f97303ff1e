#include "lights/emission.h"

#include <algorithm>

#include "core/sampling.h"
#include "lights/lights.h"
#include "scene/interaction.h"

namespace candela {

namespace {

// The share of a light at infinity's paths that start on the portals when the scene has any: most, since
// in a building nearly every ray from the disc beyond the scene lands on the roof or an outer wall; the
// disc keeps the rest, for openings that are not portals.
constexpr float kPortalEmissionShare = 0.9f;
// The share of the sky's generation-0 VPLs that are points on the portals (the rest are directions of
// its map): an even mixture bounds a VPL's weight by twice what the map alone gives, next to a window
// as anywhere (with 90% on the portals one frame of soda's office came out 32% bright).
constexpr float kPortalVplShare = 0.5f;

float portals_area(const Scene& scene) {
  float a = 0;
  for (const Portal& f : scene.portals) a += f.area;
  return a;
}

// Where the line o + t d crosses portal f's rectangle: t (infinity when it does not).
float portal_crossing(const Portal& f, const Vec3f& o, const Vec3f& d) {
  const float c = dot(d, f.n);
  if (c == 0) return kInfinity;
  const float t = dot(f.corners[0] - o, f.n) / c;
  const Vec3f h = o + d * t - f.corners[0];
  const float a = dot(h, f.e1) / length_squared(f.e1), b = dot(h, f.e2) / length_squared(f.e2);
  return a >= 0 && a <= 1 && b >= 0 && b <= 1 ? t : kInfinity;
}

}  // namespace

std::vector<float> portal_pmf_near(const Scene& scene, const Vec3f& eye) {
  std::vector<float> pmf(scene.portals.size(), 0.0f);
  double area = 0, near = 0;
  std::vector<double> w(pmf.size(), 0.0);
  for (size_t k = 0; k < pmf.size(); ++k) {
    const Portal& f = scene.portals[k];
    area += double(f.area);
    const Vec3f d = eye - f.center;
    const float cos_d = dot(f.n, d);
    if (!(cos_d > 0)) continue;
    const float d2 = std::max(length_squared(d), 0.25f * f.area);
    near += w[k] = double(f.area * cos_d / (d2 * std::sqrt(d2)));
  }
  if (!(area > 0)) return {};
  for (size_t k = 0; k < pmf.size(); ++k)
    pmf[k] = float((near > 0 ? 0.5 : 1.0) * double(scene.portals[k].area) / area + (near > 0 ? 0.5 * w[k] / near : 0.0));
  return pmf;
}

float infinite_portal_share(const Scene& scene, uint32_t light) {
  return is_infinite_light(scene.lights[light]) && portals_area(scene) > 0 ? kPortalEmissionShare : 0.0f;
}

namespace {

// A point on a portal chosen by portal_pmf (else by area) with u.x, uniformly on it (u.x's remainder
// and u.y); false when the chosen portal has no weight.
bool portal_point(const Scene& scene, PortalPmf portal_pmf, Vec2f u, uint32_t& k, Vec3f& p) {
  const bool by_area = portal_pmf.size() != scene.portals.size();
  auto weight = [&](uint32_t i) { return by_area ? scene.portals[i].area : portal_pmf[i]; };
  float target = u.x * (by_area ? portals_area(scene) : 1.0f);
  k = 0;
  while (k + 1 < scene.portals.size() && !(target < weight(k))) target -= weight(k++);
  if (!(weight(k) > 0)) return false;
  const Portal& f = scene.portals[k];
  const float a = std::clamp(target / weight(k), 0.0f, kOneMinusEpsilon);
  p = f.corners[0] + f.e1 * a + f.e2 * u.y;
  return true;
}

float vpl_portal_share(const Scene& scene, uint32_t light) {
  return std::holds_alternative<InfiniteLight>(scene.lights[light]) && portals_area(scene) > 0 ? kPortalVplShare : 0.0f;
}

}  // namespace

std::optional<InfiniteVplSample> sample_infinite_vpl(const Scene& scene, uint32_t light, Vec2f u1, Vec2f u2,
                                                     PortalPmf portal_pmf) {
  InfiniteVplSample v;
  const float q = vpl_portal_share(scene, light);
  if (q > 0 && u1.x < q) {
    v.at_portal = true;
    if (!portal_point(scene, portal_pmf, {std::min(u1.x / q, kOneMinusEpsilon), u1.y}, v.portal, v.p)) return std::nullopt;
    return v;
  }
  auto dir = sample_infinite_direction(scene, light, u2);
  if (!dir) return std::nullopt;
  v.wi = dir->wi;
  return v;
}

std::optional<InfiniteLeSample> sample_infinite_le(const Scene& scene, uint32_t light, Vec2f u1, Vec2f u2,
                                                   PortalPmf portal_pmf) {
  InfiniteLeSample s;
  const float q = infinite_portal_share(scene, light);
  if (q > 0 && u1.x < q) {
    // A portal (by portal_pmf, else by area), a point uniformly on it, the ray into the room
    uint32_t k = 0;
    if (!portal_point(scene, portal_pmf, {std::min(u1.x / q, kOneMinusEpsilon), u1.y}, k, s.o)) return std::nullopt;
    const Portal& f = scene.portals[k];
    s.at_portal = true;
    s.portal = k;
    if (std::holds_alternative<DistantLight>(scene.lights[light])) {
      // The sun: its own direction (its cone), through the portal only from outside
      auto dir = sample_infinite_direction(scene, light, u2);
      if (!dir) return std::nullopt;
      s.wi = dir->wi;
      s.Le = dot(dir->wi, f.n) < 0 ? dir->L : Vec3f(0.0f);
    } else {
      s.wi = -normalize(Frame(f.n).to_world(sample_cosine_hemisphere(u2)));
      s.Le = infinite_le(scene, light, s.wi);
    }
    s.d = -s.wi;
  } else {
    if (q > 0) u1.x = std::min((u1.x - q) / (1 - q), kOneMinusEpsilon);
    auto dir = sample_infinite_direction(scene, light, u2);
    if (!dir) return std::nullopt;
    const SceneSphere sphere = scene_sphere(scene);
    const Frame frame(dir->wi);
    const Vec2f disc = sample_concentric_disk(u1);
    s.wi = dir->wi;
    s.o = sphere.center + (dir->wi + frame.s * disc.x + frame.t * disc.y) * sphere.radius;
    s.d = -dir->wi;
    s.Le = dir->L;
  }
  if (!is_finite(s.Le)) return std::nullopt;
  return s;
}

namespace {

// The portal strategy's density of portal k per unit area: pmf_k / A_k, or 1 / A_total by area
// (`total`: portals_area, computed once by the caller).
float portal_area_density(const Scene& scene, PortalPmf portal_pmf, size_t k, float total) {
  if (portal_pmf.size() == scene.portals.size()) return portal_pmf[k] / scene.portals[k].area;
  return 1.0f / total;
}

}  // namespace

namespace {

// infinite_le_pdf_at over the portals `each` visits (ascending indices).
template <typename ForEachPortal>
float infinite_le_pdf_over(const Scene& scene, uint32_t light, const Vec3f& x, const Vec3f& wi, PortalPmf portal_pmf,
                           ForEachPortal each) {
  // The sun's direction comes from its cone in both strategies
  if (std::holds_alternative<DistantLight>(scene.lights[light])) return infinite_direction_pdf(scene, light, wi);
  const float q = vpl_portal_share(scene, light);
  float pdf = (1 - q) * infinite_direction_pdf(scene, light, wi);
  if (!(q > 0)) return pdf;
  const float total = portals_area(scene);
  float through = 0;
  each([&](size_t k) {
    const Portal& f = scene.portals[k];
    const float cos_wi = dot(wi, f.n);
    if (!(cos_wi < 0) || !(dot(x - f.center, f.n) > 0)) return;  // outwards from the inner side only
    const float t = portal_crossing(f, x, wi);
    if (t > 0 && t < kInfinity) through += portal_area_density(scene, portal_pmf, k, total) * t * t / -cos_wi;
  });
  return pdf + q * through;
}

// Where the box's 8 corners project onto portal f's plane, along wi or from p, in the portal's (a, b)
// coordinates: can the projection meet the rectangle [0, 1]^2 (with a margin)? True also when the
// projection is not bounded (a corner's line parallel to the plane or going inwards).
bool box_may_cross(const Portal& f, const Vec3f& lo, const Vec3f& hi, bool through_point, const Vec3f& p, const Vec3f& wi) {
  constexpr float kMargin = 1e-3f;
  const float inv1 = 1.0f / length_squared(f.e1), inv2 = 1.0f / length_squared(f.e2);
  const float scale = 1 + std::max(length(hi - lo), length(f.center - lo));
  float a_lo = kInfinity, a_hi = -kInfinity, b_lo = kInfinity, b_hi = -kInfinity, inner = -kInfinity;
  for (int c = 0; c < 8; ++c) {
    const Vec3f x(c & 1 ? hi.x : lo.x, c & 2 ? hi.y : lo.y, c & 4 ? hi.z : lo.z);
    inner = std::max(inner, dot(x - f.center, f.n));
    const Vec3f d = through_point ? p - x : wi;
    const float den = dot(d, f.n);
    if (!(den < -1e-6f * length(d))) return true;  // unbounded: keep the portal
    const Vec3f h = x + d * (dot(f.corners[0] - x, f.n) / den) - f.corners[0];
    const float a = dot(h, f.e1) * inv1, b = dot(h, f.e2) * inv2;
    a_lo = std::min(a_lo, a), a_hi = std::max(a_hi, a), b_lo = std::min(b_lo, b), b_hi = std::max(b_hi, b);
  }
  if (inner < -kMargin * scale) return false;  // the whole box is on the portal's outer side
  return a_hi >= -kMargin && a_lo <= 1 + kMargin && b_hi >= -kMargin && b_lo <= 1 + kMargin;
}

}  // namespace

float infinite_le_pdf_at(const Scene& scene, uint32_t light, const Vec3f& x, const Vec3f& wi, PortalPmf portal_pmf) {
  return infinite_le_pdf_over(scene, light, x, wi, portal_pmf, [&](auto&& visit) {
    for (size_t k = 0; k < scene.portals.size(); ++k) visit(k);
  });
}

float infinite_le_pdf_at(const Scene& scene, uint32_t light, const Vec3f& x, const Vec3f& wi, PortalPmf portal_pmf,
                         std::span<const uint32_t> portals) {
  return infinite_le_pdf_over(scene, light, x, wi, portal_pmf, [&](auto&& visit) {
    for (const uint32_t k : portals) visit(size_t(k));
  });
}

void portal_candidates(const Scene& scene, const Vec3f& lo, const Vec3f& hi, bool through_point, const Vec3f& p,
                       const Vec3f& wi, std::vector<uint32_t>& out) {
  out.clear();
  for (size_t k = 0; k < scene.portals.size(); ++k) {
    const Portal& f = scene.portals[k];
    // A fixed direction crosses a portal outwards only against its normal (infinite_le_pdf_at's own test)
    if (!through_point && !(dot(wi, f.n) < 0)) continue;
    if (box_may_cross(f, lo, hi, through_point, p, wi)) out.push_back(uint32_t(k));
  }
}

float infinite_ray_pdf(const Scene& scene, uint32_t light, const Vec3f& o, const Vec3f& d, float t_hit,
                       PortalPmf portal_pmf) {
  const float R = scene_sphere(scene).radius;
  const float disc = 1.0f / (kPi * R * R);
  // Directions: the environment's through a portal are cosine-distributed about its normal (a density
  // over the projected area of 1 / pi); the sun's come from its cone in both strategies (a delta sun:
  // the delta's coefficient 1)
  const auto* sun = std::get_if<DistantLight>(&scene.lights[light]);
  const float dir_pdf = sun && sun->delta() ? 1.0f : infinite_direction_pdf(scene, light, -d);
  const float q = infinite_portal_share(scene, light);
  const float pdf = (1 - q) * dir_pdf * disc;
  if (!(q > 0)) return pdf;
  const float total = portals_area(scene);
  float through = 0;  // per unit area of the portals, over the projected area
  for (size_t k = 0; k < scene.portals.size(); ++k) {
    const Portal& f = scene.portals[k];
    const float cos_in = dot(d, f.n);
    if (!(cos_in > 0)) continue;  // inwards only
    const float t = portal_crossing(f, o, d);
    if (t < kInfinity && t < t_hit) through += portal_area_density(scene, portal_pmf, k, total) * (sun ? dir_pdf / cos_in : kInvPi);
  }
  return pdf + q * through;
}


Vec3f light_le(const Scene& scene, uint32_t light, const Vec3f& n_light, const Vec3f& w) {
  const Light& l = scene.lights[light];
  if (is_infinite_light(l)) return Vec3f(0.0f);  // lights at infinity: sample_infinite_le and its densities
  if (const auto* pl = std::get_if<PointLight>(&l)) return pl->intensity;
  if (const auto* sl = std::get_if<SpotLight>(&l))
    return sl->intensity * smooth_step(sl->cos_outer, sl->cos_inner, dot(w, sl->direction));
  const auto& a = std::get<AreaLight>(l);
  return dot(n_light, w) > 0 ? a.radiance : Vec3f(0.0f);
}

std::optional<LightLeSample> sample_le(const Scene& scene, uint32_t light, Vec2f u1, Vec2f u2) {
  const Light& l = scene.lights[light];
  if (is_infinite_light(l)) return std::nullopt;  // lights at infinity: sample_infinite_le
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
