// Localised light selection: a world-space cache of cells, each holding the sparse light distribution
// its region of the scene sees (the open question of Wald, Benthin & Slusallek 2003, sec. 6.2; in the
// spirit of LuxCore's DLSC and Disney's cache points, learnt from the view-driven estimation pass).
//
// Cells are the cubes of a uniform grid, split by which of the six axis directions the geometric normal
// lies nearest to, so that the two sides of a wall (and the floor and ceiling of one room) are different
// cells. They exist only where the estimation paths landed: only where this view touches the scene.
// Each cell's distribution is learnt from the estimation pass's shadow rays (credit: what the chosen
// light gives at the vertex, f L V / pdf, without the selection pmf, the path's throughput or the MIS
// weight; a cell keeps each light's mean over the rays aimed at it, visibility included), blended with
// its neighbours, and mixed with a floor: the cell's own cut of the light BVH (lights near the cell
// alone, far ones in clusters, each weighted by its bound over the cell), which keeps every light that
// can reach the point at a probability near what the tree gives it there, so that no light the cell
// never learnt can make a firefly. Points outside every cell use the light BVH over the view's
// visibility weights, as importance-bvh does.
//
// The learnt data (CellCredit) are fixed-point sums keyed by (cell, light): parts of tiles, frames or
// processes merge by adding, in any order, to the same result.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/math.h"
#include "core/sampling.h"
#include "lights/importance.h"
#include "lights/lightbvh.h"
#include "lights/lights.h"

namespace candela {

struct SampledLight;

inline constexpr uint64_t kNoCell = ~0ull;

// The grid: cubes of edge `size` (metres), times the seven normal classes (+-x, +-y, +-z, none).
struct CellGrid {
  float size = 0;
  // Key of the cell holding (p, n); kNoCell when p is not finite or size is not positive. Coordinates
  // beyond +-2^19 cells are clamped to the outermost cell.
  uint64_t key(const Vec3f& p, const Vec3f& n) const;
  // The key of the cell offset by (dx, dy, dz) cells with the same normal class (kNoCell at the edge).
  static uint64_t neighbour(uint64_t key, int dx, int dy, int dz);
  // The centre of cell `key`'s cube.
  Vec3f center(uint64_t key) const;
};

// Sparse learnt credits of one tile (or frame, or process): (cell, light) -> fixed-point sum of
// credits and the count of shadow rays. Credits are clamped to kMaxCredit and stored at 2^-24
// (frame_estimate.h), so merging gives the same sums in any order.
class CellCredit {
 public:
  __extension__ using Wide = __int128;  // the second moments' fixed-point sums (GCC and Clang)
  struct Entry {
    uint64_t key;
    uint32_t light;
    uint32_t samples;
    int64_t sum;
    // Second moments of the ray's estimate, for choosing a cell's distribution by its variance: with
    // C the credit and p the selection pmf the learning sampler chose the light with, sum C^2 / p and
    // sum C^2 / p^2 (fixed point at 2^-24, each term clamped to 1e24).
    Wide m1, m2;
  };
  // One shadow ray from a vertex in cell `key` towards `light` with credit `value` (0 when blocked),
  // the light chosen with probability `pmf`.
  void add(uint64_t key, uint32_t light, double value, double pmf);
  // Adds another part's entries (any order gives the same result after finish()).
  void merge(const CellCredit& other);
  // Adds one entry as it is (a part received from another process).
  void append(const Entry& e) { entries_.push_back(e); }
  // Sorts by (cell, light) and merges duplicates; call before entries().
  void finish();
  std::span<const Entry> entries() const { return entries_; }
  bool empty() const { return entries_.empty(); }
  void clear() { entries_.clear(); }

