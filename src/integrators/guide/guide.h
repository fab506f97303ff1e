// Path guiding: where indirect light arrives from, per cell of the scene, learnt from the render's own
// paths and sampled in a one-sample MIS mixture with the BSDF (after Müller, Gross & Novák 2017,
// "Practical Path Guiding for Efficient Light-Transport Simulation"; the light cache's cells stand in
// for their spatial binary tree).
//
// - Cells. The light cache's grid (CellGrid: cubes split by the class of the geometric normal), with
//   its own edge. A cell's directions are parametrised by the equal-area cylindrical square about the
//   axis of its normal class: x = (1 + cos theta) / 2, y = phi / (2 pi), so that area in the square is
//   solid angle over 4 pi, and a wall's or floor's horizon is the line x = 1/2.
// - Learning. Each path vertex that sampled a direction credits the cell and the direction's bin of a
//   32 x 32 histogram of that square with luminance(L_i) |cos theta_i| / pdf: L_i the radiance the
//   rest of the path brought back along the direction (its contribution divided by the throughput
//   after the vertex), pdf the density the direction was drawn with. Its expectation per sample is
//   the integral of L_i |cos| over the bin: the irradiance the bin brings, the product a diffuse
//   surface needs. Sums are fixed point (2^-24) keyed by (cell, bin), so parts of tiles merge to the
//   same result in any order (GuideCredit), as the light cache's do.
// - Distribution. Per cell, the histogram of its own samples pooled with its 26 neighbours' (of the
//   same normal class, at a lower weight), turned into Müller's quadtree: a node is split while it
//   holds more than `split` of the cell's energy and enough samples, down to the histogram's bins.
//   Leaves are drawn through an alias table, uniformly inside; the density is the leaf's share over
//   its solid angle. Cells with too few samples guide nothing.
// - Sampling (GuidedBSDF). At a non-specular vertex of a guided cell: with probability alpha the
//   guide, else the BSDF; the density of either sample is alpha p_guide + (1 - alpha) p_bsdf, which
//   the path tracer uses for the throughput and for both MIS weights (next-event estimation and
//   emitters hit by the bounce). The BSDF's share keeps every direction where f > 0 at a positive
//   density, so the estimator stays unbiased whatever the guide learnt.
#pragma once

#include <algorithm>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "core/math.h"
#include "core/sampling.h"
#include "lights/lightcache.h"
#include "materials/bsdf.h"

namespace candela {

// The histogram a cell learns: kGuideBins x kGuideBins bins of the square (bin = ix + kGuideBins * iy,
// ix along x = (1 + cos theta) / 2, iy along y = phi / 2 pi), and the deepest quadtree level.
inline constexpr int kGuideLevels = 5;
inline constexpr uint32_t kGuideBins = 1u << kGuideLevels;
// The entry of a cell's credits that is not a direction bin: what paths arriving at the cell brought
// back from it on (for the guided Russian roulette; PathGuide::survival).
inline constexpr uint32_t kGuideRadianceBin = kGuideBins * kGuideBins;

// The square's coordinates (x, y) in [0, 1]^2 of unit direction w in a cell of normal class `face`
// (the low 3 bits of a CellGrid key: +x, -x, +y, -y, +z, -z, none = +z), and back. Exact permutations
// and sign flips of w's components, so a cell's frame costs no rounding.
Vec2f guide_square(uint32_t face, const Vec3f& w);
Vec3f guide_direction(uint32_t face, Vec2f xy);
// The histogram bin of direction w in a cell of class `face`.
uint32_t guide_bin(uint32_t face, const Vec3f& w);

// Sparse learnt sums of one tile (or pass): (cell, bin) -> fixed-point sum of the samples' values and
// their count. Values are clamped to kMaxCredit and stored at 2^-24 (lights/frame_estimate.h), so
// merging gives the same sums in any order.
class GuideCredit {
 public:
  struct Entry {
    uint64_t key;
    uint32_t bin;
    uint32_t samples;
    int64_t sum;
  };
  // One sample in cell `key` (kNoCell: ignored), direction bin `bin`, value luminance(L_i) |cos| / pdf
  // (0 when nothing came back; negative or non-finite values count as 0); or, with bin
  // kGuideRadianceBin, what a path arriving in the cell brought back from there on over its throughput.
  void add(uint64_t key, uint32_t bin, double value);
  void merge(const GuideCredit& other);
  void append(const Entry& e) { entries_.push_back(e); }
  // Sorts by (cell, bin) and merges duplicates; call before entries().
  void finish();
  // Adds a finished part to this finished one in one linear merge (the same result as merge, finish).
  void merge_finished(const GuideCredit& other);
  std::span<const Entry> entries() const { return entries_; }
  bool empty() const { return entries_.empty(); }
  void clear() { entries_.clear(); }
  uint64_t samples() const;

