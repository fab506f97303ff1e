#include "film/splat.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace candela {

namespace {

// Saturation limit of one pixel sum: 2^64 - 1 would also work, but a limit well below it leaves the
// conversion of a single huge splat exact.
constexpr uint64_t kMaxSum = uint64_t(1) << 63;

// Fixed-point value of one non-negative finite component, rounded to nearest, clamped to kMaxSum.
uint64_t to_fixed(float v) {
  double f = std::nearbyint(double(v) * SplatFilm::kUnitsPerRadiance);
  if (!(f < 9.2e18)) return kMaxSum;  // also catches +Inf (callers reject NaN and Inf first)
  return std::min(uint64_t(f), kMaxSum);
}

void saturating_add(std::atomic<uint64_t>& a, uint64_t v) {
  if (v == 0) return;
  uint64_t old = a.load(std::memory_order_relaxed);
  for (;;) {
    uint64_t next = old >= kMaxSum - std::min(v, kMaxSum) ? kMaxSum : old + v;
    if (a.compare_exchange_weak(old, next, std::memory_order_relaxed)) return;
  }
}

}  // namespace

SplatFilm::SplatFilm(int width, int height)
    : width_(width), height_(height), sums_(new std::atomic<uint64_t>[3 * size_t(width) * size_t(height)]) {
  clear();
}

bool SplatFilm::add(float x, float y, const Vec3f& L) {
  if (!(x >= 0 && y >= 0 && x < float(width_) && y < float(height_))) return false;
  return add_pixel(std::min(int(x), width_ - 1), std::min(int(y), height_ - 1), L);
}

bool SplatFilm::add_pixel(int px, int py, const Vec3f& L) {
  if (px < 0 || py < 0 || px >= width_ || py >= height_) return false;
  if (!is_finite(L) || L.x < 0 || L.y < 0 || L.z < 0) return false;
  std::atomic<uint64_t>* p = &sums_[3 * (size_t(py) * size_t(width_) + size_t(px))];
  for (int c = 0; c < 3; ++c) saturating_add(p[c], to_fixed(L[c]));
  return true;
}

Vec3f SplatFilm::sum(int px, int py) const {
  const std::atomic<uint64_t>* p = &sums_[3 * (size_t(py) * size_t(width_) + size_t(px))];
  Vec3f r;
  for (int c = 0; c < 3; ++c) r[c] = float(double(p[c].load(std::memory_order_relaxed)) / kUnitsPerRadiance);
  return r;
}

Image SplatFilm::image(double scale) const {
  Image img(width_, height_);
  const double k = scale / kUnitsPerRadiance;
  for (size_t i = 0; i < img.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) img.pixels[i][c] = float(double(sums_[3 * i + size_t(c)].load(std::memory_order_relaxed)) * k);
  return img;
}

void SplatFilm::clear() {
  const size_t n = 3 * size_t(width_) * size_t(height_);
  for (size_t i = 0; i < n; ++i) sums_[i].store(0, std::memory_order_relaxed);
}

std::vector<uint64_t> SplatFilm::raw() const {
  std::vector<uint64_t> out(3 * size_t(width_) * size_t(height_));
  for (size_t i = 0; i < out.size(); ++i) out[i] = sums_[i].load(std::memory_order_relaxed);
  return out;
}

void SplatFilm::set_raw(std::span<const uint64_t> sums) {
  if (sums.size() != 3 * size_t(width_) * size_t(height_)) throw std::invalid_argument("splat data does not match the image size");
  for (size_t i = 0; i < sums.size(); ++i) sums_[i].store(sums[i], std::memory_order_relaxed);
}

}  // namespace candela
