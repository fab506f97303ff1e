#include "lights/lightbvh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "lights/lightsamplers.h"

namespace candela {

namespace {

inline float safe_acos(float x) { return std::acos(clamp(x, -1.0f, 1.0f)); }
inline float safe_asin(float x) { return std::asin(clamp(x, -1.0f, 1.0f)); }

// cos(max(0, theta_a - theta_b)) and sin(max(0, theta_a - theta_b)) from the sines and cosines of the
// two angles, both in [0, pi] (pbrt-v4 LightBounds::Importance, cosSubClamped / sinSubClamped).
inline float cos_sub_clamped(float sin_a, float cos_a, float sin_b, float cos_b) {
  if (cos_a > cos_b) return 1.0f;
  return cos_a * cos_b + sin_a * sin_b;
}
inline float sin_sub_clamped(float sin_a, float cos_a, float sin_b, float cos_b) {
  if (cos_a > cos_b) return 0.0f;
  return sin_a * cos_b - cos_a * sin_b;
}

// Rotates the unit vector v about the unit axis k by `angle` radians (Rodrigues' formula).
Vec3f rotate(const Vec3f& v, const Vec3f& k, float angle) {
  float c = std::cos(angle), s = std::sin(angle);
  return v * c + cross(k, v) * s + k * (dot(k, v) * (1 - c));
}

float surface_area(const Bounds3f& b) {
  Vec3f d = b.diagonal();
  return 2 * (d.x * d.y + d.y * d.z + d.z * d.x);
}

// Probability of taking the child of importance `mine` at a node whose other child has importance
// `other` (both finite, >= 0, not both 0). sample() and pmf() both use exactly this expression, so the
// pmf a sample carries equals pmf() bit for bit.
inline float child_probability(float mine, float other) {
  return float(double(mine) / (double(mine) + double(other)));
}

}  // namespace

// ---- Cones of directions ----

float angle_between(const Vec3f& a, const Vec3f& b) {
  // 2 asin(|a - b| / 2) is accurate where acos(dot) is not (pbrt-v4 AngleBetween).
  if (dot(a, b) < 0) return kPi - 2 * safe_asin(length(a + b) / 2);
  return 2 * safe_asin(length(b - a) / 2);
}

DirectionCone cone_union(const DirectionCone& a, const DirectionCone& b) {
  // One cone empty, or one the whole sphere
  if (a.empty()) return b;
  if (b.empty()) return a;
  if (a.cos_theta <= -1 || b.cos_theta <= -1) return DirectionCone::entire_sphere();

  // One cone inside the other
  const float theta_a = safe_acos(a.cos_theta), theta_b = safe_acos(b.cos_theta);
  const float theta_d = angle_between(a.w, b.w);
  if (std::min(theta_d + theta_b, kPi) <= theta_a) return a;
  if (std::min(theta_d + theta_a, kPi) <= theta_b) return b;

  // Spread of the merged cone: it reaches from a's far edge to b's far edge
  const float theta_o = (theta_a + theta_d + theta_b) / 2;
  if (theta_o >= kPi) return DirectionCone::entire_sphere();

  // Axis: a.w rotated towards b.w by theta_o - theta_a. pbrt-v4 gives up (whole sphere) when the axes
  // are antiparallel; any axis perpendicular to a.w is a valid rotation axis then.
  Vec3f k = cross(a.w, b.w);
  float k2 = length_squared(k);
  k = k2 > 0 ? k / std::sqrt(k2) : Frame(a.w).s;
  Vec3f w = normalize(rotate(a.w, k, theta_o - theta_a));
  return {w, std::cos(theta_o)};
}

DirectionCone bound_subtended_directions(const Bounds3f& b, const Vec3f& p) {
  // Bounding sphere of the box (pbrt-v4 Bounds3::BoundingSphere)
  const Vec3f center = b.center();
  const float radius2 = b.contains(center) ? length_squared(b.hi - center) : 0.0f;
  const float dist2 = length_squared(p - center);
  if (dist2 < radius2 || !(dist2 > 0)) return DirectionCone::entire_sphere();
  const float sin2_max = radius2 / dist2;
  return {(center - p) / std::sqrt(dist2), safe_sqrt(1 - sin2_max)};
}

// ---- Emission bounds ----

float LightBounds::importance(const Vec3f& p, const Vec3f& n) const {
  // Clamped squared distance to the box centre (pbrt-v4: d^2 >= |diagonal| / 2)
  const Vec3f pc = centroid();
  const Vec3f d = p - pc;
  const float dist2 = length_squared(d);
  const float d2 = std::max(dist2, 0.5f * length(bounds.diagonal()));
  if (!(d2 > 0)) return 0.0f;  // a point-like box at p itself: no direction to speak of

  // theta_w: angle between w and the direction from the centre to p
  const Vec3f wi = dist2 > 0 ? d / std::sqrt(dist2) : Vec3f(0, 0, 1);  // any wi when theta_b = pi
  float cos_w = dot(w, wi);
  if (two_sided) cos_w = std::abs(cos_w);
  const float sin_w = safe_sqrt(1 - sqr(cos_w));

  // theta_b: half-angle of the cone from p bounding the box
  float cos_b = -1, sin_b = 0;
  {
    const float radius2 = bounds.contains(pc) ? length_squared(bounds.hi - pc) : 0.0f;
    if (!(dist2 < radius2)) {
      const float sin2_b = std::min(radius2 / dist2, 1.0f);
      cos_b = std::sqrt(1 - sin2_b);
      sin_b = std::sqrt(sin2_b);
    }
  }

  // theta' = max(0, theta_w - theta_o - theta_b); nothing arrives when theta' > theta_e. pbrt-v4 also
  // rejects theta' == theta_e, which for a hard-edged spot (theta_e = 0) rejects the inside of its cone.
  const float sin_o = safe_sqrt(1 - sqr(cos_theta_o));
  const float cos_x = cos_sub_clamped(sin_w, cos_w, sin_o, cos_theta_o);
  const float sin_x = sin_sub_clamped(sin_w, cos_w, sin_o, cos_theta_o);
  const float cos_p = cos_sub_clamped(sin_x, cos_x, sin_b, cos_b);
  if (cos_p < cos_theta_e) return 0.0f;

  // Power, emitter cosine and inverse squared distance
  float result = phi * cos_p / d2;

  // Receiver cosine, bounded from above over the box: cos(max(0, theta_i - theta_b))
  if (!is_black(n)) {
    const float cos_i = absdot(wi, n);
    const float sin_i = safe_sqrt(1 - sqr(cos_i));
    result *= cos_sub_clamped(sin_i, cos_i, sin_b, cos_b);
  }
  // NaN (from NaN input) becomes 0, overflow the largest float: callers can add two importances.
  return result > 0 ? std::min(result, std::numeric_limits<float>::max()) : 0.0f;
}

float LightBounds::importance_bound(const Vec3f& c, float r, bool* ball_clamped) const {
  if (ball_clamped) *ball_clamped = false;
  if (!(phi > 0)) return 0.0f;
  const Vec3f pc = centroid();
  const float dist = length(c - pc);
  r = std::max(r, 0.0f);
  // The nearest squared distance over the ball, clamped as importance() clamps it, and by (r / 2)^2
  const float near = std::max(dist - r, 0.0f);
  const float d2 = std::max({sqr(near), 0.5f * length(bounds.diagonal()), sqr(r / 2)});
  if (!(d2 > 0) || !std::isfinite(dist)) return 0.0f;
  if (ball_clamped) *ball_clamped = sqr(r / 2) > std::max(sqr(near), 0.5f * length(bounds.diagonal()));

  // theta' bounded from below: theta_w at the centre, less the angle the ball subtends from the box
  // centre, less theta_o and the widest theta_b over the ball (seen from its nearest point)
  const float radius_b = bounds.contains(pc) ? length(bounds.hi - pc) : 0.0f;
  float theta_p = 0;
  if (dist > r + radius_b) {
    const Vec3f wi = (c - pc) / dist;
    float cos_w = dot(w, wi);
    if (two_sided) cos_w = std::abs(cos_w);
    const float theta_w = safe_acos(cos_w);
    const float theta_ball = safe_asin(r / dist);
    const float theta_b = safe_asin(radius_b / (dist - r));
    theta_p = std::max(0.0f, theta_w - theta_ball - safe_acos(cos_theta_o) - theta_b);
  }
  const float cos_p = std::cos(theta_p);
  // The same test as importance(), on the smallest angle: if it fails here it fails everywhere
  if (cos_p < cos_theta_e) return 0.0f;
  const float result = phi * cos_p / d2;
  return result > 0 ? std::min(result, std::numeric_limits<float>::max()) : 0.0f;
}

LightBounds light_bounds_union(const LightBounds& a, const LightBounds& b) {
  if (a.phi == 0) return b;
  if (b.phi == 0) return a;
  const DirectionCone cone = cone_union({a.w, a.cos_theta_o}, {b.w, b.cos_theta_o});
  LightBounds r;
  r.bounds = a.bounds;
  r.bounds.extend(b.bounds);
  r.w = cone.w;
  r.phi = a.phi + b.phi;
  r.cos_theta_o = cone.cos_theta;
  // The larger theta_e: cosine decreases on [0, pi]
  r.cos_theta_e = std::min(a.cos_theta_e, b.cos_theta_e);
  r.two_sided = a.two_sided || b.two_sided;
  return r;
}

LightBounds light_bounds(const Scene& scene, uint32_t light, float phi) {
  LightBounds lb;
  lb.phi = phi;
  const Light& l = scene.lights[light];
  if (is_infinite_light(l)) {  // nothing bounds it: an empty bounds (the tree keeps these lights apart)
    lb.phi = 0;
    return lb;
  }
  if (const auto* pl = std::get_if<PointLight>(&l)) {
    // All directions: theta_o = pi, theta_e = pi / 2 (pbrt-v4 PointLight::Bounds)
    lb.bounds.extend(pl->position);
    lb.cos_theta_o = -1;
    lb.cos_theta_e = 0;
  } else if (const auto* sl = std::get_if<SpotLight>(&l)) {
    // Full intensity inside theta_inner, falling to zero at theta_outer (pbrt-v4 SpotLight::Bounds)
    lb.bounds.extend(sl->position);
    const float theta_inner = safe_acos(sl->cos_inner), theta_outer = safe_acos(sl->cos_outer);
    if (theta_outer >= theta_inner) {
      lb.w = sl->direction;
      lb.cos_theta_o = sl->cos_inner;
      lb.cos_theta_e = std::cos(theta_outer - theta_inner);
    } else {  // inverted cone angles: bound it like a point light
      lb.cos_theta_o = -1;
      lb.cos_theta_e = 0;
    }
  } else {
    // Area light: its triangles' vertices and the union of their front-face normals
    const auto& a = std::get<AreaLight>(l);
    const Mesh& mesh = scene.meshes[a.mesh];
    DirectionCone normals;
    for (uint32_t k = 0; k < a.count; ++k) {
      const uint32_t tri = scene.area_triangles[a.first + k];
      const Vec3f p0 = triangle_vertex(mesh, tri, 0), p1 = triangle_vertex(mesh, tri, 1),
                  p2 = triangle_vertex(mesh, tri, 2);
      lb.bounds.extend(p0);
      lb.bounds.extend(p1);
      lb.bounds.extend(p2);
      const Vec3f ng = cross(p1 - p0, p2 - p0);
      const float len2 = length_squared(ng);
      if (len2 > 0 && std::isfinite(len2)) normals = cone_union(normals, {ng / std::sqrt(len2), 1.0f});
    }
    if (normals.empty()) normals = DirectionCone::entire_sphere();
    lb.w = normals.w;
    lb.cos_theta_o = normals.cos_theta;
    lb.cos_theta_e = 0;
  }
  return lb;
}

// ---- Building the tree ----

namespace {

constexpr int kBuckets = 12;

struct BuildLight {
  LightBounds lb;
  Vec3f centroid;
  uint32_t light;
};

// Direction-bounds measure M_Omega times phi times surface area: pbrt-v4's
// BVHLightSampler::EvaluateCost without the aspect-ratio factor Kr (applied by the caller).
// M_Omega = 2 pi (1 - cos theta_o) + pi / 2 (2 theta_w sin theta_o - cos(theta_o - 2 theta_w)
//           - 2 theta_o sin theta_o + cos theta_o), theta_w = min(theta_o + theta_e, pi)
// (the solid angle of the normal cone plus the cosine-weighted band of width theta_e around it).
float bounds_cost(const LightBounds& b) {
  if (b.phi == 0) return 0.0f;
  const float theta_o = safe_acos(b.cos_theta_o), theta_e = safe_acos(b.cos_theta_e);
  const float theta_w = std::min(theta_o + theta_e, kPi);
  const float sin_o = safe_sqrt(1 - sqr(b.cos_theta_o));
  const float m_omega = 2 * kPi * (1 - b.cos_theta_o) +
                        kPi / 2 *
                            (2 * theta_w * sin_o - std::cos(theta_o - 2 * theta_w) - 2 * theta_o * sin_o +
                             b.cos_theta_o);
  return b.phi * m_omega * surface_area(b.bounds);
}

inline int bucket_of(const Vec3f& c, const Bounds3f& centroids, int dim) {
  const float t = (c[dim] - centroids.lo[dim]) / (centroids.hi[dim] - centroids.lo[dim]);
  return clamp(int(float(kBuckets) * t), 0, kBuckets - 1);
}

class TreeBuilder {
 public:
  TreeBuilder(std::vector<BuildLight>& items, std::vector<LightBVHNode>& nodes, std::vector<uint32_t>& leaf,
              std::vector<uint64_t>& trail)
      : items_(items), nodes_(nodes), leaf_(leaf), trail_(trail) {
    // Leaves must sit at depth <= 63 so that a trail fits 64 bits. Below max_sah_depth_ the split is
    // the median, which adds at most ceil(log2 n) levels.
    int log2n = 0;
    while ((size_t(1) << log2n) < items.size()) ++log2n;
    max_sah_depth_ = 63 - log2n;
  }

