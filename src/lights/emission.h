// Sampling rays leaving the lights (emission sampling), for light subpaths (bidirectional path tracing,
// light tracing, VPLs), and the densities of those rays.
//
// Each sample_le has a pdf_le twin taking the same light and the sampled point and direction. Densities
// are split as pbrt-v4's Light::SampleLe / PDF_Le split them (Veach 1997, sec. 10.2): pdf_pos is a density
// of the point per unit area on the light, and pdf_dir a density of the direction per unit solid angle at
// that point. Lights with a delta position (point, spot) report pdf_pos = 1: the coefficient of the delta,
// so that ratios of positional densities of the same light stay meaningful in MIS weights.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "core/math.h"
#include "scene/scene.h"

namespace candela {

struct LightLeSample {
  Vec3f o;        // ray origin: the point on the light (world space; not offset)
  Vec3f d;        // unit direction of the emitted ray
  Vec3f Le;       // emitted radiance (area) or intensity (point, spot; W/sr per RGB unit) along d
  float pdf_pos = 0;  // area density of o on the light; 1 for lights with a delta position
  float pdf_dir = 0;  // solid-angle density of d at o
  Vec3f n_light;  // unit front-face normal at o (zero for point and spot lights)
  bool delta_position = false;  // point and spot lights: o is the only point the light emits from
};

// Samples a ray leaving light `light`. u1 (uniform in [0,1)^2) chooses the point: for area lights the
// triangle by area with u1.x, whose remainder and u1.y then place the point uniformly on it (as
// sample_li does); point and spot lights ignore it. u2 chooses the direction: uniform on the sphere
// (point), uniform in the cone of half-angle acos(cos_outer) around the axis (spot, as pbrt-v4), and
// cosine-weighted on the front side (area). Empty when the light has no valid cone or area, or when
// the sampled ray carries no emission (the rim of a spot cone).
std::optional<LightLeSample> sample_le(const Scene& scene, uint32_t light, Vec2f u1, Vec2f u2);

struct LightLePdf {
  float pdf_pos = 0;  // as LightLeSample::pdf_pos
  float pdf_dir = 0;  // as LightLeSample::pdf_dir; 0 where sample_le cannot produce the direction
};

// Densities with which sample_le(light) produces a ray from point p_light (on the light; for point and
// spot lights it is ignored and must be the light's position) with front normal n_light (ignored for
// point and spot) in unit direction w. pdf_pos does not depend on w; pdf_dir is 0 behind an area light
// and outside a spot cone.
LightLePdf pdf_le(const Scene& scene, uint32_t light, const Vec3f& p_light, const Vec3f& n_light, const Vec3f& w);

// Lights at infinity (distant, environment) are not sampled by sample_le (empty for them; pdf_le and
// light_le are zero) but by sample_infinite_le below, whose rays carry their density in ray space.
// IGI's VPL paths and BDPT's light subpaths use it.

// ---- Emission from lights at infinity (IGI's light paths, BDPT's light subpaths) ----
//
// Two strategies, one sample: with probability 1 - q a direction wi from the light's own distribution
// (sample_infinite_direction: the sun's cone, the environment's map), the ray starting on a disc of the
// scene sphere's radius R beyond the sphere, facing -wi (pbrt-v4's way); with probability q (0.9 in a
// scene with portals, else 0) a point uniformly by area on the portals, the ray leaving it into the
// room: for an environment cosine-distributed about the portal's normal, for the sun along its own
// direction. Such a ray only carries light when the portal sees the sky along -d: the caller traces
// that (it has the accelerator). Le may be black (the sun behind the chosen portal, a black texel): the
// ray then carries nothing.
// How the portal strategy chooses its portal: `portal_pmf[k]` per portal (summing to one), or by area
// when empty. Any choice is unbiased (the densities below use the same one); IGI weights the portals
// near the camera (portal_pmf_near).
using PortalPmf = std::span<const float>;
// Half by area, half by each portal's solid angle's estimate A cos / d^2 from `eye` (d^2 clamped below
// by A / 4; 0 from the portal's outer side): the windows of the room the camera is in get most paths,
// every window keeps some. Empty when the scene has no portals.
std::vector<float> portal_pmf_near(const Scene& scene, const Vec3f& eye);

struct InfiniteLeSample {
  bool at_portal = false;
  uint32_t portal = 0;  // the portal, when at_portal
  Vec3f wi;             // unit direction towards the light (-d)
  Vec3f o, d;           // the emitted ray (d unit)
  Vec3f Le;             // radiance along d (delta sun: its irradiance, the delta's coefficient)
};
float infinite_portal_share(const Scene& scene, uint32_t light);
std::optional<InfiniteLeSample> sample_infinite_le(const Scene& scene, uint32_t light, Vec2f u1, Vec2f u2,
                                                   PortalPmf portal_pmf = {});

// IGI's generation-0 VPL of a light at infinity, drawn apart from its path's ray: a direction towards
// the light from its own distribution (the sun: always), or for an environment in a scene with portals,
// with probability q = 0.5, a point on a portal (chosen as the rays choose theirs), through which
// shading points on the portal's inner side see the sky. Empty when nothing was drawn (a black texel).
struct InfiniteVplSample {
  bool at_portal = false;
  uint32_t portal = 0;
  Vec3f p;   // at_portal: the point on the portal
  Vec3f wi;  // else: the unit direction towards the light
};
std::optional<InfiniteVplSample> sample_infinite_vpl(const Scene& scene, uint32_t light, Vec2f u1, Vec2f u2,
                                                     PortalPmf portal_pmf = {});

// Those samples seen from a shading point x as directions towards the light: for an environment the
// solid-angle density at x of direction wi, (1 - q)
// times its direction density plus q times, for each portal the ray x + t wi (t > 0) crosses outwards
// from its inner side, t^2 / (A_total |cos|) (with a portal_pmf: pmf_k t^2 / (A_k |cos|)) (a portal sample p reaches x as wi = (p - x) / |p - x|
// only from the portal's inner side; the density counts exactly those); for the sun its cone's density
// (both strategies draw its direction from the cone; 0 for a delta sun, whose weight is 1).
float infinite_le_pdf_at(const Scene& scene, uint32_t light, const Vec3f& x, const Vec3f& wi, PortalPmf portal_pmf = {});
// The same summed over the given portals only (ascending indices; over every portal it is the function
// above, bit for bit). With the candidates of portal_candidates below for a box holding x it is the
// same number as over all portals: the others cannot be crossed from x.
float infinite_le_pdf_at(const Scene& scene, uint32_t light, const Vec3f& x, const Vec3f& wi, PortalPmf portal_pmf,
                         std::span<const uint32_t> portals);

// The portals that some point of the box [lo, hi] could cross outwards from its inner side (as
// infinite_le_pdf_at counts crossings) along a fixed direction wi (through_point false: a map
// direction) or along the line towards point p (through_point true: a portal point, wi then unused),
// in ascending order, into `out`. A superset (the box's corners projected onto each portal's plane,
// with a margin): for IGI's tiles, whose shading points share one list per VPL instead of looping over
// every portal at every point.
void portal_candidates(const Scene& scene, const Vec3f& lo, const Vec3f& hi, bool through_point, const Vec3f& p,
                       const Vec3f& wi, std::vector<uint32_t>& out);

// The density of an emitted ray's line per unit area perpendicular to d and unit solid angle, which
// both strategies share: (1 - q) pdf_dir(-d) / (pi R^2) + q times the sum of pmf_k / A_k (1 / A_total by
// area) times, over the portals k
// the line o + t d crosses inwards at t < t_hit (t_hit: its first hit; the part before o counts too,
// since a portal ray stands for the line from the sky), of 1 / pi (an environment) or pdf_dir(-d) /
// cos_k (the sun). A delta sun's pdf_dir is the delta's coefficient 1. Light paths weight their first
// hit by Le / this (the ray's flux, unbiased for any mixture of the two).
float infinite_ray_pdf(const Scene& scene, uint32_t light, const Vec3f& o, const Vec3f& d, float t_hit,
                       PortalPmf portal_pmf = {});

// Radiance or intensity emitted by a light along unit direction w from a point with front normal
// n_light (area: its radiance on the front side, zero behind; spot: intensity times the smooth-step
// falloff; point: intensity).
Vec3f light_le(const Scene& scene, uint32_t light, const Vec3f& n_light, const Vec3f& w);

}  // namespace candela
