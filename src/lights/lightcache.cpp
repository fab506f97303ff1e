#include "lights/lightcache.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/sampling.h"
#include "lights/frame_estimate.h"
#include "lights/lightsamplers.h"

namespace candela {

namespace {

// Learnt cells with fewer rays keep the fixed rule (their second moments are too noisy to choose by)
constexpr double kSelectRays = 8;

// Key layout: x, y, z cell coordinates (20 bits each, offset by 2^19) above 3 bits of normal class.
constexpr int kAxisBits = 20;
constexpr int64_t kAxisOffset = int64_t(1) << (kAxisBits - 1);
constexpr uint64_t kAxisMask = (uint64_t(1) << kAxisBits) - 1;

uint64_t pack(int64_t x, int64_t y, int64_t z, uint32_t face) {
  return (uint64_t(x) << (3 + 2 * kAxisBits)) | (uint64_t(y) << (3 + kAxisBits)) | (uint64_t(z) << 3) | face;
}

int64_t axis_cell(float v, float size) {
  const double c = std::floor(double(v) / double(size));
  return std::clamp<int64_t>(int64_t(std::clamp(c, -1e9, 1e9)) + kAxisOffset, 0, int64_t(kAxisMask));
}

uint32_t normal_class(const Vec3f& n) {
  const float ax = std::abs(n.x), ay = std::abs(n.y), az = std::abs(n.z);
  if (!(ax > 0 || ay > 0 || az > 0) || !std::isfinite(ax + ay + az)) return 6;
  if (ax >= ay && ax >= az) return n.x < 0 ? 1 : 0;
  if (ay >= az) return n.y < 0 ? 3 : 2;
  return n.z < 0 ? 5 : 4;
}

uint64_t slot_hash(uint64_t key) { return mix64(key); }

}  // namespace

uint64_t CellGrid::key(const Vec3f& p, const Vec3f& n) const {
  if (!(size > 0) || !std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return kNoCell;
  return pack(axis_cell(p.x, size), axis_cell(p.y, size), axis_cell(p.z, size), normal_class(n));
}

Vec3f CellGrid::center(uint64_t key) const {
  auto coord = [&](int shift) {
    return (float(int64_t((key >> shift) & kAxisMask) - kAxisOffset) + 0.5f) * size;
  };
  return {coord(3 + 2 * kAxisBits), coord(3 + kAxisBits), coord(3)};
}

uint64_t CellGrid::neighbour(uint64_t key, int dx, int dy, int dz) {
  const int64_t x = int64_t((key >> (3 + 2 * kAxisBits)) & kAxisMask) + dx;
  const int64_t y = int64_t((key >> (3 + kAxisBits)) & kAxisMask) + dy;
  const int64_t z = int64_t((key >> 3) & kAxisMask) + dz;
  const int64_t hi = int64_t(kAxisMask);
  if (x < 0 || y < 0 || z < 0 || x > hi || y > hi || z > hi) return kNoCell;
  return pack(x, y, z, uint32_t(key & 7));
}

// ---- CellCredit ----

void CellCredit::add(uint64_t key, uint32_t light, double value, double pmf) {
  if (key == kNoCell) return;
  const int64_t fixed = credit_to_fixed(value);
  Wide m1 = 0, m2 = 0;
  if (fixed > 0 && pmf > 0) {
    // The clamped credit's second moments, each term clamped (the choice only steers sampling)
    const double c = double(fixed) / kCreditScale, cc = c * c;
    auto wide = [](double v) { return Wide(std::min(v, 1e24) * kCreditScale); };
    m1 = wide(cc / pmf);
    m2 = wide(cc / pmf / pmf);
  }
  entries_.push_back(Entry{key, light, 1, fixed, m1, m2});
}

void CellCredit::merge(const CellCredit& other) {
  entries_.insert(entries_.end(), other.entries_.begin(), other.entries_.end());
}

void CellCredit::finish() {
  std::sort(entries_.begin(), entries_.end(),
            [](const Entry& a, const Entry& b) { return a.key != b.key ? a.key < b.key : a.light < b.light; });
  size_t out = 0;
  for (size_t i = 0; i < entries_.size(); ++i) {
    if (out > 0 && entries_[out - 1].key == entries_[i].key && entries_[out - 1].light == entries_[i].light) {
      entries_[out - 1].sum += entries_[i].sum;
      entries_[out - 1].samples += entries_[i].samples;
      entries_[out - 1].m1 += entries_[i].m1;
      entries_[out - 1].m2 += entries_[i].m2;
    } else {
      entries_[out++] = entries_[i];
    }
  }
  entries_.resize(out);
}

// ---- LightCacheSampler ----

LearntCells LearntCells::from_credits(const CellCredit& credits, const CellCredit* confidence_from) {
  LearntCells out;
  const std::span<const CellCredit::Entry> e = credits.entries();
  for (size_t i = 0; i < e.size();) {
    size_t j = i;
    Cell c{e[i].key, 0.0, uint32_t(out.means.size()), 0, 1, 0, 0.0};
    while (j < e.size() && e[j].key == e[i].key) {
      c.singletons += e[j].samples == 1 && e[j].sum > 0 ? 1.0 : 0.0;  // a light that reached the cell once
      c.rays += double(e[j++].samples);
    }
    if (confidence_from) {
      const auto ce = confidence_from->entries();
      auto it = std::lower_bound(ce.begin(), ce.end(), e[i].key,
                                 [](const CellCredit::Entry& a, uint64_t k) { return a.key < k; });
      c.rays = 0;
      for (; it != ce.end() && it->key == e[i].key; ++it) c.rays += double(it->samples);
    }
    const double own_rays = c.rays;
    for (size_t k = i; k < j; ++k)
      if (e[k].sum > 0) {
        out.means.emplace_back(e[k].light, double(e[k].sum) / kCreditScale / double(e[k].samples));
        out.moments.push_back({double(e[k].m1) / kCreditScale / own_rays, double(e[k].m2) / kCreditScale / own_rays,
                               double(e[k].samples)});
      }
    c.count = uint32_t(out.means.size() - c.first);
    out.cells.push_back(c);
    i = j;
  }
  return out;
}

void LearntCells::blend(const LearntCells& frame, double alpha, uint64_t max_age) {
  ++update_index;
  LearntCells out;
  out.update_index = update_index;
  struct Blended {
    uint32_t light;
    double mean;
    Moments m;
    bool operator<(const Blended& o) const { return light < o.light; }
  };
  std::vector<Blended> acc;
  auto copy = [&](const LearntCells& from, const Cell& c, uint64_t seen) {
    Cell n = c;
    n.first = uint32_t(out.means.size());
    n.last_seen = seen;
    out.means.insert(out.means.end(), from.means.begin() + c.first, from.means.begin() + c.first + c.count);
    out.moments.insert(out.moments.end(), from.moments.begin() + c.first, from.moments.begin() + c.first + c.count);
    out.cells.push_back(n);
  };
  size_t i = 0, j = 0;
  while (i < cells.size() || j < frame.cells.size()) {
    const bool take_old = j == frame.cells.size() || (i < cells.size() && cells[i].key < frame.cells[j].key);
    const bool take_new = i == cells.size() || (j < frame.cells.size() && frame.cells[j].key < cells[i].key);
    if (take_old) {
      if (update_index - cells[i].last_seen < max_age) copy(*this, cells[i], cells[i].last_seen);
      ++i;
    } else if (take_new) {
      copy(frame, frame.cells[j], update_index);
      ++j;
    } else {
      const Cell &o = cells[i], &f = frame.cells[j];
      const double a = std::max(alpha, 1.0 / double(o.updates + 1));
      acc.clear();
      auto scaled = [](const Moments& m, double w) { return Moments{w * m.m1, w * m.m2, w * m.samples}; };
      for (uint32_t k = 0; k < o.count; ++k)
        acc.push_back({means[o.first + k].first, (1 - a) * means[o.first + k].second, scaled(moments[o.first + k], 1 - a)});
      for (uint32_t k = 0; k < f.count; ++k)
        acc.push_back({frame.means[f.first + k].first, a * frame.means[f.first + k].second, scaled(frame.moments[f.first + k], a)});
      std::stable_sort(acc.begin(), acc.end());
      Cell n{o.key, (1 - a) * o.rays + a * f.rays, uint32_t(out.means.size()), 0, o.updates + 1, update_index, 0.0};
      n.singletons = (1 - a) * o.singletons + a * f.singletons;
      for (const Blended& b : acc) {
        if (out.means.size() > n.first && out.means.back().first == b.light) {
          out.means.back().second += b.mean;
          out.moments.back().m1 += b.m.m1;
          out.moments.back().m2 += b.m.m2;
          out.moments.back().samples += b.m.samples;
        } else {
          out.means.emplace_back(b.light, b.mean);
          out.moments.push_back(b.m);
        }
      }
      n.count = uint32_t(out.means.size() - n.first);
      out.cells.push_back(n);
      ++i;
      ++j;
    }
  }
  *this = std::move(out);
}

LightCacheSampler::LightCacheSampler(const Scene& scene, const CellGrid& grid, const CellCredit& credits,
                                     std::span<const float> global, std::span<const float> bvh_weights,
                                     const LightCacheSettings& settings)
    : LightCacheSampler(scene, grid, LearntCells::from_credits(credits), global,
                        std::make_shared<const BVHLightSampler>(scene, bvh_weights), settings) {}

namespace {

using LightMeans = std::vector<std::pair<uint32_t, double>>;

// The learnt cells by key (open addressing over their indices: the build looks up each cell and its 26
// neighbours, and a binary search over thousands of cells missed the cache at every step)
class LearntIndex {
 public:
  explicit LearntIndex(const LearntCells& cells) : cells_(cells) {
    size_t n = 16;
    while (n < 2 * cells.cells.size()) n *= 2;
    keys_.assign(n, kNoCell);
    index_.assign(n, 0);
    mask_ = n - 1;
    for (size_t i = 0; i < cells.cells.size(); ++i) {
      size_t h = size_t(mix64(cells.cells[i].key)) & mask_;
      while (keys_[h] != kNoCell) h = (h + 1) & mask_;
      keys_[h] = cells.cells[i].key;
      index_[h] = uint32_t(i);
    }
  }
  // The learnt cell with `key`, or null.
  const LearntCells::Cell* find(uint64_t key) const {
    if (key == kNoCell) return nullptr;
    for (size_t h = size_t(mix64(key)) & mask_;; h = (h + 1) & mask_) {
      if (keys_[h] == key) return &cells_.cells[index_[h]];
      if (keys_[h] == kNoCell) return nullptr;
    }
  }

 private:
  const LearntCells& cells_;
  std::vector<uint64_t> keys_;
  std::vector<uint32_t> index_;
  size_t mask_ = 0;
};

// The keys the sampler builds cells for, ascending: the learnt cells and, with `dilate`, one ring more.
std::vector<uint64_t> cell_keys(const LearntCells& cells, const LearntIndex& index, bool dilate) {
  std::vector<uint64_t> order;
  order.reserve(cells.cells.size());
  for (const LearntCells::Cell& c : cells.cells) order.push_back(c.key);
  // One ring of cells more around what was learnt, in the plane of each cell's surface (a floor cell's
  // neighbours to the sides, not above and below), from the neighbours' means: render paths wander a
  // little beyond the estimation paths.
  if (dilate) {
    const size_t learnt_cells = order.size();
    for (size_t c = 0; c < learnt_cells; ++c) {
      const uint32_t face = uint32_t(order[c] & 7);
      if (face == 6) continue;
      const int axis = int(face / 2);
      for (int a = -1; a <= 1; ++a)
        for (int b = -1; b <= 1; ++b) {
          if (a == 0 && b == 0) continue;
          const int d[3] = {axis == 0 ? 0 : a, axis == 1 ? 0 : (axis == 0 ? a : b), axis == 2 ? 0 : b};
          const uint64_t k = CellGrid::neighbour(order[c], d[0], d[1], d[2]);
          if (k != kNoCell && !index.find(k)) order.push_back(k);
        }
    }
    std::sort(order.begin(), order.end());
    order.erase(std::unique(order.begin(), order.end()), order.end());
  }
  return order;
}

// Adds cell c's means (of lights that are on: global weight > 0) scaled by `scale` to acc.
void gather(const LearntCells& cells, const LearntCells::Cell& c, std::span<const float> global, double scale,
            LightMeans& acc) {
  for (uint32_t k = 0; k < c.count; ++k) {
    const auto& [light, m] = cells.means[c.first + k];
    if (light < global.size() && global[light] > 0 && m > 0) acc.emplace_back(light, m * scale);
  }
}

// The means cell `key` is built from into acc, ascending by light, one entry per light: its own
// (`own`, may be null) plus nw x the mean of its learnt neighbours' (each counted once), which go to
// `neighbours`. Returns the neighbours' rays, summed.
double gather_cell_means(const LearntCells& cells, const LearntIndex& index, uint64_t key, const LearntCells::Cell* own,
                         std::span<const float> global, double nw, LightMeans& acc,
                         std::vector<const LearntCells::Cell*>& neighbours) {
  acc.clear();
  if (own) gather(cells, *own, global, 1.0, acc);
  // The neighbours' mean, each neighbour counted once
  neighbours.clear();
  double neighbour_rays = 0;
  if (nw > 0)
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          if (dx == 0 && dy == 0 && dz == 0) continue;
          if (const LearntCells::Cell* n = index.find(CellGrid::neighbour(key, dx, dy, dz))) {
            neighbours.push_back(n);
            neighbour_rays += n->rays;
          }
        }
  const size_t present = neighbours.size();
  for (const LearntCells::Cell* n : neighbours) gather(cells, *n, global, nw / double(present), acc);
  std::sort(acc.begin(), acc.end());
  size_t out = 0;
  for (size_t k = 0; k < acc.size(); ++k) {
    if (out > 0 && acc[out - 1].first == acc[k].first) acc[out - 1].second += acc[k].second;
    else acc[out++] = acc[k];
  }
  acc.resize(out);
  return neighbour_rays;
}

// Keeps the strongest max_lights of acc (ties by light index), then ascending light for the pmf lookup.
void keep_strongest(LightMeans& acc, uint32_t max_lights) {
  if (acc.size() > max_lights) {
    std::nth_element(acc.begin(), acc.begin() + max_lights, acc.end(), [](const auto& a, const auto& b) {
      return a.second != b.second ? a.second > b.second : a.first < b.first;
    });
    acc.resize(max_lights);
    std::sort(acc.begin(), acc.end());
  }
}

}  // namespace

// The buffers the cells' build reuses from cell to cell.
struct LightCacheSampler::Scratch {
  const LearntIndex* index = nullptr;
  LightMeans acc;
  std::vector<float> w, cut_w;
  std::vector<const LearntCells::Cell*> neighbours;
};

// One cell as add_cell builds it, its entries and cut nodes counted from 0 (the constructor concatenates
// the cells in key order)
struct LightCacheSampler::Built {
  Cell c;
  std::vector<uint32_t> lights, cut_nodes;
  std::vector<NearNode> near;
  AliasTable table, cut_table;
};

LightCacheSampler::LightCacheSampler(const Scene& scene, const CellGrid& grid, const LearntCells& cells,
                                     std::span<const float> global, std::shared_ptr<const BVHLightSampler> bvh,
                                     const LightCacheSettings& settings)
    : grid_(grid), global_w_(global.begin(), global.end()), global_(global), bvh_(std::move(bvh)),
      floor_global_(std::clamp(settings.floor_global, 0.0f, 1.0f)), cut_floor_(settings.cut_floor) {
  CANDELA_CHECK(global.size() == scene.lights.size() && bvh_);
  // `cells` holds per cell its shadow rays and each light's mean credit per shadow ray aimed at it (what one ray
  // towards the light gives there on average, visibility included), ascending by key
  for (size_t i = 1; i < cells.cells.size(); ++i) CANDELA_CHECK(cells.cells[i - 1].key < cells.cells[i].key);
  // The cells: the learnt ones and the ring around them, each built on its own (in parallel: the frame
  // loop rebuilds them every frame), then laid out in key order, as one thread would
  const LearntIndex index(cells);
  const std::vector<uint64_t> order = cell_keys(cells, index, settings.dilate);
  std::vector<Built> built(order.size());
  tbb::enumerable_thread_specific<Scratch> scratch;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, order.size(), 32), [&](const tbb::blocked_range<size_t>& r) {
    Scratch& sc = scratch.local();
    sc.index = &index;
    for (size_t i = r.begin(); i < r.end(); ++i) add_cell(order[i], cells, global, settings, sc, built[i]);
  });
  cells_.reserve(order.size());
  tables_.reserve(order.size());
  cut_tables_.reserve(order.size());
  for (Built& b : built) {
    b.c.first = uint32_t(lights_.size());
    b.c.cut_first = uint32_t(cut_nodes_.size());
    b.c.near_first = uint32_t(near_.size());
    lights_.insert(lights_.end(), b.lights.begin(), b.lights.end());
    cut_nodes_.insert(cut_nodes_.end(), b.cut_nodes.begin(), b.cut_nodes.end());
    near_.insert(near_.end(), b.near.begin(), b.near.end());
    cells_.push_back(b.c);
    tables_.push_back(std::move(b.table));
    cut_tables_.push_back(std::move(b.cut_table));
  }
  build_hash(order);
}