 private:
  std::vector<Entry> entries_;
};

struct GuideSettings {
  bool enabled = false;         // the library's default; the CLI's is kCliGuide (cli_common.h)
  float alpha = 0.5f;           // probability of drawing the guide at a guided vertex (Müller 2017, sec. 6)
  uint32_t train_spp = 32;      // the render's first this many samples per pixel train the guide, rebuilt after
                                // every whole pass (each pass samples a guide fixed before it)
  float cell_size = 0;          // metres; 0: cell_factor x the median distance of the camera's first hits
  float cell_factor = 0.2f;     // the automatic cell edge, relative to that distance
  float neighbour_weight = 0.25f;  // weight of each sample of the 26 neighbouring cells against the cell's own
  uint32_t min_samples = 64;    // pooled samples a cell needs to be guided
  float split = 0.01f;          // a quadtree node holding more of its cell's energy than this is split ...
  uint32_t split_samples = 8;   // ... if it also holds this many samples (pooled)
  bool rr = false;              // Russian roulette by the cells' learnt radiance instead of the throughput alone
                                // (opt-in on its own: --guide-rr; not measured to help, docs/GUIDING.md)
  float rr_threshold = 0.5f;    // paths expected to bring less than this share of their pixel's estimate play it
  float rr_min = 0.05f;         // the least survival probability it gives
  uint32_t min_radiance_samples = 16;  // pooled arrivals a cell needs for its radiance estimate
};

// What the guide holds, for stats.
struct GuideStats {
  size_t cells = 0;         // guided cells
  size_t radiance_cells = 0;  // cells with a radiance estimate or a guide (the hash's cells)
  size_t learnt_cells = 0;  // cells with any sample
  size_t nodes = 0;         // quadtree nodes, in all
  size_t leaves = 0;        // leaves with energy (alias-table entries), in all
  uint64_t samples = 0;     // training samples (vertices) so far
  size_t bytes = 0;         // the guided cells' memory (trees, tables, hash)
  float cell_size = 0;
};

class PathGuide {
 public:
  // Guides nothing.
  PathGuide() = default;
  // From finished credits on `grid`.
  PathGuide(const CellGrid& grid, const GuideCredit& finished, const GuideSettings& settings);

  // The cell holding (p, ng), or -1 when the guide knows nothing there.
  int64_t cell_of(const Vec3f& p, const Vec3f& ng) const;
  // Whether cell `cell` has a directional distribution (else sample() is empty and pdf() 0).
  bool guided(int64_t cell) const { return cell >= 0 && size_t(cell) < cells_.size() && cells_[size_t(cell)].leaf_count > 0; }
  // The mean luminance a path arriving in `cell` brought back from there on (next-event estimation
  // there included), over its throughput; negative when unknown.
  float radiance(int64_t cell) const { return cell >= 0 && size_t(cell) < cells_.size() ? cells_[size_t(cell)].radiance : -1.0f; }
  // Russian roulette by the learnt radiance (after Vorba & Křivánek 2016's adjoint-driven roulette,
  // without splitting): a path arriving in `cell` with throughput luminance `beta` is expected to bring
  // beta x radiance(cell); against `pixel`, the radiance of its camera vertex's cell (the pixel's
  // estimate), it survives with probability min(1, beta radiance / (rr_threshold pixel)), at least rr_min.
  // Negative when off or when an estimate is missing (the caller keeps the throughput rule).
  float survival(float beta, int64_t cell, float pixel) const {
    const float r = radiance(cell);
    if (!rr_ || !(r >= 0) || !(pixel > 0)) return -1.0f;
    return std::clamp(beta * r / (rr_threshold_ * pixel), rr_min_, 1.0f);
  }
  // A direction from cell `cell`'s distribution, u uniform in [0, 1)^2: world unit vector and its
  // solid-angle density, which is pdf(cell, wi) (the twin's own expression, so the two agree bit for
  // bit; a direction rounded onto a bin's edge takes that bin's density, a set of measure zero).
  struct Sample {
    Vec3f wi;
    float pdf;
  };
  std::optional<Sample> sample(int64_t cell, Vec2f u) const;
  // Solid-angle density of unit direction wi in cell `cell` (0 outside the learnt leaves; 0 for cell < 0).
  float pdf(int64_t cell, const Vec3f& wi) const;