 private:
  std::vector<Entry> entries_;
};

// Learnt cells as means: per cell its shadow rays and each light's mean credit per ray aimed at it (sparse,
// ascending light). Built from finished credits, or kept across frames and blended (the frame loop's
// temporal smoothing); the input of LightCacheSampler.
struct LearntCells {
  struct Cell {
    uint64_t key;
    double rays;
    uint32_t first, count;  // into means
    uint32_t updates;       // frames blended in (from_credits: 1)
    uint64_t last_seen;     // the update index that last touched it
    double singletons;      // lights that reached the cell on exactly one ray (Good-Turing: the share of rays that
                            // would find a light not seen yet is singletons / rays)
  };
  std::vector<Cell> cells;  // ascending key
  std::vector<std::pair<uint32_t, double>> means;
  // Per mean: the light's part of the cell's second moments per ray (sum C^2 / p and sum C^2 / p^2 over
  // the rays aimed at it, divided by all the cell's rays; CellCredit::Entry) and the rays aimed at it
  struct Moments {
    double m1 = 0, m2 = 0, samples = 0;
  };
  std::vector<Moments> moments;
  uint64_t update_index = 0;

  // `finished`'s per-light means (each light's credit per shadow ray aimed at it). A cell's rays (its
  // confidence) count the rays of `confidence_from` in that cell when given (the exploring learning
  // pass, not the render's own rays, which mostly confirm what the cell already holds), else its own.
  static LearntCells from_credits(const CellCredit& finished, const CellCredit* confidence_from = nullptr);
  // Cells in both: mean and rays <- a x frame + (1 - a) x this, with a = max(alpha, 1 / (updates + 1)),
  // so a cell's first frames average and later ones smooth exponentially; cells only in `frame` are
  // taken as they are; cells only here stay until they are `max_age` updates old (the view has left
  // them). Deterministic: the result depends only on the two inputs.
  void blend(const LearntCells& frame, double alpha, uint64_t max_age);
};

// The learning pass's credit sink (the path tracer's credit interface plus add_local): the view's
// global estimate gets every credit as the estimation pass gives it, the cells get each shadow ray's
// unweighted value at its vertex.
struct CacheLearningSink {
  LightImportance* global = nullptr;
  CellCredit* cells = nullptr;
  CellGrid grid;
  void add_nee(uint32_t light, double visible, double unoccluded) { global->add_nee(light, visible, unoccluded); }
  void add_hit(uint32_t light, double contribution) { global->add_hit(light, contribution); }
  // `local`: what the chosen light gives at the vertex, f L / pdf (without the selection pmf, the path
  // throughput or the MIS weight), 0 when the shadow ray was blocked; `pmf` the selection pmf.
  void add_local(const LightSampleContext& ctx, uint32_t light, double local, double pmf) {
    cells->add(grid.key(ctx.p, ctx.n), light, local, pmf);
  }
};

struct LightCacheSettings {
  float cell_size = 0;            // metres; 0: cell_factor x the median distance of the camera's first hits
  float cell_factor = 0.2f;       // auto cell size, relative to that median distance (docs/BENCHMARKS.md)
  float floor = 0.1f;             // weight of the floor (the cell's cut of the light BVH) in a well-learnt cell
  float global_floor = 0.1f;      // weight of the base (half power, half uniform) inside the global table and
                                  // of power inside the fallback BVH's visibility weights
  uint32_t min_paths = 65536;     // learning paths at least (more than one per pixel on small images)
  float confidence = 16;          // a cell with N shadow rays gives the floor max(floor, c / (c + N))
  float neighbour_weight = 0.5f;  // weight of the mean of the 26 neighbouring cells against the cell's own
  uint32_t max_lights = 64;       // per cell, the strongest kept (the rest fall to the floor)
  uint32_t cut_nodes = 32;        // per cell, the nodes of its cut of the light BVH (the floor)
  bool cut_floor = true;          // the floor's tree part from each cell's cut (false: the whole tree at the point, no
                                  // cuts built: the frame loop's estimate, which rebuilds its cells every frame)
  float floor_global = 0;         // share of the global table inside the floor (the rest: the cell's cut); the
                                  // frame loop's estimate mixes its PDF in, so that lights the view needs are found
  float unseen = 0.02f;           // a cell whose unseen share (Good-Turing, plus the weight cut by max_lights)
                                  // exceeds this takes at least that share as its floor
  bool dilate = true;             // add one ring of cells around the learnt ones, in the plane of their surface
  bool select = true;             // per learnt cell, the floor weight with the least estimated second moment on
                                  // the learning rays
  uint32_t refine_spp = 0;        // path tracer: the render's shadow rays of its first samples per pixel refine the
                                  // cells after every pass (0: off, the default: it made soda worse, LIGHT_CACHE.md)
};

// What the cache holds, for stats and the benchmarks.
struct LightCacheStats {
  size_t cells = 0;
  size_t entries = 0;      // (cell, light) pairs kept
  size_t cut_nodes = 0;    // the cells' cut nodes, in all
  size_t near_nodes = 0;   // of which near ones (weighed by their importance at the point)
  size_t raised_floor_cells = 0;  // cells whose floor the second moments or the unseen share raised above the rule's
  size_t floor_only_cells = 0;    // cells that use the floor alone (weight 1)
  size_t bytes = 0;        // the cells' memory (tables, cuts and hash), without the fallback BVH
  float cell_size = 0;
};

class LightCacheSampler {
 public:
  // `credits` finished; `global` the view-importance table weights (the context-free twins and, with
  // floor_global, part of every floor); `bvh_weights` the fallback BVH's, whose tree also gives each cell
  // its cut (every light that can reach a point must have a positive weight there, which keeps the
  // sampler unbiased).
  LightCacheSampler(const Scene& scene, const CellGrid& grid, const CellCredit& credits,
                    std::span<const float> global, std::span<const float> bvh_weights,
                    const LightCacheSettings& settings);
  // From learnt means, with a shared fallback BVH (the frame loop rebuilds the cells every frame and
  // keeps one tree). Lights whose global weight is 0 (switched off) are left out of the cells too.
  LightCacheSampler(const Scene& scene, const CellGrid& grid, const LearntCells& learnt,
                    std::span<const float> global, std::shared_ptr<const BVHLightSampler> bvh,
                    const LightCacheSettings& settings);