void LightCacheSampler::add_cell(uint64_t key, const LearntCells& cells, std::span<const float> global,
                                 const LightCacheSettings& settings, Scratch& s, Built& b) const {
  const LearntCells::Cell* own = s.index->find(key);
  // What the cell's table is built from: its own means and its neighbours' mean
  const double nw = std::max(0.0f, settings.neighbour_weight);
  const double neighbour_rays = gather_cell_means(cells, *s.index, key, own, global, nw, s.acc, s.neighbours);
  const size_t present = s.neighbours.size();
  double kept_weight = 0, all_weight = 0;
  for (const auto& a : s.acc) all_weight += a.second;
  keep_strongest(s.acc, settings.max_lights);

  // The cell's table and its cut of the light BVH (the floor)
  Cell& c = b.c;
  add_table(b, s.acc, s.w, kept_weight);
  add_cut(b, key, settings.cut_nodes, s.cut_w);

  // The floor's weight: by what the cell knows, raised to its unseen share, then chosen by second moments
  // How much the cell knows: its own rays and (weighted) its neighbours' mean
  const double known = (own ? own->rays : 0.0) + (present > 0 ? nw * neighbour_rays / double(present) : 0.0);
  const double conf = std::max(0.0f, settings.confidence);
  c.floor = c.count == 0 ? 1.0f
                         : float(std::clamp(std::max(double(settings.floor), conf / (conf + known)), 1e-4, 1.0));
  // What the cell has not seen: the Good-Turing share of lights its rays never reached (lights aimed
  // at once over all its rays) plus the weight max_lights cut. Above `unseen`, the floor is at least
  // that share.
  const double unseen = (own && own->rays > 0 ? own->singletons / own->rays : 0.0) +
                        (all_weight > 0 ? std::max(0.0, 1.0 - kept_weight / all_weight) : 0.0);
  if (c.count > 0 && unseen > double(settings.unseen) && unseen > double(c.floor)) {
    c.raised = true;
    c.floor = float(std::clamp(unseen, 1e-4, 1.0));
  }
  if (settings.select && c.count > 0 && own && own->rays >= kSelectRays && !cells.moments.empty())
    select_floor(c, b.lights.data(), *own, cells, s.w, kept_weight);
}

