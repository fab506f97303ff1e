#include "integrators/guide/guide.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "lights/frame_estimate.h"

namespace candela {

namespace {

// A cell's frame: its normal class's axis is the local z (the polar axis of the square), the other two
// world axes local x and y. Component permutations and sign flips only: exact both ways.
Vec3f to_local(uint32_t face, const Vec3f& w) {
  switch (face) {
    case 0: return {w.y, w.z, w.x};
    case 1: return {w.y, w.z, -w.x};
    case 2: return {w.z, w.x, w.y};
    case 3: return {w.z, w.x, -w.y};
    case 5: return {w.x, w.y, -w.z};
    default: return w;  // +z, and "no surface"
  }
}

Vec3f to_world(uint32_t face, const Vec3f& l) {
  switch (face) {
    case 0: return {l.z, l.x, l.y};
    case 1: return {-l.z, l.x, l.y};
    case 2: return {l.y, l.z, l.x};
    case 3: return {l.y, -l.z, l.x};
    case 5: return {l.x, l.y, -l.z};
    default: return l;
  }
}

uint32_t bin_index(float v) { return std::min(uint32_t(std::max(v, 0.0f) * float(kGuideBins)), kGuideBins - 1); }

uint64_t slot_hash(uint64_t key) { return mix64(key ^ 0x9d1de5ull); }

// Morton (Z-order) codes of bins: bit b of ix goes to bit 2b, bit b of iy to bit 2b + 1, so that the
// four children of a quadtree node, in the order x low/y low, x high/y low, x low/y high, x high/y high,
// are four consecutive ranges of codes.
uint32_t spread_bits(uint32_t v) {
  uint32_t r = 0;
  for (int b = 0; b < kGuideLevels; ++b) r |= ((v >> b) & 1u) << (2 * b);
  return r;
}
uint32_t morton_of_bin(uint32_t bin) { return spread_bits(bin % kGuideBins) | (spread_bits(bin / kGuideBins) << 1); }
// The x coordinate of a code (the y coordinate: morton_x(code >> 1))
uint32_t morton_x(uint32_t code) {
  uint32_t r = 0;
  for (int b = 0; b < kGuideLevels; ++b) r |= ((code >> (2 * b)) & 1u) << b;
  return r;
}

}  // namespace

Vec2f guide_square(uint32_t face, const Vec3f& w) {
  const Vec3f l = to_local(face, w);
  const float x = std::clamp(0.5f * (1 + l.z), 0.0f, 1.0f);
  float phi = std::atan2(l.y, l.x);
  if (phi < 0) phi += 2 * kPi;
  return {x, std::clamp(phi * kInv2Pi, 0.0f, 1.0f)};
}

Vec3f guide_direction(uint32_t face, Vec2f xy) {
  const float z = std::clamp(2 * xy.x - 1, -1.0f, 1.0f);
  const float r = std::sqrt(std::max(0.0f, 1 - z * z));
  const float phi = 2 * kPi * xy.y;
  return to_world(face, {r * std::cos(phi), r * std::sin(phi), z});
}

uint32_t guide_bin(uint32_t face, const Vec3f& w) {
  const Vec2f s = guide_square(face, w);
  return bin_index(s.x) + kGuideBins * bin_index(s.y);
}

// ---- GuideCredit ----

void GuideCredit::add(uint64_t key, uint32_t bin, double value) {
  if (key == kNoCell || bin > kGuideRadianceBin) return;
  entries_.push_back(Entry{key, bin, 1, credit_to_fixed(value)});
}

void GuideCredit::merge(const GuideCredit& other) {
  entries_.insert(entries_.end(), other.entries_.begin(), other.entries_.end());
}

void GuideCredit::finish() {
  std::sort(entries_.begin(), entries_.end(),
            [](const Entry& a, const Entry& b) { return a.key != b.key ? a.key < b.key : a.bin < b.bin; });
  size_t out = 0;
  for (size_t i = 0; i < entries_.size(); ++i) {
    if (out > 0 && entries_[out - 1].key == entries_[i].key && entries_[out - 1].bin == entries_[i].bin) {
      entries_[out - 1].sum += entries_[i].sum;
      entries_[out - 1].samples += entries_[i].samples;
    } else {
      entries_[out++] = entries_[i];
    }
  }
  entries_.resize(out);
}

void GuideCredit::merge_finished(const GuideCredit& other) {
  std::vector<Entry> out;
  out.reserve(entries_.size() + other.entries_.size());
  auto less = [](const Entry& a, const Entry& b) { return a.key != b.key ? a.key < b.key : a.bin < b.bin; };
  size_t i = 0, j = 0;
  while (i < entries_.size() || j < other.entries_.size()) {
    if (j == other.entries_.size() || (i < entries_.size() && less(entries_[i], other.entries_[j]))) {
      out.push_back(entries_[i++]);
    } else if (i == entries_.size() || less(other.entries_[j], entries_[i])) {
      out.push_back(other.entries_[j++]);
    } else {
      Entry e = entries_[i++];
      e.sum += other.entries_[j].sum;
      e.samples += other.entries_[j++].samples;
      out.push_back(e);
    }
  }
  entries_ = std::move(out);
}

uint64_t GuideCredit::samples() const {
  uint64_t n = 0;
  for (const Entry& e : entries_) n += e.samples;
  return n;
}

// ---- PathGuide ----

namespace {

// A learnt cell: its range of entries
struct Range {
  uint64_t key;
  size_t first, last;
};

// The learnt cells of entries e (ascending by key, then bin), in order; adds their bounce samples
// (arrivals left out) to `samples`.
std::vector<Range> learnt_ranges(std::span<const GuideCredit::Entry> e, uint64_t& samples) {
  std::vector<Range> ranges;
  for (size_t i = 0; i < e.size();) {
    size_t j = i;
    for (; j < e.size() && e[j].key == e[i].key; ++j) samples += e[j].bin == kGuideRadianceBin ? 0 : e[j].samples;
    ranges.push_back({e[i].key, i, j});
    i = j;
  }
  return ranges;
}

const Range* find_range(const std::vector<Range>& ranges, uint64_t key) {
  auto it = std::lower_bound(ranges.begin(), ranges.end(), key, [](const Range& r, uint64_t k) { return r.key < k; });
  return it != ranges.end() && it->key == key ? &*it : nullptr;
}

// A cell's pooled histogram, dense, indexed by the bins' Morton codes (x's bit below y's at each
// level), so that every quadtree node is a contiguous range of codes; prefix sums give each node's sums,
// and the sums of the arrivals (the cell's radiance)
constexpr uint32_t kCodes = kGuideBins * kGuideBins;
struct Histogram {
  std::vector<double> energy = std::vector<double>(kCodes + 1, 0.0);  // then prefix sums: [code] = sum below code
  std::vector<double> count = std::vector<double>(kCodes + 1, 0.0);
  double radiance_sum = 0, radiance_count = 0;  // the arrivals'
};

// Fills h for cell `own`: its samples and its neighbours' (same normal class) at weight nw each (`pool`
// a reused buffer).
void pool_samples(std::span<const GuideCredit::Entry> e, const std::vector<Range>& ranges, const Range& own,
                  double nw, std::vector<const Range*>& pool, Histogram& h) {
  pool.assign(1, &own);
  if (nw > 0)
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz)
          if (dx != 0 || dy != 0 || dz != 0)
            if (const Range* n = find_range(ranges, CellGrid::neighbour(own.key, dx, dy, dz))) pool.push_back(n);
  std::fill(h.energy.begin(), h.energy.end(), 0.0);
  std::fill(h.count.begin(), h.count.end(), 0.0);
  h.radiance_sum = 0;
  h.radiance_count = 0;
  for (const Range* r : pool) {
    const double w = r == &own ? 1.0 : nw;
    for (size_t k = r->first; k < r->last; ++k) {
      const double v = w * double(e[k].sum) / kCreditScale, c = w * double(e[k].samples);
      if (e[k].bin == kGuideRadianceBin) {
        h.radiance_sum += v;
        h.radiance_count += c;
      } else {
        const uint32_t code = morton_of_bin(e[k].bin);
        h.energy[code + 1] += v;
        h.count[code + 1] += c;
      }
    }
  }
  for (uint32_t k = 1; k <= kCodes; ++k) {
    h.energy[k] += h.energy[k - 1];
    h.count[k] += h.count[k - 1];
  }
}

}  // namespace