  // In a cell: p(l | x) = (1 - f) t(l) + f q(l | x), with t the cell's table, f its floor weight and q
  // the floor: the cell's cut of the light BVH, a subtree chosen by its bound over the cell, then the
  // tree's descent below it at x (mixed with the global table when floor_global > 0). Every light that
  // can reach x keeps q(l | x) > 0, at most a few levels of the tree from what the whole tree gives
  // it, so no sample weighs more than about 1 / f times the tree's. Outside every cell: the tree.
  std::optional<SampledLight> sample(float u, const LightSampleContext& ctx) const;
  float pmf(const LightSampleContext& ctx, uint32_t light) const;
  // Context-free twins (light path starts): the global table.
  std::optional<SampledLight> sample_emitter(float u) const;
  float pmf_emitter(uint32_t light) const { return global_.pmf(light); }

  // The same global table and fallback BVH over other cells (progressive refinement).
  LightCacheSampler with_cells(const Scene& scene, const LearntCells& cells, const LightCacheSettings& settings) const {
    return LightCacheSampler(scene, grid_, cells, global_w_, bvh_, settings);
  }

  LightCacheStats stats() const;
  const CellGrid& grid() const { return grid_; }
  // Index of the cell holding (p, n), or -1 (for tests).
  int64_t cell_of(const Vec3f& p, const Vec3f& n) const;
  // The lights a cell holds and their in-cell probabilities (for tests).
  std::span<const uint32_t> cell_lights(int64_t cell) const;
  // A cell's floor weight f (for tests).
  float cell_floor(int64_t cell) const { return cell >= 0 && size_t(cell) < cells_.size() ? cells_[size_t(cell)].floor : 1.0f; }
  // The floor's pmf q(l | x) in the cell holding ctx (for tests; 0 outside every cell).
  float floor_pmf(const LightSampleContext& ctx, uint32_t light) const;