void LightCacheSampler::add_table(Built& b, const LightMeans& acc, std::vector<float>& w, double& kept_weight) {
  w.clear();
  for (const auto& [light, m] : acc) {
    if (!(m > 0) || !std::isfinite(float(m))) continue;
    b.lights.push_back(light);
    w.push_back(float(m));
    kept_weight += m;
  }
  b.c.count = uint32_t(b.lights.size());
  b.table = AliasTable(w);
  if (b.table.size() == 0) {
    b.lights.clear();
    b.c.count = 0;
  }
}

void LightCacheSampler::add_cut(Built& b, uint64_t key, uint32_t nodes, std::vector<float>& cut_w) const {
  // The cell's cut of the light BVH: the floor, by each subtree's bound over the cell's ball
  const float cell_radius = 0.5f * std::sqrt(3.0f) * grid_.size;
  // (the near nodes apart: their weight is taken at the point)
  cut_w.clear();
  double far = 0;
  if (cut_floor_)
    for (const BVHLightSampler::CutNode& n : bvh_->cut(grid_.center(key), cell_radius, std::max(1u, nodes))) {
      if (n.near) b.near.push_back({uint32_t(b.cut_nodes.size())});
      b.cut_nodes.push_back(n.node);
      cut_w.push_back(n.near ? 0.0f : n.weight);
      if (!(n.near)) far += double(n.weight);
    }
  b.c.cut_count = uint32_t(b.cut_nodes.size());
  b.c.near_count = uint32_t(b.near.size());
  b.c.far_weight = float(std::min(far, double(std::numeric_limits<float>::max())));
  b.cut_table = AliasTable(cut_w);
  if (b.cut_table.size() == 0) b.c.far_weight = 0;
  if (b.cut_table.size() == 0 && b.near.empty()) {
    b.cut_nodes.clear();
    b.c.cut_count = 0;
  }
}