// The buffers the quadtrees' build reuses from cell to cell.
struct PathGuide::TreeScratch {
  std::vector<float> leaf_w;
  std::vector<uint32_t> leaf_node;
  struct Todo {
    uint32_t node;
    int level;
    uint32_t prefix;  // the node's Morton prefix at its level: codes [prefix << shift, (prefix + 1) << shift)
  };
  std::vector<Todo> todo;
};

PathGuide::PathGuide(const CellGrid& grid, const GuideCredit& credits, const GuideSettings& settings)
    : grid_(grid), alpha_(std::clamp(settings.alpha, 0.0f, 0.99f)), rr_(settings.rr), rr_threshold_(settings.rr_threshold),
      rr_min_(settings.rr_min) {
  const std::span<const GuideCredit::Entry> e = credits.entries();
  for (size_t i = 1; i < e.size(); ++i)
    CANDELA_CHECK(e[i - 1].key < e[i].key || (e[i - 1].key == e[i].key && e[i - 1].bin < e[i].bin));
  // The learnt cells: each one's range of entries
  const std::vector<Range> ranges = learnt_ranges(e, samples_);
  learnt_cells_ = ranges.size();

  const double nw = std::max(0.0f, settings.neighbour_weight);
  std::vector<uint64_t> keys;
  Histogram h;
  std::vector<const Range*> pool;
  TreeScratch scratch;
  for (const Range& own : ranges) {
    // The cell's samples, and its neighbours' (same normal class) at weight nw each
    pool_samples(e, ranges, own, nw, pool, h);
    Cell cell;
    cell.face = uint32_t(own.key & 7);
    cell.radiance = h.radiance_count >= double(settings.min_radiance_samples) ? float(h.radiance_sum / h.radiance_count) : -1.0f;
    // Its directions' quadtree, once it has enough samples
    AliasTable table = build_tree(cell, h.energy, h.count, settings, scratch);
    if (cell.leaf_count == 0 && cell.radiance < 0) continue;  // knows nothing yet
    keys.push_back(own.key);
    cells_.push_back(cell);
    tables_.push_back(std::move(table));
  }
  build_hash(keys);
}

