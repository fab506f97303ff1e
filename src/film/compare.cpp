#include "film/compare.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

namespace candela {

namespace {

void check_same_size(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height)
    throw_user_error("image sizes differ: {}x{} vs {}x{}", a.width, a.height, b.width, b.height);
}

}  // namespace

ImageComparison compare_images(const Image& a, const Image& b) {
  check_same_size(a, b);
  ImageComparison r;
  r.width = a.width;
  r.height = a.height;
  const std::size_t n = a.pixels.size() * 3;
  if (n == 0) return r;

  double sq = 0, rel = 0, sum_a = 0, sum_b = 0, max_abs = 0, abs_sum = 0;
  std::vector<double> pixel_sq(a.pixels.size(), 0.0);
  for (std::size_t i = 0; i < a.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const double va = a.pixels[i][c], vb = b.pixels[i][c], d = va - vb;
      sq += d * d;
      pixel_sq[i] += d * d;
      rel += d * d / (vb * vb + 1e-2);
      sum_a += va;
      sum_b += vb;
      abs_sum += std::abs(d);
      if (std::abs(d) > max_abs || std::isnan(d)) max_abs = std::abs(d);  // a NaN sticks
    }
  const double inv_n = 1.0 / double(n);
  // The tail: the worst pixels' share of the squared error
  const auto worst = std::max_element(pixel_sq.begin(), pixel_sq.end());
  r.worst_x = int(size_t(worst - pixel_sq.begin()) % size_t(a.width));
  r.worst_y = int(size_t(worst - pixel_sq.begin()) / size_t(a.width));
  if (sq > 0) {
    const size_t k = std::min<size_t>(10, pixel_sq.size());
    std::partial_sort(pixel_sq.begin(), pixel_sq.begin() + std::ptrdiff_t(k), pixel_sq.end(), std::greater<>());
    double top = 0;
    for (size_t i = 0; i < k; ++i) top += pixel_sq[i];
    r.worst_pixel_share = pixel_sq[0] / sq;
    r.worst_10_share = top / sq;
  }
  r.mean_abs_error = abs_sum * inv_n;
  r.rmse = std::sqrt(sq * inv_n);
  r.relmse = rel * inv_n;
  r.mean_a = sum_a * inv_n;
  r.mean_b = sum_b * inv_n;
  r.max_abs_error = max_abs;
  return r;
}

Vec3f viridis(float t) {
  // Polynomial fit to matplotlib's viridis table (after Matt Zucker's fit, shadertoy.com/view/WlfXRN)
  static constexpr Vec3f c[7] = {
      {0.2777273272234177f, 0.005407344544966578f, 0.3340998053353061f},
      {0.1050930431085774f, 1.404613529898575f, 1.384590162594685f},
      {-0.3308618287255563f, 0.214847559468213f, 0.09509516302823659f},
      {-4.634230498983486f, -5.799100973351585f, -19.33244095627987f},
      {6.228269936347081f, 14.17993336680509f, 56.69055260068105f},
      {4.776384997670288f, -13.74514537774601f, -65.35303263337234f},
      {-5.435455855934631f, 4.645852612178535f, 26.3124352495832f}};
  t = clamp(t, 0.0f, 1.0f);
  Vec3f v = c[6];
  for (int k = 5; k >= 0; --k) v = c[k] + t * v;  // Horner
  return vmin(vmax(v, Vec3f(0)), Vec3f(1));
}

Image error_false_colour(const Image& a, const Image& b, float max_error) {
  check_same_size(a, b);
  std::vector<float> err(a.pixels.size());
  for (std::size_t i = 0; i < err.size(); ++i) err[i] = average(vabs(a.pixels[i] - b.pixels[i]));

  // Automatic scale: the 99th percentile of the finite errors
  if (!(max_error > 0)) {
    std::vector<float> finite;
    for (float e : err)
      if (std::isfinite(e)) finite.push_back(e);
    max_error = 0;
    if (!finite.empty()) {
      auto k = finite.begin() + std::ptrdiff_t(0.99 * double(finite.size() - 1));
      std::nth_element(finite.begin(), k, finite.end());
      max_error = *k;
      if (max_error == 0) max_error = *std::max_element(finite.begin(), finite.end());
    }
    if (max_error == 0) max_error = 1;
  }

  Image out(a.width, a.height);
  for (std::size_t i = 0; i < err.size(); ++i) {
    const float t = std::isfinite(err[i]) ? err[i] / max_error : 1.0f;
    const Vec3f s = viridis(t);
    out.pixels[i] = {srgb_to_linear(s.x), srgb_to_linear(s.y), srgb_to_linear(s.z)};
  }
  return out;
}

}  // namespace candela