// Chooses cell c's floor weight among its rule's and 0.25, 0.5, 0.75 and 1 (the floor alone), by the
// second moment each would give the cell's learning rays: for a light l with per-ray moments
// m1 = E[C^2 / p], m2 = E[C^2 / p^2] (p the learning BVH's pmf, standing in for the floor's, which
// follows the same tree) and in-cell probability t, the floor at weight f gives about
// sum m1 / ((1 - f) t + f p~) with p~ = m1 / m2 (exact when p is constant over the cell). A light the
// cell saw on one ray only is scored as if it had not seen it (its table weight without its own mean):
// it stands in for the lights the cell never saw (Good-Turing), so the table is not trusted for
// knowing what it could not know.
void LightCacheSampler::select_floor(Cell& c, const uint32_t* cl, const LearntCells::Cell& own, const LearntCells& cells,
                                     const std::vector<float>& kept, double kept_weight) const {
  constexpr float kFloors[] = {0.25f, 0.5f, 0.75f, 1.0f};
  double score[5] = {0, 0, 0, 0, 0};
  float floors[5] = {c.floor, 0, 0, 0, 0};
  for (int k = 0; k < 4; ++k) floors[k + 1] = std::max(c.floor, kFloors[k]);
  for (uint32_t k = 0; k < own.count; ++k) {
    const uint32_t light = cells.means[own.first + k].first;
    const LearntCells::Moments& m = cells.moments[own.first + k];
    if (!(m.m1 > 0) || !(m.m2 > 0) || !(global_w_[light] > 0)) continue;
    const uint32_t* it = std::lower_bound(cl, cl + c.count, light);
    double t = it != cl + c.count && *it == light ? double(kept[size_t(it - cl)]) / kept_weight : 0.0;
    if (m.samples < 1.5 && t > 0) t = std::max(0.0, t - cells.means[own.first + k].second / kept_weight);
    const double p = m.m1 / m.m2;
    for (int f = 0; f < 5; ++f) score[f] += m.m1 / ((1 - double(floors[f])) * t + double(floors[f]) * p);
  }
  int pick = 0;
  for (int f = 1; f < 5; ++f)
    if (score[f] < score[pick]) pick = f;
  if (floors[pick] > c.floor) {
    c.raised = true;
    c.floor = floors[pick];
  }
}