AliasTable PathGuide::build_tree(Cell& cell, const std::vector<double>& energy, const std::vector<double>& count,
                                 const GuideSettings& settings, TreeScratch& h) {
  const double total = energy[kCodes];
  AliasTable table;
  if (!(count[kCodes] >= double(settings.min_samples) && total > 0 && std::isfinite(total))) return table;
  // Müller's quadtree (2017, sec. 5.2): split a node while it holds more than `split` of the energy
  // and enough samples to say so, down to the bins
  cell.root = uint32_t(nodes_.size());
  cell.leaf_first = uint32_t(leaves_.size());
  nodes_.push_back(Node{});
  h.leaf_w.clear();
  h.leaf_node.clear();
  h.todo.assign(1, TreeScratch::Todo{cell.root, 0, 0});
  while (!h.todo.empty()) {
    const TreeScratch::Todo t = h.todo.back();
    h.todo.pop_back();
    const int shift = 2 * (kGuideLevels - t.level);
    const uint32_t lo = t.prefix << shift, hi = (t.prefix + 1) << shift;
    const double en = energy[hi] - energy[lo], cn = count[hi] - count[lo];
    if (t.level < kGuideLevels && en > double(settings.split) * total && cn >= double(settings.split_samples)) {
      const uint32_t first = uint32_t(nodes_.size());
      nodes_[t.node].child = first;
      nodes_.resize(nodes_.size() + 4);
      for (uint32_t c = 0; c < 4; ++c) h.todo.push_back({first + c, t.level + 1, 4 * t.prefix + c});
    } else if (en > 0) {
      leaves_.push_back(Leaf{uint16_t(morton_x(lo)), uint16_t(morton_x(lo >> 1)), uint16_t(kGuideBins >> t.level)});
      h.leaf_w.push_back(float(en / total));
      h.leaf_node.push_back(t.node);
    }
  }
  table = AliasTable(h.leaf_w);
  if (table.size() == 0) {  // every weight rounded to zero: the cell guides nothing
    nodes_.resize(cell.root);
    leaves_.resize(cell.leaf_first);
  } else {
    cell.leaf_count = uint32_t(leaves_.size() - cell.leaf_first);
    // A leaf's density in the square: its probability (the alias table's own) over its area
    for (uint32_t k = 0; k < cell.leaf_count; ++k) {
      const float side = float(leaves_[cell.leaf_first + k].size) / float(kGuideBins);
      nodes_[h.leaf_node[k]].density = table.pmf(k) / (side * side);
    }
    ++guided_cells_;
  }
  return table;
}

void PathGuide::build_hash(const std::vector<uint64_t>& keys) {
  // The hash: open addressing with linear probing, at most half full
  size_t cap = 16;
  while (cap < 2 * cells_.size()) cap *= 2;
  keys_.assign(cap, kNoCell);
  slots_.assign(cap, 0);
  for (size_t i = 0; i < keys.size(); ++i) {
    size_t s = slot_hash(keys[i]) & (cap - 1);
    while (keys_[s] != kNoCell) s = (s + 1) & (cap - 1);
    keys_[s] = keys[i];
    slots_[s] = uint32_t(i);
  }
}

