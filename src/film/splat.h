// A splat buffer: contributions that land on arbitrary pixels (light tracing, the t = 1 strategies of
// bidirectional path tracing), added concurrently from any tile and thread.
//
// Sums are kept in unsigned 64-bit fixed point with 2^30 units per radiance unit and added with
// atomics. Integer addition is associative, so the sums (and the image) are bit-identical whatever the
// thread count, tile size or order of the splats; a float or double atomic sum would not be. Radiance
// is non-negative, and each pixel's sum saturates at 2^33 radiance units (about 8.6e9) instead of
// wrapping (saturating addition of non-negative values is order-independent too). Resolution: one unit
// is 9.3e-10 radiance; each splat is rounded to the nearest unit.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "core/math.h"
#include "film/image.h"

namespace candela {

class SplatFilm {
 public:
  SplatFilm(int width, int height);

  // Adds L to the pixel holding film point (x, y) (pixels, x right, y down, as Camera's film
  // coordinates). Thread-safe. Ignored (returns false) outside the image or when L has a negative,
  // NaN or infinite component.
  bool add(float x, float y, const Vec3f& L);
  // Adds L to pixel (px, py) directly; same rules as add().
  bool add_pixel(int px, int py, const Vec3f& L);

  // The splat image: each pixel's sum times `scale`. For bidirectional estimators a pixel's splat
  // contribution is sum / (samples per pixel), so scale = 1 / spp.
  Image image(double scale) const;
  // Sum of pixel (px, py) in radiance units (for tests).
  Vec3f sum(int px, int py) const;
  // Sets every sum to zero. Not thread-safe against concurrent add().
  void clear();
  // The fixed-point sums (3 per pixel, row-major): other processes' splats add to them exactly, and
  // checkpoints restore them. Not thread-safe against concurrent add().
  std::vector<uint64_t> raw() const;
  void set_raw(std::span<const uint64_t> sums);  // throws std::invalid_argument on a size mismatch

  int width() const { return width_; }
  int height() const { return height_; }

  static constexpr double kUnitsPerRadiance = 1073741824.0;  // 2^30

 private:
  int width_, height_;
  std::unique_ptr<std::atomic<uint64_t>[]> sums_;  // 3 per pixel (RGB), row-major
};

}  // namespace candela