void LightCacheSampler::build_hash(const std::vector<uint64_t>& order) {
  // The hash: open addressing with linear probing, at most half full
  size_t cap = 16;
  while (cap < 2 * cells_.size()) cap *= 2;
  keys_.assign(cap, kNoCell);
  slots_.assign(cap, 0);
  for (size_t i = 0; i < order.size(); ++i) {
    size_t s = slot_hash(order[i]) & (cap - 1);
    while (keys_[s] != kNoCell) s = (s + 1) & (cap - 1);
    keys_[s] = order[i];
    slots_[s] = uint32_t(i);
  }
}

int64_t LightCacheSampler::find(uint64_t key) const {
  if (key == kNoCell || cells_.empty()) return -1;
  const size_t mask = keys_.size() - 1;
  for (size_t s = slot_hash(key) & mask;; s = (s + 1) & mask) {
    if (keys_[s] == key) return slots_[s];
    if (keys_[s] == kNoCell) return -1;
  }
}

int64_t LightCacheSampler::cell_of(const Vec3f& p, const Vec3f& n) const { return find(grid_.key(p, n)); }

std::span<const uint32_t> LightCacheSampler::cell_lights(int64_t cell) const {
  if (cell < 0 || size_t(cell) >= cells_.size()) return {};
  return std::span<const uint32_t>(lights_).subspan(cells_[cell].first, cells_[cell].count);
}