  // Builds the subtree over items[start, end) at nodes_.size(); returns its bounds.
  LightBounds build(size_t start, size_t end, uint64_t trail, int depth) {
    const uint32_t index = uint32_t(nodes_.size());
    if (end - start == 1) {
      const BuildLight& item = items_[start];
      nodes_.push_back({item.lb, item.light | LightBVHNode::kLeafBit});
      leaf_[item.light] = index;
      trail_[item.light] = trail;
      return item.lb;
    }
    const size_t mid = split(start, end, depth);
    nodes_.emplace_back();  // filled in once both children are built
    const LightBounds b0 = build(start, mid, trail, depth + 1);
    const uint32_t second = uint32_t(nodes_.size());
    const LightBounds b1 = build(mid, end, trail | (uint64_t(1) << depth), depth + 1);
    const LightBounds lb = light_bounds_union(b0, b1);
    nodes_[index] = {lb, second};
    return lb;
  }

 private:
  // Partitions items[start, end) (at least two) and returns the first index of the second part.
  size_t split(size_t start, size_t end, int depth) {
    Bounds3f bounds, centroids;
    for (size_t i = start; i < end; ++i) {
      bounds.extend(items_[i].lb.bounds);
      centroids.extend(items_[i].centroid);
    }

    // pbrt-v4's cost model: for each axis, bucket the centroids into 12 buckets and evaluate the split
    // after each bucket by cost(below) + cost(above), times Kr = (longest box side) / (side along the
    // axis), which discourages thin slabs. Unlike pbrt-v4, every bucket boundary is a candidate
    // (pbrt skips the first) and splits with an empty side are skipped.
    if (depth < max_sah_depth_) {
      const Vec3f diag = bounds.diagonal();
      float best_cost = kInfinity;
      int best_dim = -1, best_bucket = -1;
      for (int dim = 0; dim < 3; ++dim) {
        if (!(centroids.hi[dim] > centroids.lo[dim])) continue;
        std::array<LightBounds, kBuckets> bucket{};
        std::array<size_t, kBuckets> count{};
        for (size_t i = start; i < end; ++i) {
          const int b = bucket_of(items_[i].centroid, centroids, dim);
          bucket[size_t(b)] = light_bounds_union(bucket[size_t(b)], items_[i].lb);
          ++count[size_t(b)];
        }
        // Costs of everything above each boundary, swept from the top
        std::array<float, kBuckets> above_cost{};
        std::array<size_t, kBuckets> above_count{};
        {
          LightBounds above;
          size_t n = 0;
          for (int b = kBuckets - 1; b >= 1; --b) {
            above = light_bounds_union(above, bucket[size_t(b)]);
            n += count[size_t(b)];
            above_cost[size_t(b)] = bounds_cost(above);
            above_count[size_t(b)] = n;
          }
        }
        const float kr = max_component(diag) / diag[dim];
        LightBounds below;
        size_t below_count = 0;
        for (int b = 0; b < kBuckets - 1; ++b) {
          below = light_bounds_union(below, bucket[size_t(b)]);
          below_count += count[size_t(b)];
          if (below_count == 0 || above_count[size_t(b) + 1] == 0) continue;
          const float cost = kr * (bounds_cost(below) + above_cost[size_t(b) + 1]);
          if (cost > 0 && cost < best_cost) {
            best_cost = cost;
            best_dim = dim;
            best_bucket = b;
          }
        }
      }
      if (best_dim >= 0) {
        auto* first = items_.data() + start;
        auto* pmid = std::partition(first, items_.data() + end, [&](const BuildLight& item) {
          return bucket_of(item.centroid, centroids, best_dim) <= best_bucket;
        });
        const size_t mid = size_t(pmid - items_.data());
        if (mid > start && mid < end) return mid;
      }
    }

    // No useful split (all boxes flat or collinear, cost 0, or the depth budget spent): the median
    // along the widest centroid extent. pbrt-v4 halves the range in whatever order it is in.
    const Vec3f extent = centroids.diagonal();
    const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
    const size_t mid = (start + end) / 2;
    std::nth_element(items_.begin() + std::ptrdiff_t(start), items_.begin() + std::ptrdiff_t(mid),
                     items_.begin() + std::ptrdiff_t(end), [axis](const BuildLight& a, const BuildLight& b) {
                       return a.centroid[axis] < b.centroid[axis];
                     });
    return mid;
  }

