// The light cache's floor: the cell's cut of the light BVH at a point (lights/lightcache.h). Far nodes
// are chosen by their bounds over the cell (an alias table per cell), near nodes (lights nearer the cell
// than half its ball's radius, whose bound is only the ball's clamp) by their importance at the point;
// the probabilities are normalised at the point.
#include "lights/lightcache.h"

#include <algorithm>
#include <array>
#include <span>

#include "core/sampling.h"

namespace candela {

float LightCacheSampler::cut_pmf(int64_t ci, const LightSampleContext& ctx, uint32_t light, float below,
                                 const CutAt* given) const {
  if (!cut_floor_) return below >= 0 ? below : bvh_->pmf(ctx, light);  // the whole tree at the point
  // Lights at infinity take the share the whole tree gives them (pbrt-v4's), the cut the rest
  const float p_inf = bvh_->infinite_share();
  if (p_inf > 0 && bvh_->is_infinite(light)) return bvh_->pmf(ctx, light);
  const Cell& c = cells_[size_t(ci)];
  const std::span<const uint32_t> cut(cut_nodes_.data() + c.cut_first, c.cut_count);
  // The node's share of the cut's weights at ctx: a far node's bound, a near node's weight there
  CutAt at;
  if (given) {
    at = *given;
  } else {
    at.k = bvh_->cut_position(cut, light);
    if (at.k < 0) return 0.0f;
    at.all = double(c.far_weight);
    for (const NearNode& n : std::span<const NearNode>(near_.data() + c.near_first, c.near_count)) {
      const double w = near_weight(c, n, ctx);
      at.all += w;
      if (n.k == uint32_t(at.k)) at.node = w;
    }
  }
  if (!(at.all > 0)) return 0.0f;
  const double share = at.node >= 0 ? at.node / at.all
                                    : double(cut_tables_[size_t(ci)].pmf(uint32_t(at.k))) * (double(c.far_weight) / at.all);
  if (below < 0) below = bvh_->pmf_below(cut[size_t(at.k)], ctx, light);
  const float q = float(share) * below;
  return p_inf > 0 ? (1 - p_inf) * q : q;
}

double LightCacheSampler::near_weight(const Cell& c, const NearNode& n, const LightSampleContext& ctx) const {
  const float at = bvh_->nodes()[cut_nodes_[c.cut_first + n.k]].bounds.importance(ctx.p, ctx.n);
  return std::min(double(at), 1e30);
}

std::optional<uint32_t> LightCacheSampler::sample_cut(int64_t ci, float v, const LightSampleContext& ctx, float& v_below,
                                                      CutAt& at) const {
  const Cell& c = cells_[size_t(ci)];
  const std::span<const NearNode> near(near_.data() + c.near_first, c.near_count);
  // The near nodes' weights at ctx (kept for the choice when they fit, else computed again: the same values)
  constexpr size_t kKept = 64;
  std::array<double, kKept> kept;
  at.all = double(c.far_weight);
  for (size_t j = 0; j < near.size(); ++j) {
    const double w = near_weight(c, near[j], ctx);
    if (j < kKept) kept[j] = w;
    at.all += w;
  }
  if (!(at.all > 0)) return std::nullopt;
  double t = double(v) * at.all;
  if (t < double(c.far_weight)) {
    auto k = cut_tables_[size_t(ci)].sample(std::min(float(t / double(c.far_weight)), kOneMinusEpsilon), &v_below);
    if (k) {
      at.k = k->index;
      at.node = -1;
      return k->index;
    }
    t = double(c.far_weight);
  }
  t -= double(c.far_weight);
  // The near node t falls in; past the last (rounding in the sums), the last of positive weight
  size_t last = near.size();
  double last_w = 0;
  for (size_t j = 0; j < near.size(); ++j) {
    const double w = j < kKept ? kept[j] : near_weight(c, near[j], ctx);
    if (!(w > 0)) continue;
    if (t < w) {
      v_below = std::clamp(float(t / w), 0.0f, kOneMinusEpsilon);
      at.k = near[j].k;
      at.node = w;
      return near[j].k;
    }
    t -= w;
    last = j;
    last_w = w;
  }
  if (last == near.size()) return std::nullopt;
  v_below = kOneMinusEpsilon;
  at.k = near[last].k;
  at.node = last_w;
  return near[last].k;
}

}  // namespace candela
