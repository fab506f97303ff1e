#include "lights/frame_estimate.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace candela {

void TileCredit::add(uint32_t light, int64_t sum, uint32_t samples, uint32_t hits) {
  if (sum == 0 && samples == 0) return;
  // Consecutive credits to the same light (the common case: a pixel's path credits one light at a
  // time) extend the last entry instead of appending.
  if (!entries_.empty() && entries_.back().light == light) {
    entries_.back().sum += sum;
    entries_.back().samples += samples;
    entries_.back().hits += hits;
    return;
  }
  entries_.push_back({light, sum, samples, hits});
}

void TileCredit::finish() {
  std::sort(entries_.begin(), entries_.end(), [](const Entry& a, const Entry& b) { return a.light < b.light; });
  size_t out = 0;
  for (size_t i = 0; i < entries_.size(); ++i) {
    if (out > 0 && entries_[out - 1].light == entries_[i].light) {
      entries_[out - 1].sum += entries_[i].sum;
      entries_[out - 1].samples += entries_[i].samples;
      entries_[out - 1].hits += entries_[i].hits;
    } else {
      entries_[out++] = entries_[i];
    }
  }
  entries_.resize(out);
  cells.finish();
}

void FrameEstimate::merge(const TileCredit& tile) {
  paths += tile.paths();
  for (const auto& e : tile.entries()) {
    CANDELA_CHECK(e.light < sum.size());
    sum[e.light] += e.sum;
    samples[e.light] += e.samples;
    hits[e.light] += e.hits;
  }
}

int64_t FrameEstimate::total() const {
  int64_t t = 0;
  for (int64_t s : sum) t += s;
  return t;
}

LightPdf::LightPdf(std::span<const float> initial) : p_(initial.size(), 0.0) {
  double total = 0;
  for (float w : initial) total += w > 0 ? double(w) : 0.0;
  for (size_t i = 0; i < p_.size(); ++i)
    p_[i] = total > 0 ? (initial[i] > 0 ? double(initial[i]) / total : 0.0) : 1.0 / double(p_.size());
}

double LightPdf::update(const FrameEstimate& est, double alpha, const PdfAttack* attack) {
  CANDELA_CHECK(est.sum.size() == p_.size());
  lifted_ = 0;
  const int64_t total = est.total();
  if (total <= 0) return 0.0;
  alpha = std::max(alpha, 1.0 / double(updates_ + 1));
  ++updates_;
  const double inv = 1.0 / double(total);
  std::vector<double> next(p_.size());
  double sum = 0;
  for (size_t i = 0; i < p_.size(); ++i) {
    const double fresh = double(est.sum[i]) * inv;
    next[i] = alpha * fresh + (1 - alpha) * p_[i];
    // Fast attack: the fresh share is above the smoothed one by more than z of its own noise
    if (attack && est.hits.size() == p_.size() && est.hits[i] >= attack->min_hits &&
        fresh - next[i] > attack->z * fresh / std::sqrt(double(est.hits[i]))) {
      next[i] = fresh;
      ++lifted_;
    }
    sum += next[i];
  }
  double tv = 0;
  for (size_t i = 0; i < p_.size(); ++i) {
    const double v = next[i] / sum;
    tv += std::abs(v - p_[i]);
    p_[i] = v;
  }
  return 0.5 * tv;
}

double total_variation(std::span<const double> a, std::span<const double> b) {
  CANDELA_CHECK(a.size() == b.size());
  double tv = 0;
  for (size_t i = 0; i < a.size(); ++i) tv += std::abs(a[i] - b[i]);
  return 0.5 * tv;
}

}  // namespace candela