 private:
  struct Cell {
    uint32_t first = 0, count = 0;          // into lights_
    uint32_t cut_first = 0, cut_count = 0;  // into cut_nodes_
    uint32_t near_first = 0, near_count = 0;  // into near_
    float far_weight = 0;                   // the cut's weights but the near nodes', summed (cut_tables_ over them)
    float floor = 1;                        // weight of the floor distribution in this cell
    bool raised = false;                    // the second moments or the unseen share raised the floor
  };
  // A cut node whose weight is the ball's clamp rather than a bound (a light nearer to the cell than half
  // its radius): at a point its weight is its importance there (the tree's own measure), so that a light
  // close to the point keeps the probability the tree gives it there, where the clamp held it at that of
  // every other light near the cell
  struct NearNode {
    uint32_t k;  // position in the cell's cut
  };
  struct Scratch;  // the build's buffers, reused from cell to cell (lightcache.cpp)
  struct Built;    // one cell as it is built, before the cells are concatenated (lightcache.cpp)
  // The build's steps: the cell for `key` (its table, cut and floor weight) into `built` ...
  void add_cell(uint64_t key, const LearntCells& cells, std::span<const float> global,
                const LightCacheSettings& settings, Scratch& scratch, Built& built) const;
  // ... the table over acc's lights (positive, finite weights; w gets them, kept_weight their sum), none
  // when every weight rounds to zero ...
  static void add_table(Built& built, const std::vector<std::pair<uint32_t, double>>& acc, std::vector<float>& w,
                        double& kept_weight);
  // ... the cell's cut of the light BVH (at most `nodes` nodes) and its table ...
  void add_cut(Built& built, uint64_t key, uint32_t nodes, std::vector<float>& cut_w) const;
  // ... the floor weight chosen by the learning rays' second moments (`lights`: the cell's, `kept`: the
  // table's weights) ...
  void select_floor(Cell& c, const uint32_t* lights, const LearntCells::Cell& own, const LearntCells& cells,
                    const std::vector<float>& kept, double kept_weight) const;
  // ... and the hash from the cells' keys (in cell order).
  void build_hash(const std::vector<uint64_t>& order);
  int64_t find(uint64_t key) const;
  float in_cell_pmf(const Cell& c, uint32_t light) const;
  // The cut's part of the floor: q_cut(l | x); `below` is the tree's pmf below the cut node when the
  // caller has it (a descent returns it), else it is computed.
  // `at`: the cut's weights at ctx when the caller has them (sample's choice of a cut node): their sum
  // (the far nodes' bounds and the near nodes' importance there, added in cut order) and the chosen
  // node's (its position k, its near weight or -1 for a far node).
  struct CutAt {
    int64_t k = -1;
    double node = -1, all = 0;
  };
  float cut_pmf(int64_t cell, const LightSampleContext& ctx, uint32_t light, float below = -1,
                const CutAt* at = nullptr) const;
  // A near node's weight at ctx
  double near_weight(const Cell& c, const NearNode& n, const LightSampleContext& ctx) const;
  // The floor's cut node for v in [0, 1) at ctx: its index in the cell's cut, the cut's weights there
  // (`at`) and what v had left
  std::optional<uint32_t> sample_cut(int64_t cell, float v, const LightSampleContext& ctx, float& v_below, CutAt& at) const;
  float pmf_in(int64_t cell, const LightSampleContext& ctx, uint32_t light, float below = -1,
               const CutAt* at = nullptr) const;

  CellGrid grid_;
  std::vector<uint64_t> keys_;   // open addressing, power-of-two size; kNoCell = empty slot
  std::vector<uint32_t> slots_;  // cell index per slot
  std::vector<Cell> cells_;
  std::vector<uint32_t> lights_;   // per entry, ascending within a cell
  std::vector<AliasTable> tables_; // per cell, over its entries
  std::vector<uint32_t> cut_nodes_;     // per cell, its cut's tree nodes, ascending
  std::vector<AliasTable> cut_tables_;  // per cell, over its cut nodes (by their bounds over the cell; near ones 0)
  std::vector<NearNode> near_;          // per cell, its cut's near nodes, ascending by k
  std::vector<float> global_w_;
  AliasTable global_;
  std::shared_ptr<const BVHLightSampler> bvh_;
  float floor_global_ = 0;
  bool cut_floor_ = true;
};

}  // namespace candela