float LightCacheSampler::in_cell_pmf(const Cell& c, uint32_t light) const {
  const auto begin = lights_.begin() + c.first, end = begin + c.count;
  auto it = std::lower_bound(begin, end, light);
  if (it == end || *it != light) return 0;
  return tables_[&c - cells_.data()].pmf(uint32_t(it - begin));
}

float LightCacheSampler::pmf_in(int64_t ci, const LightSampleContext& ctx, uint32_t light, float below,
                                const CutAt* at) const {
  const Cell& c = cells_[size_t(ci)];
  const float f = c.floor;
  float floor_pmf = cut_pmf(ci, ctx, light, below, at);
  if (floor_global_ > 0) floor_pmf = (1 - floor_global_) * floor_pmf + floor_global_ * global_.pmf(light);
  return (1 - f) * in_cell_pmf(c, light) + f * floor_pmf;
}

float LightCacheSampler::floor_pmf(const LightSampleContext& ctx, uint32_t light) const {
  const int64_t ci = find(grid_.key(ctx.p, ctx.n));
  if (ci < 0) return 0.0f;
  float q = cut_pmf(ci, ctx, light);
  if (floor_global_ > 0) q = (1 - floor_global_) * q + floor_global_ * global_.pmf(light);
  return q;
}

std::optional<SampledLight> LightCacheSampler::sample(float u, const LightSampleContext& ctx) const {
  const int64_t ci = find(grid_.key(ctx.p, ctx.n));
  if (ci < 0) return bvh_->sample(u, ctx);
  const Cell& c = cells_[size_t(ci)];
  const float f = c.floor;
  std::optional<uint32_t> light;
  float below = -1;  // the tree's pmf below the cut node, when the floor's cut chose
  CutAt at;          // and the cut's weights at ctx
  if (u >= f) {
    if (auto t = tables_[size_t(ci)].sample(std::min((u - f) / (1 - f), kOneMinusEpsilon))) light = lights_[c.first + t->index];
  } else {
    float v = std::min(u / f, kOneMinusEpsilon);
    if (v < floor_global_) {
      if (auto g = global_.sample(std::min(v / floor_global_, kOneMinusEpsilon))) light = g->index;
    } else {
      v = floor_global_ > 0 ? std::min((v - floor_global_) / (1 - floor_global_), kOneMinusEpsilon) : v;
      // The floor: a subtree of the cell's cut by its bound, then the tree's descent below it at ctx (or
      // the whole tree's descent)
      float v_below = v;
      std::optional<SampledLight> b;
      const float p_inf = cut_floor_ ? bvh_->infinite_share() : 0.0f;
      if (!cut_floor_) {
        b = bvh_->sample(v, ctx);
      } else if (p_inf > 0 && v < p_inf) {  // a light at infinity (cut_pmf gives its pmf)
        if (auto i = bvh_->sample_infinite(std::min(v / p_inf, kOneMinusEpsilon))) light = i->light;
      } else {
        if (p_inf > 0) v = std::min((v - p_inf) / (1 - p_inf), kOneMinusEpsilon);
        if (auto k = sample_cut(ci, v, ctx, v_below, at)) b = bvh_->sample_below(cut_nodes_[c.cut_first + *k], v_below, ctx);
      }
      if (b) {
        light = b->light;
        below = b->pmf;
      }
    }
  }
  if (!light) return std::nullopt;
  // The pmf is pmf()'s own expression (and the descent's pmf pmf_below's, bit for bit), so the twins
  // agree bit for bit
  const float pmf = pmf_in(ci, ctx, *light, below, below >= 0 && at.k >= 0 ? &at : nullptr);
  if (!(pmf > 0)) return std::nullopt;
  return SampledLight{*light, pmf};
}

