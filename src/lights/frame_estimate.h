// The view-importance estimate inside the interactive frame loop (Wald, Benthin & Slusallek 2003,
// sec. 5.2-5.4), as plain data that merges across tiles, frames and processes.
//
// Each tile credits lights into a sparse TileCredit; credits are fixed-point integers, so merging
// tiles gives the same sums in any order, for any tile size and thread count (and, later, across
// processes). After the frame the tiles are merged (in tile order) into a FrameEstimate, which the
// LightPdf folds into its temporally smoothed distribution for the next frame (one frame of latency).
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "lights/lightcache.h"

namespace candela {

// Fixed-point scale of every credit: 2^-24 luminance units. A single credit is clamped to
// kMaxCredit first (the estimate only steers sampling; the clamp changes no image's expectation).
inline constexpr double kCreditScale = 16777216.0;
inline constexpr double kMaxCredit = 1e6;

inline int64_t credit_to_fixed(double c) {
  if (!(c > 0)) return 0;  // NaN and negatives credit nothing
  return int64_t(std::min(c, kMaxCredit) * kCreditScale + 0.5);
}

// Sparse per-tile credits: (light, fixed-point sum, shadow rays aimed at it, credits above zero).
class TileCredit {
 public:
  struct Entry {
    uint32_t light;
    int64_t sum;
    uint32_t samples;
    uint32_t hits;  // credits above zero (the samples that saw the light): the estimate's own noise
  };
  // A next-event sample (the path tracer's credit interface): only the visible credit counts here.
  void add_nee(uint32_t light, double visible, double /*unoccluded*/) {
    const int64_t c = credit_to_fixed(visible);
    add(light, c, 1, c > 0 ? 1 : 0);
  }
  // An emitter hit by a BSDF-sampled ray (depth >= 1; emitters the camera sees directly are not
  // credited, since no VPL is needed for them).
  void add_hit(uint32_t light, double contribution) {
    const int64_t c = credit_to_fixed(contribution);
    add(light, c, 0, c > 0 ? 1 : 0);
  }
  void add_path() { ++paths_; }
  // The light cache's part (when `grid` has a cell size): each shadow ray's value at its cell.
  void add_local(const LightSampleContext& ctx, uint32_t light, double local, double pmf) {
    if (grid.size > 0) cells.add(grid.key(ctx.p, ctx.n), light, local, pmf);
  }
  CellGrid grid;     // cell size 0: no cache part
  CellCredit cells;  // finished by finish()

  // Sorts and merges duplicate entries; call once the tile is done.
  void finish();
  std::span<const Entry> entries() const { return entries_; }
  uint64_t paths() const { return paths_; }
  // A finished tile received from another process: its entries as they are, and its paths.
  void append(const Entry& e) { entries_.push_back(e); }
  void add_paths(uint64_t n) { paths_ += n; }
  void clear() {
    entries_.clear();
    cells.clear();
    paths_ = 0;
  }

 private:
  void add(uint32_t light, int64_t sum, uint32_t samples, uint32_t hits);
  std::vector<Entry> entries_;  // appended, then sorted and merged by finish()
  uint64_t paths_ = 0;
};

// Dense per-light sums of one frame's tiles.
struct FrameEstimate {
  uint64_t paths = 0;
  std::vector<int64_t> sum;
  std::vector<uint64_t> samples;
  std::vector<uint64_t> hits;

  FrameEstimate() = default;
  explicit FrameEstimate(size_t lights) : sum(lights, 0), samples(lights, 0), hits(lights, 0) {}
  void merge(const TileCredit& tile);
  int64_t total() const;
};

// Fast attack (the frame loop while the view moves): a light whose fresh share exceeds its smoothed
// one by more than `z` times the fresh share's own noise (relative standard error 1 / sqrt(hits),
// counted only from `min_hits` hits up) is lifted to its fresh share at once, so that a room coming
// into view is lit in the next frame; release stays slow (the smoothing).
struct PdfAttack {
  double z = 2;
  uint64_t min_hits = 8;
};

// The light distribution the frame loop keeps across frames: P_new = alpha P_est + (1 - alpha) P_old
// (sec. 5.3), where P_est is the frame's estimate normalised; a frame that credited nothing leaves P
// unchanged. Every value is a probability (sums to one).
class LightPdf {
 public:
  LightPdf() = default;
  // Starts from `initial` (any non-negative weights with a positive sum).
  explicit LightPdf(std::span<const float> initial);
  // Folds one frame's estimate in with weight max(alpha, 1 / (k + 1)) for the k-th estimate folded in
  // (k = 0, 1, ...): the first frames average their estimates (so the start-up distribution is gone
  // after the first frame), later ones smooth exponentially with alpha in (0, 1]. With `attack`,
  // lights significantly above their smoothed share are lifted to it (PdfAttack), and the whole is
  // renormalised. Returns the total-variation distance between the new and the old distribution.
  double update(const FrameEstimate& est, double alpha, const PdfAttack* attack = nullptr);
  // The lights `attack` lifted in the last update.
  size_t lifted() const { return lifted_; }
  uint64_t updates() const { return updates_; }
  std::span<const double> p() const { return p_; }
  size_t size() const { return p_.size(); }

 private:
  std::vector<double> p_;
  uint64_t updates_ = 0;
  size_t lifted_ = 0;
};

// Total-variation distance 1/2 sum |a - b| between two distributions of the same size.
double total_variation(std::span<const double> a, std::span<const double> b);

}  // namespace candela
