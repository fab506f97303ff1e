#include "core/sampling.h"

#include <numeric>

namespace candela {

Vec2f sample_concentric_disk(Vec2f u) {
  float ox = 2 * u.x - 1, oy = 2 * u.y - 1;
  if (ox == 0 && oy == 0) return {0, 0};
  float r, theta;
  if (std::abs(ox) > std::abs(oy)) {
    r = ox;
    theta = (kPi / 4) * (oy / ox);
  } else {
    r = oy;
    theta = kPi / 2 - (kPi / 4) * (ox / oy);
  }
  return {r * std::cos(theta), r * std::sin(theta)};
}

Vec3f sample_cosine_hemisphere(Vec2f u) {
  Vec2f d = sample_concentric_disk(u);
  float z = safe_sqrt(1 - d.x * d.x - d.y * d.y);
  return {d.x, d.y, z};
}

Vec3f sample_uniform_cone(Vec2f u, float cos_max) {
  // 1 - cos(theta) is uniform in [0, 1 - cos_max]; sin(theta) from it keeps narrow cones (the sun's
  // 0.27 degrees) accurate
  const float t = u.x * (1 - cos_max);
  const float cos_theta = 1 - t;
  const float sin_theta = safe_sqrt(t * (2 - t));
  const float phi = 2 * kPi * u.y;
  return {sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta};
}

Vec3f sample_uniform_sphere(Vec2f u) {
  float z = 1 - 2 * u.x;
  float r = safe_sqrt(1 - z * z);
  float phi = 2 * kPi * u.y;
  return {r * std::cos(phi), r * std::sin(phi), z};
}

Vec2f sample_uniform_triangle(Vec2f u) {
  // Heitz 2019, "A low-distortion map between triangle and square".
  float b0, b1;
  if (u.x < u.y) {
    b0 = u.x / 2;
    b1 = u.y - b0;
  } else {
    b1 = u.y / 2;
    b0 = u.x - b1;
  }
  return {b0, b1};
}

AliasTable::AliasTable(std::span<const float> weights) {
  double sum = 0;
  for (float w : weights) {
    if (!(w >= 0) || !std::isfinite(w)) return;
    sum += double(w);
  }
  if (!(sum > 0)) return;
  const size_t n = weights.size();
  bins_.resize(n);
  std::vector<double> scaled(n);
  std::vector<uint32_t> small, large;
  for (size_t i = 0; i < n; ++i) {
    bins_[i].p = float(double(weights[i]) / sum);
    scaled[i] = double(weights[i]) / sum * double(n);
    (scaled[i] < 1.0 ? small : large).push_back(uint32_t(i));
  }
  // Vose's algorithm: pair each under-full bin with an over-full one.
  while (!small.empty() && !large.empty()) {
    uint32_t s = small.back(), l = large.back();
    small.pop_back();
    bins_[s].q = float(scaled[s]);
    bins_[s].alias = l;
    scaled[l] -= 1.0 - scaled[s];
    if (scaled[l] < 1.0) {
      large.pop_back();
      small.push_back(l);
    }
  }
  // What remains is full up to rounding.
  for (uint32_t i : small) { bins_[i].q = 1; bins_[i].alias = i; }
  for (uint32_t i : large) { bins_[i].q = 1; bins_[i].alias = i; }
}

std::optional<AliasTable::Sample> AliasTable::sample(float u, float* u_remapped) const {
  if (bins_.empty()) return std::nullopt;
  const size_t n = bins_.size();
  size_t offset = std::min<size_t>(size_t(u * float(n)), n - 1);
  float up = std::min(u * float(n) - float(offset), kOneMinusEpsilon);
  const float q = bins_[offset].q;
  uint32_t index = up < q ? uint32_t(offset) : bins_[offset].alias;
  if (u_remapped) *u_remapped = std::min(up < q ? up / q : (up - q) / (1 - q), kOneMinusEpsilon);
  // An index of zero probability can only come back through rounding in q; never return it.
  if (bins_[index].p == 0) index = uint32_t(offset);
  if (bins_[index].p == 0) return std::nullopt;
  return Sample{index, bins_[index].p};
}

Distribution1D::Distribution1D(std::span<const float> weights) {
  const size_t n = weights.size();
  cdf.assign(n + 1, 0.0f);
  double acc = 0;
  std::vector<double> c(n + 1, 0.0);
  for (size_t i = 0; i < n; ++i) {
    acc += double(std::max(0.0f, weights[i]));
    c[i + 1] = acc;
  }
  total = float(acc);
  for (size_t i = 1; i <= n; ++i) cdf[i] = acc > 0 ? float(c[i] / acc) : float(i) / float(n);
  if (n > 0) cdf[n] = 1.0f;
}

uint32_t Distribution1D::sample(float u, float* u_remapped) const {
  // First index i with cdf[i + 1] > u.
  size_t n = size();
  size_t lo = 0, hi = n;
  while (lo < hi) {
    size_t mid = (lo + hi) / 2;
    if (cdf[mid + 1] <= u) lo = mid + 1;
    else hi = mid;
  }
  size_t i = std::min(lo, n - 1);
  // Skip zero-width cells that rounding may land on.
  while (i + 1 < n && cdf[i + 1] == cdf[i]) ++i;
  if (u_remapped) {
    float w = cdf[i + 1] - cdf[i];
    *u_remapped = w > 0 ? std::min((u - cdf[i]) / w, kOneMinusEpsilon) : 0.0f;
  }
  return uint32_t(i);
}

}  // namespace candela