float LightCacheSampler::pmf(const LightSampleContext& ctx, uint32_t light) const {
  const int64_t ci = find(grid_.key(ctx.p, ctx.n));
  if (ci < 0) return bvh_->pmf(ctx, light);
  return pmf_in(ci, ctx, light);
}

std::optional<SampledLight> LightCacheSampler::sample_emitter(float u) const {
  auto g = global_.sample(u);
  if (!g) return std::nullopt;
  return SampledLight{g->index, g->pmf};
}

LightCacheStats LightCacheSampler::stats() const {
  LightCacheStats s;
  s.cells = cells_.size();
  s.entries = lights_.size();
  s.cut_nodes = cut_nodes_.size();
  s.near_nodes = near_.size();
  for (const Cell& c : cells_) {
    s.raised_floor_cells += c.raised;
    s.floor_only_cells += c.floor >= 1;
  }
  s.cell_size = grid_.size;
  // An alias bin is 12 bytes; a cut node 4 more (its index)
  s.bytes = keys_.size() * (sizeof(uint64_t) + sizeof(uint32_t)) + cells_.size() * (sizeof(Cell) + 2 * sizeof(AliasTable)) +
            lights_.size() * (sizeof(uint32_t) + 3 * sizeof(float)) + cut_nodes_.size() * (sizeof(uint32_t) + 3 * sizeof(float)) +
            near_.size() * sizeof(NearNode);
  return s;
}

}  // namespace candela
