// Many-light sampling with a light BVH (Conty Estevez & Kulla 2018, "Importance Sampling of Many Lights
// with Adaptive Tree Splitting", sec. 4-5), built and traversed as pbrt-v4's BVHLightSampler does
// (pbrt-v4 lightsamplers.h/.cpp; LightBounds in lights.h/.cpp; DirectionCone in vecmath.h/.cpp;
// Pharr, Jakob & Humphreys, "Physically Based Rendering", 4th ed., sec. 12.6.3). The adaptive tree
// splitting of the paper is not used: one light is chosen per lookup.
//
// Every light is bounded by a LightBounds: a box, an orientation cone (axis w, half-angle theta_o) of
// the emitter normals, the extra angle theta_e over which each normal emits, and the emitted power phi.
// Interior nodes hold the union of their children's bounds. A lookup descends from the root choosing
// a child with probability proportional to its LightBounds::importance at the shading point; pmf()
// replays that descent along the light's bit trail.
//
// Where the descent reaches a node whose two children both have importance 0 (every light below it
// faces away from the point or is outside its cone, but their union does not), sample() returns
// nothing, as pbrt-v4 does. The pmfs then sum to one minus the probability of that event; every light
// that can illuminate the point keeps a positive pmf, so estimators stay unbiased. The event is rare
// with point and area lights (it never occurs at the points tested in the built-in scenes), takes a few
// percent of lookups with 1000 randomly aimed spots among 1000 points, and about half with only such
// spots. Removing it exactly would need a search of the sibling subtree at every level (O(depth^2) per
// lookup), which pbrt-v4 does not do.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "core/math.h"
#include "core/sampling.h"
#include "lights/lights.h"
#include "scene/scene.h"

namespace candela {

// Defined in lights/lightsamplers.h, which includes this header to hold BVHLightSampler in its variant.
struct SampledLight;

// ---- Cones of directions (pbrt-v4 DirectionCone) ----

// The unit directions d with dot(d, w) >= cos_theta. cos_theta = +infinity is the empty cone,
// cos_theta = -1 the whole sphere.
struct DirectionCone {
  Vec3f w{0, 0, 1};  // unit axis
  float cos_theta = kInfinity;
  bool empty() const { return cos_theta == kInfinity; }
  static DirectionCone entire_sphere() { return {Vec3f(0, 0, 1), -1.0f}; }
};

// Angle in [0, pi] between unit vectors a and b, accurate near 0 and pi (no acos of a dot product).
float angle_between(const Vec3f& a, const Vec3f& b);

// A cone containing both a and b (pbrt-v4 Union(DirectionCone, DirectionCone)): one of them when it
// contains the other, otherwise the cone of half-angle (theta_a + theta_d + theta_b) / 2 whose axis is
// a.w rotated towards b.w; the whole sphere when that angle reaches pi. Not associative.
DirectionCone cone_union(const DirectionCone& a, const DirectionCone& b);

// The cone of directions from p towards the bounding sphere of box b (pbrt-v4
// BoundSubtendedDirections); the whole sphere when p is inside that sphere.
DirectionCone bound_subtended_directions(const Bounds3f& b, const Vec3f& p);

// ---- Emission bounds (pbrt-v4 LightBounds) ----

struct LightBounds {
  Bounds3f bounds;         // world space, metres
  Vec3f w{0, 0, 1};        // axis of the normal cone (unit)
  float phi = 0;           // emitted power, or the weight standing in for it (any positive scale)
  float cos_theta_o = 1;   // cosine of the normal cone's half-angle
  float cos_theta_e = 1;   // cosine of the angle beyond theta_o over which the normals emit
  bool two_sided = false;  // emits along -w as well (no Candela light does; kept for the formulas)

  Vec3f centroid() const { return bounds.center(); }