int64_t PathGuide::find(uint64_t key) const {
  if (key == kNoCell || cells_.empty()) return -1;
  const size_t mask = keys_.size() - 1;
  for (size_t s = slot_hash(key) & mask;; s = (s + 1) & mask) {
    if (keys_[s] == key) return slots_[s];
    if (keys_[s] == kNoCell) return -1;
  }
}

int64_t PathGuide::cell_of(const Vec3f& p, const Vec3f& ng) const { return find(grid_.key(p, ng)); }

float PathGuide::pdf(int64_t cell, const Vec3f& wi) const {
  if (!guided(cell)) return 0.0f;
  const Cell& c = cells_[size_t(cell)];
  const Vec2f s = guide_square(c.face, wi);
  const uint32_t ix = bin_index(s.x), iy = bin_index(s.y);
  // Down the tree by the bits of the bin, from the top
  const Node* n = &nodes_[c.root];
  for (int bit = kGuideLevels - 1; n->child != 0; --bit) n = &nodes_[n->child + (((ix >> bit) & 1) | (((iy >> bit) & 1) << 1))];
  return n->density * kInv4Pi;
}

std::optional<PathGuide::Sample> PathGuide::sample(int64_t cell, Vec2f u) const {
  if (!guided(cell)) return std::nullopt;
  const Cell& c = cells_[size_t(cell)];
  float ux = 0;
  const auto k = tables_[size_t(cell)].sample(u.x, &ux);
  if (!k) return std::nullopt;
  const Leaf& leaf = leaves_[c.leaf_first + k->index];
  const Vec2f xy((float(leaf.ix) + ux * float(leaf.size)) / float(kGuideBins),
                 (float(leaf.iy) + u.y * float(leaf.size)) / float(kGuideBins));
  const Vec3f wi = guide_direction(c.face, xy);
  const float p = pdf(cell, wi);
  if (!(p > 0)) return std::nullopt;
  return Sample{wi, p};
}

GuideStats PathGuide::stats() const {
  GuideStats s;
  s.cells = guided_cells_;
  s.radiance_cells = cells_.size();
  s.learnt_cells = learnt_cells_;
  s.nodes = nodes_.size();
  s.leaves = leaves_.size();
  s.samples = samples_;
  s.cell_size = grid_.size;
  // An alias bin is 12 bytes (AliasTable::Bin)
  s.bytes = keys_.size() * (sizeof(uint64_t) + sizeof(uint32_t)) + cells_.size() * (sizeof(Cell) + sizeof(AliasTable)) +
            nodes_.size() * sizeof(Node) + leaves_.size() * (sizeof(Leaf) + 3 * sizeof(float));
  return s;
}

// ---- GuidedBSDF ----

GuidedBSDF::GuidedBSDF(const BSDF& bsdf, const PathGuide* guide, int64_t cell, float alpha)
    : bsdf_(bsdf), guide_(guide), cell_(cell),
      alpha_(guide && guide->guided(cell) && !bsdf.is_specular() ? std::clamp(alpha, 0.0f, 0.99f) : 0.0f) {}

float GuidedBSDF::pdf(const Vec3f& wo, const Vec3f& wi) const {
  const float pb = bsdf_.pdf(wo, wi);
  if (!guided()) return pb;
  return alpha_ * guide_->pdf(cell_, wi) + (1 - alpha_) * pb;
}

std::optional<BSDFSample> GuidedBSDF::sample(const Vec3f& wo, float u_choice, Vec2f u) const {
  if (!guided()) return bsdf_.sample(wo, u);
  BSDFSample s;
  if (u_choice < alpha_) {
    const auto g = guide_->sample(cell_, u);
    if (!g) return std::nullopt;
    s.wi = g->wi;
    s.f = bsdf_.f(wo, s.wi);
    if (is_black(s.f)) return std::nullopt;  // below the surface: carries nothing
  } else {
    const auto b = bsdf_.sample(wo, u);
    if (!b) return std::nullopt;
    s = *b;  // b->f is bsdf_.f(wo, wi)
  }
  // The mixture's density, by pdf()'s own expression whichever component drew wi
  s.pdf = pdf(wo, s.wi);
  if (!(s.pdf > 0) || !std::isfinite(s.pdf)) return std::nullopt;
  return s;
}

}  // namespace candela
