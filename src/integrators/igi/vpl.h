// Virtual point lights for Instant Global Illumination (Keller 1997; Wald et al. 2002), placed as Wald,
// Benthin & Slusallek 2003 (sec. 5.4) place them so that they stay put from frame to frame:
//
//  1. Counts first. The budget of light paths is dealt out over clusters of lights (a cluster is one
//     light, or a subtree of the light BVH when lights outnumber paths) over all interleave sets
//     together, by per-light dithered rounding (each count differs from its ideal share by less than
//     one, its expectation over the seed is the ideal share exactly, and it moves only with its own
//     share) or by the paper's error diffusion (systematic sampling: the counts sum exactly to the
//     budget, but a change anywhere shifts the counts after it).
//  2. Then the paths. Path k of cluster c draws every random number from a seed unique to (c, k), so a
//     cluster whose count goes from n to m keeps its first min(n, m) paths, whatever happens to the
//     others; path k goes to interleave set (h_c + k) mod K with h_c hashed from c.
//
// Each path starts on a light (its first VPL carries the light's direct illumination, so point, spot
// and area lights are all handled by VPLs; for the sun and the sky it is a direction towards them, or
// a point on a window portal, lights/emission.h's sample_infinite_le), then bounces with BSDF sampling and Russian roulette; every
// non-specular hit leaves a VPL. With a direct budget (VplSettings::direct) the light VPLs are dealt
// apart, by their own counts, and the paths leave VPLs from their first bounce on. Weights keep the estimator unbiased (docs/IGI.md): a path of light l
// in cluster c counts K / (n_c P(l | c)) when the cluster's ideal count B P_c is at least one (n_c is
// then never zero), and K / (B P_c P(l | c)) = K / (B p_l) otherwise.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "core/enum_names.h"
#include "core/math.h"
#include "materials/bsdf.h"
#include "scene/scene.h"

namespace candela {

class Accel;

struct Vpl {
  Vec3f p;                // position (on the light for generation 0)
  Vec3f n;                // geometric normal: the light's front face (zero for point and spot lights), or the surface's
  Vec3f ns;               // surface VPLs: shading normal
  Vec3f wi;               // surface VPLs: unit direction towards where the light came from
  Vec3f alpha;            // unweighted power: 1 / pdf_pos on a light; the path throughput (W per RGB unit) on a surface
  float weight = 0;       // selection weight of its path (see the top of this file)
  uint32_t light = 0;     // the light its path started on
  uint32_t cluster = 0;   // the cluster and the index of its path in that cluster
  uint32_t path = 0;
  uint8_t generation = 0;  // 0: on the light; g: after g bounces
  bool direct = false;     // a light VPL of the direct budget (VplSettings::direct): `path` is its index there
  // Generation 0 of a light at infinity (sun, sky): a direction towards it (wi), or a point p on portal
  // `portal` (at_portal) through which it is seen; shaded by igi.cpp with infinite_le_pdf_at.
  bool infinite = false, at_portal = false;
  uint32_t portal = 0;
  std::optional<BSDF> bsdf;  // surface VPLs: the BSDF at the vertex