  // Estimate of the light arriving at p from everything these bounds hold (pbrt-v4
  // LightBounds::Importance): phi * cos(theta') / d^2 * cos(theta'_i), where
  //   d^2 is the squared distance from p to the box centre, clamped below by half the length of the
  //     box diagonal (pbrt-v4's clamp, so points inside or near a big box do not get unbounded weight);
  //   theta' = max(0, theta_w - theta_o - theta_b) bounds from below the angle between any emitter
  //     normal and the direction to p (theta_w: angle of p seen from the box centre against w; theta_b:
  //     half-angle of the cone from p holding the box's bounding sphere); the result is 0 when
  //     cos(theta') < cos(theta_e), i.e. no normal in the cone emits towards any point of the box
  //     (pbrt-v4 tests <=, which loses hard-edged spots: theta_e = 0);
  //   theta'_i = max(0, theta_i - theta_b) bounds from below the angle between the receiver normal n
  //     and the directions towards the box (|cos|: Candela's materials are two-sided). n = zero vector:
  //     no surface, the factor is 1.
  // n is unit or zero. Returns a finite value >= 0; 0 when no light in the bounds can reach p, and for
  // a point-like box located at p itself.
  float importance(const Vec3f& p, const Vec3f& n) const;

  // An upper bound of importance(p, n) over every point p of the ball (c, r) and every receiver normal
  // n: the distance is the ball's nearest (clamped below as importance clamps it, and by (r / 2)^2,
  // without which a light inside the ball would have no finite bound), the angles widened by the
  // directions the ball subtends, the receiver cosine 1. Zero only when no point of the ball can
  // receive light from these bounds (importance is 0 there for every n). `ball_clamped`, when given, is
  // set when the (r / 2)^2 term set the distance: only then can importance inside the ball exceed the
  // bound (a light nearer to a point of the ball than r / 2).
  float importance_bound(const Vec3f& c, float r, bool* ball_clamped = nullptr) const;
};

// Bounds of both (pbrt-v4 Union(LightBounds, LightBounds)): box union, cone_union of the normal cones,
// the larger theta_e, phi summed. A bounds with phi == 0 is treated as empty.
LightBounds light_bounds_union(const LightBounds& a, const LightBounds& b);

// The LightBounds of scene.lights[light] with power `phi`:
//   point: the point, cos_theta_o = -1 (all directions), cos_theta_e = 0;
//   spot: the point, w = direction, cos_theta_o = cos_inner,
//     cos_theta_e = cos(acos(cos_outer) - acos(cos_inner)) (the smooth-step falloff ends at cos_outer);
//   lights at infinity are never bounded (the tree keeps them apart);
//   area: the box of all its triangles' vertices, the cone_union of its front-face normals
//     normalize(cross(p1 - p0, p2 - p0)) (exactly w = n, cos_theta_o = 1 for one plane),
//     cos_theta_e = 0 (one-sided, cosine emission).
LightBounds light_bounds(const Scene& scene, uint32_t light, float phi);

// One node of the tree: 56 bytes. Interior nodes are stored depth first: the first child directly
// follows its parent, the second child's index is stored.
struct LightBVHNode {
  static constexpr uint32_t kLeafBit = 1u << 31;
  LightBounds bounds;
  uint32_t bits = 0;  // kLeafBit set: a leaf holding light (bits & ~kLeafBit); else the second child

  bool is_leaf() const { return (bits & kLeafBit) != 0; }
  uint32_t light() const { return bits & ~kLeafBit; }
  uint32_t second_child() const { return bits & ~kLeafBit; }
};

// Light selection by the light BVH. Immutable after construction; safe to share between threads.
class BVHLightSampler {
 public:
  // Builds the tree over the lights of `scene`. weights: optional per-light replacement for the emitted
  // power phi (e.g. a view-importance estimate), one finite non-negative value per light; empty = use
  // light_power(scene, light). Lights with phi == 0 (or zero emitted power) are left out of the tree
  // and get pmf 0. Build: O(n log n), pbrt-v4's cost model over 12 buckets per axis.
  explicit BVHLightSampler(const Scene& scene, std::span<const float> weights = {});