  std::vector<BuildLight>& items_;
  std::vector<LightBVHNode>& nodes_;
  std::vector<uint32_t>& leaf_;
  std::vector<uint64_t>& trail_;
  int max_sah_depth_ = 0;
};

}  // namespace

BVHLightSampler::BVHLightSampler(const Scene& scene, std::span<const float> weights) {
  const size_t n = scene.lights.size();
  CANDELA_CHECK(weights.empty() || weights.size() == n);
  CANDELA_CHECK(n < size_t(LightBVHNode::kLeafBit));

  // phi per light: the weight when given, else the emitted power; lights without power stay out.
  // Scaled to sum 1 (the distributions do not depend on the scale; this keeps costs in float range).
  std::vector<float> phi(n, 0.0f);
  double total = 0;
  for (size_t i = 0; i < n; ++i) {
    const float power = light_power(scene, scene.lights[i]);
    float v = power;
    if (!weights.empty()) {
      CANDELA_CHECK(std::isfinite(weights[i]) && weights[i] >= 0);
      v = power > 0 ? weights[i] : 0.0f;
    }
    phi[i] = v > 0 && std::isfinite(v) ? v : 0.0f;
    total += double(phi[i]);
  }
  leaf_.assign(n, kNoNode);
  trail_.assign(n, 0);
  if (!(total > 0)) return;
  for (float& v : phi) v = float(double(v) / total);
  emitters_ = AliasTable(phi);

  std::vector<BuildLight> items;
  items.reserve(n);
  for (uint32_t i = 0; i < n; ++i) {
    if (!(phi[i] > 0)) continue;
    if (is_infinite_light(scene.lights[i])) {  // kept apart, as pbrt-v4 does
      infinite_.push_back(i);
      continue;
    }
    LightBounds lb = light_bounds(scene, i, phi[i]);
    items.push_back({lb, lb.centroid(), i});
  }
  if (items.empty()) return;
  nodes_.reserve(2 * items.size() - 1);
  TreeBuilder(items, nodes_, leaf_, trail_).build(0, items.size(), 0, 0);

  // Subtree ends and depths (depth first: a subtree is the index range [node, end))
  end_.assign(nodes_.size(), 0);
  depth_.assign(nodes_.size(), 0);
  for (size_t i = nodes_.size(); i-- > 0;)
    end_[i] = nodes_[i].is_leaf() ? uint32_t(i + 1) : end_[nodes_[i].second_child()];
  for (size_t i = 0; i < nodes_.size(); ++i)
    if (!nodes_[i].is_leaf()) depth_[i + 1] = depth_[nodes_[i].second_child()] = uint8_t(depth_[i] + 1);
}

float BVHLightSampler::infinite_share() const {
  return infinite_.empty() ? 0.0f : float(infinite_.size()) / float(infinite_.size() + (nodes_.empty() ? 0 : 1));
}

bool BVHLightSampler::is_infinite(uint32_t light) const {
  return std::binary_search(infinite_.begin(), infinite_.end(), light);
}

std::optional<SampledLight> BVHLightSampler::sample_infinite(float u) const {
  if (infinite_.empty()) return std::nullopt;
  const size_t k = std::min(size_t(u * float(infinite_.size())), infinite_.size() - 1);
  return SampledLight{infinite_[k], 1.0f / float(infinite_.size())};
}

std::optional<SampledLight> BVHLightSampler::sample(float u, const LightSampleContext& ctx) const {
  const float p_inf = infinite_share();
  if (p_inf == 0) return sample_below(0, u, ctx);
  if (u < p_inf) {
    auto s = sample_infinite(std::min(u / p_inf, kOneMinusEpsilon));
    if (s) s->pmf *= p_inf;
    return s;
  }
  auto s = sample_below(0, std::min((u - p_inf) / (1 - p_inf), kOneMinusEpsilon), ctx);
  if (s) s->pmf *= 1 - p_inf;
  return s;
}

float BVHLightSampler::pmf(const LightSampleContext& ctx, uint32_t light) const {
  const float p_inf = infinite_share();
  if (p_inf == 0) return pmf_below(0, ctx, light);
  if (is_infinite(light)) return p_inf / float(infinite_.size());
  return (1 - p_inf) * pmf_below(0, ctx, light);
}

std::optional<SampledLight> BVHLightSampler::sample_below(uint32_t index, float u, const LightSampleContext& ctx) const {
  if (index >= nodes_.size() || !(nodes_[index].bounds.importance(ctx.p, ctx.n) > 0)) return std::nullopt;

  // Descend, choosing each child in proportion to its importance and remapping u to [0, 1) within the
  // chosen child's share (pbrt-v4 BVHLightSampler::Sample).
  float pmf = 1;
  for (;;) {
    const LightBVHNode& node = nodes_[index];
    if (node.is_leaf()) return SampledLight{node.light(), pmf};
    const uint32_t c0 = index + 1, c1 = node.second_child();
    const float i0 = nodes_[c0].bounds.importance(ctx.p, ctx.n);
    const float i1 = nodes_[c1].bounds.importance(ctx.p, ctx.n);
    if (!(i0 > 0) && !(i1 > 0)) return std::nullopt;  // every light below faces away
    const float p0 = child_probability(i0, i1);
    if (u < p0) {
      u = std::min(u / p0, kOneMinusEpsilon);
      pmf *= p0;
      index = c0;
    } else {
      u = std::min((u - p0) / (1 - p0), kOneMinusEpsilon);
      pmf *= child_probability(i1, i0);
      index = c1;
    }
  }
}

float BVHLightSampler::pmf_below(uint32_t index, const LightSampleContext& ctx, uint32_t light) const {
  if (light >= leaf_.size() || leaf_[light] == kNoNode || index >= nodes_.size()) return 0.0f;
  const uint32_t leaf = leaf_[light];
  if (leaf < index || leaf >= end_[index]) return 0.0f;  // not below this node
  if (!(nodes_[leaf].bounds.importance(ctx.p, ctx.n) > 0)) return 0.0f;
  if (!(nodes_[index].bounds.importance(ctx.p, ctx.n) > 0)) return 0.0f;

  // Replay the descent along the light's bit trail (pbrt-v4 BVHLightSampler::PMF), from this node's depth
  uint64_t trail = trail_[light] >> depth_[index];
  float pmf = 1;
  while (!nodes_[index].is_leaf()) {
    const uint32_t c0 = index + 1, c1 = nodes_[index].second_child();
    const float i0 = nodes_[c0].bounds.importance(ctx.p, ctx.n);
    const float i1 = nodes_[c1].bounds.importance(ctx.p, ctx.n);
    const bool second = (trail & 1) != 0;
    const float mine = second ? i1 : i0, other = second ? i0 : i1;
    if (!(mine > 0)) return 0.0f;
    pmf *= child_probability(mine, other);
    index = second ? c1 : c0;
    trail >>= 1;
  }
  CANDELA_DCHECK(nodes_[index].light() == light);
  return pmf;
}

std::vector<BVHLightSampler::CutNode> BVHLightSampler::cut(const Vec3f& c, float r, uint32_t max_nodes) const {
  std::vector<CutNode> out;
  if (nodes_.empty() || max_nodes == 0) return out;
  // A max-heap of nodes by weight: split the heaviest interior node while the cut has room
  auto lighter = [](const CutNode& a, const CutNode& b) { return a.weight != b.weight ? a.weight < b.weight : a.node > b.node; };
  std::vector<CutNode> heap, leaves;
  bool near = false;
  if (const float w0 = nodes_[0].bounds.importance_bound(c, r, &near); w0 > 0) heap.push_back({0, w0, near});
  while (!heap.empty() && heap.size() + leaves.size() < max_nodes) {
    std::pop_heap(heap.begin(), heap.end(), lighter);
    const CutNode top = heap.back();
    heap.pop_back();
    if (nodes_[top.node].is_leaf()) {
      leaves.push_back(top);
      continue;
    }
    for (const uint32_t child : {top.node + 1, nodes_[top.node].second_child()})
      if (const float w = nodes_[child].bounds.importance_bound(c, r, &near); w > 0) {
        heap.push_back({child, w, near});
        std::push_heap(heap.begin(), heap.end(), lighter);
      }
  }
  out = std::move(leaves);
  out.insert(out.end(), heap.begin(), heap.end());
  std::sort(out.begin(), out.end(), [](const CutNode& a, const CutNode& b) { return a.node < b.node; });
  return out;
}

int64_t BVHLightSampler::cut_position(std::span<const uint32_t> cut_nodes, uint32_t light) const {
  if (light >= leaf_.size() || leaf_[light] == kNoNode) return -1;
  const uint32_t leaf = leaf_[light];
  // The last cut node at or before the leaf in depth-first order holds it, if its subtree reaches it
  auto it = std::upper_bound(cut_nodes.begin(), cut_nodes.end(), leaf);
  if (it == cut_nodes.begin()) return -1;
  --it;
  return leaf < end_[*it] ? int64_t(it - cut_nodes.begin()) : -1;
}

std::optional<SampledLight> BVHLightSampler::sample_emitter(float u) const {
  auto s = emitters_.sample(u);
  if (!s) return std::nullopt;
  return SampledLight{s->index, s->pmf};
}

float BVHLightSampler::pmf_emitter(uint32_t light) const { return emitters_.pmf(light); }

}  // namespace candela