  bool on_light() const { return generation == 0; }
};

// Radiant intensity (W/sr per RGB unit, weight included) the VPL sends in unit direction w (away from
// it): the light's emission (area lights: radiance times area times the cosine, front side only), or
// the surface's BSDF towards w times the cosine at the VPL.
Vec3f vpl_intensity(const Scene& scene, const Vpl& vpl, const Vec3f& w);

// Groups of lights that share VPL paths: cluster c holds lights[first[c] .. first[c + 1]).
struct LightClusters {
  std::vector<uint32_t> first{0};
  std::vector<uint32_t> lights;
  size_t size() const { return first.size() - 1; }
  std::span<const uint32_t> cluster(size_t c) const { return {lights.data() + first[c], first[c + 1] - first[c]}; }
  // Cluster of every light (the inverse map).
  std::vector<uint32_t> cluster_of(size_t light_count) const;
};

// One cluster per light.
LightClusters per_light_clusters(size_t light_count);
// About `count` clusters from a cut of the light BVH built over the lights' power: nodes are split,
// largest box diagonal first, until the cut has `count` nodes or only leaves. Fixed for a scene, so
// clusters do not change when the light PDF does. Lights with no power get singleton clusters.
LightClusters bvh_cut_clusters(const Scene& scene, size_t count);

// Systematic sampling of `budget` items over the weights p (normalised inside) with offset u in [0, 1):
// count_i = floor(C_i + u) - floor(C_{i-1} + u), C_i = budget * (p_0 + ... + p_i) / sum(p). The counts
// sum to `budget` exactly and |count_i - budget * p_i / sum(p)| < 1.
std::vector<uint32_t> error_diffused_counts(std::span<const double> p, uint32_t budget, double u);

// Per-light dithered rounding (the default; docs/IGI.md). Every light with x_i = budget * p_i / sum(p)
// > 0 gets count_i = floor(x_i + u_i) with u_i in [0, 1) hashed from (seed, i): its count changes only
// when its own share crosses its own threshold, never when another light's does (as in error diffusion,
// where every later count can shift). A light below one path thus gets one with probability exactly
// x_i, and |count_i - x_i| < 1; a light with x_i >= 1 never gets 0. No count is moved to make the sum
// exact: it is `budget` in expectation, within about the square root of the small lights' total.
// Hysteresis: given the previous frame's counts (same size), a light with x_i >= 1 whose previous
// count is still floor(x_i) or ceil(x_i) keeps it, so the noise of the estimate does not flip counts
// back and forth across a threshold. `as_is`: x_i = budget * p_i, without normalising p.
std::vector<uint32_t> dithered_counts(std::span<const double> p, uint32_t budget, uint64_t seed,
                                      std::span<const uint32_t> previous = {}, bool as_is = false);

// How light paths are dealt to the lights (--vpl-counts): dithered_counts (stable), or error diffusion
// (as the paper).
enum class VplCounts { Dithered, ErrorDiffusion };
template <>
struct EnumNames<VplCounts> {
  static constexpr std::array<EnumName<VplCounts>, 2> table{
      {{VplCounts::Dithered, "dither"}, {VplCounts::ErrorDiffusion, "diffusion"}}};
};

struct VplSettings {
  VplCounts counts = VplCounts::Dithered;
  uint32_t paths = 64;      // light paths per frame, over all interleave sets
  int sets = 9;             // interleave sets (N x M)
  int max_depth = 5;        // as pbrt-v4's maxdepth: VPLs of generation g light points g + 1 bounces from them
  uint64_t seed = 0;
  uint32_t refinement = 0;  // 0: the stable VPLs; r > 0: fresh, independent ones (refinement frames)
  std::span<const uint32_t> previous_counts;  // per cluster, the last frame's (empty: none; dithered counts only)
  std::vector<float> portal_pmf;  // how the sun's and the sky's paths choose their portal (emission.h; empty: by area)
  // Dithered counts: `p` is used as it is, not normalised (ideal counts B p_c), so that one light's
  // share does not move another's count through the normalisation. The weights follow the same p, so
  // the estimator stays unbiased whatever p sums to (about one: the paths then total about B).
  bool p_as_is = false;
  // The direct budget (0: off, each path's first VPL carries its light's direct illumination). With
  // `direct` > 0 the light VPLs are dealt on their own: `direct` of them over the clusters by
  // `direct_p` (per light, as p; counted as the paths are, with direct_previous_counts), each only a
  // point on its light (no ray), and the paths leave VPLs from their first bounce on. Light VPLs are
  // cheap to place but cost a shadow ray per pixel of their set like any other, so a budget above the
  // paths' gives every light that matters its direct light in every frame (soda's corridor: 60 active
  // lights for 32 paths, the far lamps a chance of 0.1-0.3 of a path each, the far end black).
  uint32_t direct = 0;
  std::span<const double> direct_p;
  // Each path the counts deal is traced as this many paths of 1/copies its weight (--vpl-accept's
  // candidates): the counts, and so the lights' paths from frame to frame, move as with one copy.
  // previous_counts and VplFrame::cluster_paths count the traced paths (copies times the dealt).
  uint32_t copies = 1;
  std::span<const uint32_t> direct_previous_counts;
};

struct VplFrame {
  std::vector<std::vector<Vpl>> sets;    // per interleave set, in (cluster, path, generation) order, the
                                         // direct budget's light VPLs after the paths
  std::vector<uint32_t> cluster_paths;   // per cluster: paths this frame
  std::vector<uint32_t> light_paths;     // per light: paths started on it this frame
  std::vector<uint32_t> cluster_direct;  // with a direct budget: per cluster, its light VPLs this frame
  std::vector<uint32_t> light_direct;    // and per light (empty without)
  // Per cluster and path: the light it started on (for the share of paths kept from frame to frame).
  std::vector<std::vector<uint32_t>> path_lights;
  size_t vpl_count = 0;
  uint64_t rays = 0;  // emission and bounce rays traced
  std::vector<float> portal_pmf;  // VplSettings::portal_pmf: what the sky's generation-0 VPLs are weighted by
};

// Places the frame's VPLs: counts over `clusters` from the light distribution `p` (per light,
// normalised inside; lights with p = 0 get no paths), then the paths, in parallel. Inside a cluster a
// path picks its light in proportion to `within` (empty: p); lights with p = 0 are never picked.
// Deterministic.
VplFrame generate_vpls(const Scene& scene, const Accel& accel, const LightClusters& clusters, std::span<const double> p,
                       const VplSettings& settings, std::span<const double> within = {});

}  // namespace candela