  bool empty() const { return cells_.empty(); }
  // The probability of drawing the guide at a guided vertex (GuideSettings::alpha).
  float alpha() const { return alpha_; }
  // Whether the path tracer plays survival()'s roulette (GuideSettings::rr).
  bool rr_enabled() const { return rr_; }
  const CellGrid& grid() const { return grid_; }
  GuideStats stats() const;

 private:
  struct Node {
    uint32_t child = 0;  // first of four children (x low/y low, x high/y low, x low/y high, x high/y high); 0: a leaf
    float density = 0;   // a leaf's density in the square (share / area)
  };
  struct Leaf {
    uint16_t ix, iy;  // lower corner, in bins
    uint16_t size;    // edge, in bins
  };
  struct Cell {
    uint32_t root = 0;             // into nodes_
    uint32_t leaf_first = 0, leaf_count = 0;  // into leaves_; 0 leaves: not guided
    uint32_t face = 6;
    float radiance = -1;           // see radiance()
  };
  struct TreeScratch;  // the quadtrees' build buffers, reused from cell to cell (guide.cpp)
  // Cell `cell`'s quadtree from its pooled histogram (prefix sums of energy and sample counts by Morton
  // code) and its table over the leaves; an empty table (and no nodes kept) when the cell has too few
  // samples or every weight rounds to zero.
  AliasTable build_tree(Cell& cell, const std::vector<double>& energy, const std::vector<double>& count,
                        const GuideSettings& settings, TreeScratch& scratch);
  // The hash from the cells' keys (in cell order).
  void build_hash(const std::vector<uint64_t>& keys);
  int64_t find(uint64_t key) const;

  CellGrid grid_;
  std::vector<uint64_t> keys_;   // open addressing, power-of-two size; kNoCell = empty slot
  std::vector<uint32_t> slots_;  // cell index per slot
  std::vector<Cell> cells_;
  std::vector<Node> nodes_;
  std::vector<Leaf> leaves_;
  std::vector<AliasTable> tables_;  // per cell, over its leaves
  size_t learnt_cells_ = 0, guided_cells_ = 0;
  uint64_t samples_ = 0;
  float alpha_ = 0;
  bool rr_ = false;
  float rr_threshold_ = 1, rr_min_ = 1;
};

// The one-sample mixture at a vertex (Müller 2017, sec. 6; Veach 1997 sec. 9.2.4): with probability
// alpha the guide's distribution of the vertex's cell, else the BSDF's. Without a guided cell, or for a
// specular BSDF, it is the BSDF alone. Solid-angle densities of wi; f without the cosine, as BSDF.
class GuidedBSDF {
 public:
  GuidedBSDF(const BSDF& bsdf, const PathGuide* guide, int64_t cell, float alpha);
  bool guided() const { return alpha_ > 0; }
  // alpha p_guide(wi) + (1 - alpha) p_bsdf(wo, wi) (p_bsdf alone when not guided).
  float pdf(const Vec3f& wo, const Vec3f& wi) const;
  // u_choice picks the component, u the direction in it. The returned pdf is pdf(wo, wi) and f is
  // bsdf.f(wo, wi), bit for bit; empty when the direction carries nothing (below the surface, f = 0)
  // or the BSDF cannot sample.
  std::optional<BSDFSample> sample(const Vec3f& wo, float u_choice, Vec2f u) const;

 private:
  const BSDF& bsdf_;
  const PathGuide* guide_;
  int64_t cell_;
  float alpha_;
};

}  // namespace candela
