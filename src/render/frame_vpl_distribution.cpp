// The frame loop's VPL distribution (docs/IGI.md, "One frame", step 1): from the smoothed light PDF,
// tempered, the lights that matter (and the sun and the sky) lifted to whole paths, a floor of the
// base distribution. A FrameRenderer member, apart from frame_renderer.cpp for its length.
#include <algorithm>
#include <cmath>

#include "render/frame_renderer.h"

namespace candela {

std::vector<double> FrameRenderer::vpl_distribution(double paths, const VplDeal& last, VplDeal* deal_out) const {
  const IgiSettings& s = options_.igi;
  const size_t n = scene_.lights.size();
  std::vector<double> p(n, 0.0);
  if (s.vpl_pdf == VplPdf::Power) return enabled_power();  // the original system: lights in proportion to their power
  // Tempered importance, mixed with a small floor of the base distribution (Wald et al. 2003, sec. 5.1:
  // a light with 80% of the image must not take 16 of 20 VPLs). Only lights above the threshold are
  // tempered: tempering the long tail of tiny probabilities (tens of thousands of lights behind walls)
  // would hand it most of the budget. When the budget allows, every light above the threshold first
  // gets one whole path (its ideal count is then at least one, so its weight is 1 / count, which does
  // not move with the estimate's noise) and the rest is dealt out by the tempered PDF.
  const std::vector<float> base = base_weights();
  double base_total = 0, total = 0;
  for (float b : base) base_total += double(b);
  const auto P = pdf_.p();
  // Lights enter at the threshold and leave below a quarter of it (hysteresis: a light near the
  // threshold would otherwise flip between a whole path and the floor from frame to frame)
  // The sun and the sky, seen at all, always count (and get a whole path below): one of their paths
  // lights every pixel its direction reaches, so a chance of one path that comes and goes is a
  // flicker of the whole frame (soda's corridor: one sun path was 16% of the image)
  size_t active = 0;
  std::vector<uint8_t> is_active(n, 0);
  const bool fresh = fresh_.size() == n;
  auto sky = [&](size_t i) { return P[i] > 0 && is_infinite_light(scene_.lights[i]); };
  for (size_t i = 0; i < n; ++i) {
    const bool was = i < last.active.size() && last.active[i];
    if (enabled_[i] && (P[i] >= s.vpl_threshold || (was && P[i] >= 0.25 * s.vpl_threshold) ||
                        (fresh && fresh_[i] >= s.vpl_whole) || sky(i))) {
      total += p[i] = std::pow(P[i], s.vpl_temper);
      is_active[i] = 1;
      ++active;
    }
  }
  // The lights that get a whole path: every active light when the budget allows; otherwise those with
  // at least vpl_whole of the PDF and those that had one in the last frame (so that one more active
  // light at the budget's edge does not take the whole paths of all the weaker ones at once: the
  // lamps-off daylit soda corridor lost 7 in one frame, a 4.8% flicker), strongest first, while the
  // paths they need beyond half their share stay within half the budget. A light that matters then
  // keeps at least one path, whose weight does not move with the estimate, instead of a chance of one
  // that comes and goes with it; the others keep half their share or more (with every light scaled by
  // c = 1/2, the lifted ones take sum max(1, B imp / 2) <= B / 2 + B imp_lifted / 2 and the others
  // B (1 - imp_lifted) / 2, at most B in all, so the scale c solved below is at least 1/2).
  // (With one path for each of them on top of its share, ellipse's grids, where hundreds of lights
  // have 1%, left the rest a fraction of a path, each taken with a small chance and a large weight:
  // frames 23% dark at the median, with blotches. Counting the need beyond the full share instead of
  // the half let ellipse's office lift 40 lights for 31 paths: c = 0, and its 16 other lights of about
  // 1% each were left the floor alone, frames 15% dark, refinement not converging.)
  const double budget = paths * (1 - s.vpl_floor);
  std::vector<uint8_t> is_whole(n, 0);
  std::vector<double> imp(n, 0.0);
  for (size_t i = 0; i < n; ++i) imp[i] = total > 0 ? p[i] / total : 0.0;
  if (s.clusters == 0 && active > 0 && budget >= 1) {
    std::vector<uint32_t> ids;
    for (size_t i = 0; i < n; ++i) {
      const bool was = i < last.whole.size() && last.whole[i];
      if (is_active[i] && imp[i] > 0 &&
          (double(active) <= budget || P[i] >= s.vpl_whole || was || (fresh && fresh_[i] >= s.vpl_whole) || sky(i)))
        ids.push_back(uint32_t(i));
    }
    // Strongest first (the sun and the sky before all): by the fresh share while moving (the lights of
    // the view it moves into before those of the view it left), else by the PDF; ties by light index.
    // (Ties of the fresh share, lights with too few hits for one, broken by the PDF instead favoured
    // the lights of the view left behind over those coming into view: on the rooms walk one light that
    // came to matter waited 177 frames for its first VPL, against 10 at most with the index.)
    auto share = [&](uint32_t i) { return sky(i) ? 2.0 : fresh ? fresh_[i] : P[i]; };
    std::sort(ids.begin(), ids.end(), [&](uint32_t a, uint32_t b) { return share(a) != share(b) ? share(a) > share(b) : a < b; });
    double extra = 0;
    for (uint32_t i : ids) {
      const double need = std::max(0.0, 1 - 0.5 * budget * imp[i]);
      if (double(active) > budget && extra + need > 0.5 * budget) break;
      extra += need;
      is_whole[i] = 1;
    }
    // Counts x_i = max(1, c B imp_i) for the whole lights and c B imp_i for the others, with c such
    // that they sum to the budget (the lights lifted to one path fixed, the rest scaled; a few rounds)
    double c = 1;
    for (int round = 0; round < 8; ++round) {
      double lifted = 0, rest = 0;
      for (size_t i = 0; i < n; ++i) {
        if (imp[i] <= 0) continue;
        if (is_whole[i] && c * budget * imp[i] < 1) lifted += 1;
        else rest += imp[i];
      }
      // (no rest: every light is lifted to one path and c scales nothing; keep it rather than jump to 1,
      // which moved lights with B imp >= 1 into the rest and back, round after round)
      const double next = rest > 0 ? std::max(0.0, budget - lifted) / (budget * rest) : c;
      if (std::abs(next - c) <= 1e-12 * c) break;
      c = next;
    }
    for (size_t i = 0; i < n; ++i)
      if (imp[i] > 0) imp[i] = is_whole[i] ? std::max(1.0, c * budget * imp[i]) / budget : c * imp[i];
  }
  for (size_t i = 0; i < n; ++i) {
    const double flo = base_total > 0 ? double(base[i]) / base_total : 0.0;
    p[i] = total > 0 ? (1 - s.vpl_floor) * imp[i] + s.vpl_floor * flo : flo;
  }
  if (deal_out) {
    deal_out->active = std::move(is_active);
    deal_out->whole = std::move(is_whole);
  }
  return p;
}

// Hold each light's share while it stays within vpl_hold of the share its count was dealt from: the
// estimate's noise then moves no count at all (the counts are dealt from p as it is, unnormalised, so
// one light's share does not move another's; the weights follow the same p, unbiased)
std::vector<double> FrameRenderer::hold_shares(std::vector<double> p, VplDeal& deal) const {
  const IgiSettings& s = options_.igi;
  const bool hold = s.vpl_counts != VplCounts::ErrorDiffusion && s.vpl_hold > 0 && s.vpl_pdf == VplPdf::Importance;
  if (hold && deal.held.size() == p.size())
    for (size_t i = 0; i < p.size(); ++i)
      if (deal.held[i] > 0 && std::abs(p[i] - deal.held[i]) <= s.vpl_hold * deal.held[i]) p[i] = deal.held[i];
  deal.held = hold ? p : std::vector<double>{};
  return p;
}

}  // namespace candela