  // Chooses a light for the shading point ctx (ctx.n unit or zero) with u uniform in [0, 1); the pmf
  // is discrete, the same value pmf(ctx, light) returns. Empty when no light is in the tree, when the
  // root's importance at ctx is 0, or when the descent reaches a node whose children both have
  // importance 0 (see the top of this file). Never returns a light whose own bounds have importance 0.
  std::optional<SampledLight> sample(float u, const LightSampleContext& ctx) const;

  // Probability that sample(u, ctx) with uniform u returns `light`: the product of the child choices
  // on the path from the root to its leaf. 0 for lights not in the tree, out of range, or whose bounds
  // (or any node's on that path) have importance 0 at ctx.
  float pmf(const LightSampleContext& ctx, uint32_t light) const;

  // Context-free twins, for choosing where light paths start: lights in proportion to phi (the weights
  // when given), by an alias table. Empty / 0 when no light has phi > 0.
  std::optional<SampledLight> sample_emitter(float u) const;
  float pmf_emitter(uint32_t light) const;

  // ---- Lights at infinity (distant and environment) ----
  // They are not in the tree (nothing bounds them); as pbrt-v4's BVHLightSampler does, sample() picks
  // one of them uniformly with probability infinite_share() = n / (n + 1) (n of them with phi > 0; 1
  // when the tree is empty), else descends the tree, and pmf() follows.
  float infinite_share() const;
  bool is_infinite(uint32_t light) const;  // a light at infinity with phi > 0
  // One of them, uniformly (pmf 1 / n), or empty when there is none.
  std::optional<SampledLight> sample_infinite(float u) const;

  // ---- Below a node (the light cache's per-cell cuts) ----
  // sample() and pmf() as if `node` were the root: the descent starts there, and the pmf is the
  // probability of the light given that node (pmf_below: 0 for lights outside its subtree).
  // Without lights at infinity, sample(u, ctx) is sample_below(0, u, ctx), and pmf(ctx, l) is
  // pmf_below(0, ctx, l), bit for bit.
  std::optional<SampledLight> sample_below(uint32_t node, float u, const LightSampleContext& ctx) const;
  float pmf_below(uint32_t node, const LightSampleContext& ctx, uint32_t light) const;

  // A cut of the tree for the region of the ball (c, r): at most max_nodes nodes, ascending by index,
  // whose subtrees hold between them every light that can reach the region, each weighted by its
  // importance_bound over the ball. Built by splitting the node of the largest weight first (Walter et
  // al. 2005, lightcuts, with the bound as the error), so that lights near the region end up alone and
  // far clusters stay whole. Subtrees whose bound is 0 are left out. `near`: the bound is the ball's
  // clamp, not a bound (importance_bound's ball_clamped): the node's importance at a point of the ball can
  // be larger.
  struct CutNode {
    uint32_t node;
    float weight;
    bool near = false;
  };
  std::vector<CutNode> cut(const Vec3f& c, float r, uint32_t max_nodes) const;
  // Position in `cut_nodes` (ascending node indices of a cut) of the node whose subtree holds `light`,
  // or -1 when none does.
  int64_t cut_position(std::span<const uint32_t> cut_nodes, uint32_t light) const;

  // 2 * (lights in the tree) - 1, or 0.
  size_t node_count() const { return nodes_.size(); }
  // The tree, root first (for tests and debugging).
  std::span<const LightBVHNode> nodes() const { return nodes_; }

 private:
  static constexpr uint32_t kNoNode = 0xffffffffu;

  std::vector<LightBVHNode> nodes_;
  std::vector<uint32_t> end_;    // per node: one past the last node of its subtree (depth-first layout)
  std::vector<uint8_t> depth_;   // per node: its depth (the bit of the trails it decides)
  std::vector<uint32_t> leaf_;   // per light: its leaf's node index, or kNoNode
  std::vector<uint64_t> trail_;  // per light: bit d set = take the second child at depth d
  std::vector<uint32_t> infinite_;  // the lights at infinity with phi > 0, ascending
  AliasTable emitters_;
};

}  // namespace candela
