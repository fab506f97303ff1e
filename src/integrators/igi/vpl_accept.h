// VPLs accepted by what they contribute to the view (Georgiev & Slusallek 2010, "Simple and robust
// iterative importance sampling of virtual point lights"; docs/IGI.md). The frame traces k times the
// paths its budget asks for (each with 1/k of the weight); every VPL's contribution to a fixed set of
// the view's points is measured (shadow rays included), and a VPL is kept with probability
// a = clamp(phi / phi*, a_min / k, 1) and its weight divided by a. phi* is solved so that the kept VPLs
// number, in expectation, what the budget alone would have placed: the shading cost stays, but the
// VPLs are those the view sees. A path whose bounces all land in view, rare and bright when it is one
// of 32 (one path was 53% of a frame of soda's corridor, 2.1x the master's mean), becomes one of 32 k,
// each kept with its share of the weight.
//
// Unbiased: phi* and every a are functions of the candidate VPLs alone, and each VPL is kept on its own
// uniform number (hashed from its identity: seed, refinement, cluster, path, generation; not from its
// position), so its expectation given the candidates is the candidate itself; a >= a_min / k > 0 for
// VPLs no view point sees. Deterministic: the same pose, VPLs and settings keep the same VPLs (a still
// view stands still; every rank keeps the same).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "camera/camera.h"
#include "integrators/igi/vpl.h"
#include "materials/bsdf.h"

namespace candela {

// A point the view sees: the first non-specular surface along a camera ray (mirrors followed).
struct ViewPoint {
  Vec3f p, ng, ns, wo;
  Vec3f throughput{1.0f};  // of the mirror chain before it
  int depth = 0;           // mirror bounces before it
  std::optional<BSDF> bsdf;
};

// `count` points of the view: camera rays through a stratified grid over the film, each jittered in
// its cell from (seed, cell); at most max_depth mirror bounces. Rays that leave the scene give none.
std::vector<ViewPoint> view_points(const Scene& scene, const Accel& accel, const Camera& camera, int width, int height,
                                   int count, uint64_t seed, int max_depth);

struct AcceptSettings {
  uint32_t paths_per_path = 1;  // k: the frame traced k times the budget's paths
  // A VPL no view point sees is kept with chance min_accept / k (1: as often as the budget alone keeps
  // VPLs, 1 in k; below 1 the view's VPLs take more of the budget, and the others weigh more)
  double min_accept = 0.5;
  float clamp_distance = 0.1f;  // as the shading's (igi.h)
  int max_depth = 5;
  uint64_t seed = 0;
  uint32_t refinement = 0;
  double held_threshold = 0;  // phi* of the last frame (0: none), kept while it keeps the count within 10%
};

struct AcceptStats {
  size_t candidates = 0, kept = 0;
  uint64_t shadow_rays = 0;
  double threshold = 0;  // the phi* used (for held_threshold in the next frame)
};

// Each surface and light VPL of `frame` measured at `points`, kept or dropped as above; those of lights
// at infinity are thinned 1 in k by path, and the direct budget's light VPLs (Vpl::direct), which were
// not traced k times, kept as they are. frame.vpl_count follows.
AcceptStats accept_vpls(const Scene& scene, const Accel& accel, const std::vector<ViewPoint>& points, VplFrame& frame,
                        const AcceptSettings& s);

// The contribution (luminance, summed over points) of one VPL to the view's points, shadow rays included.
double view_contribution(const Scene& scene, const Accel& accel, const std::vector<ViewPoint>& points, const Vpl& v,
                         float clamp_distance, int max_depth, uint64_t* shadow_rays);

}  // namespace candela
