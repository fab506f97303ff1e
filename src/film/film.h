// The film: per-pixel accumulation of radiance samples, in tiles.
//
// Each pixel keeps the sum of its samples (double, so long progressive renders stay exact enough), the
// sum of squares (float: it only feeds per-pixel variance for the statistical render tests and
// masters, where 7 digits suffice) and its sample count, so an
// interrupted pass still gives a correct mean. Tiles cover disjoint pixels: threads rendering different
// tiles never touch the same pixel, and the result does not depend on tile order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/math.h"
#include "film/image.h"

namespace candela {

struct TileRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // pixels [x0, x1) x [y0, y1)
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
};

// Tiles of size `tile` x `tile` in row-major order covering a width x height image.
std::vector<TileRect> make_tiles(int width, int height, int tile);

class Film {
 public:
  Film(int width, int height);

  // Adds one sample to pixel (x, y). L must be finite (the integrators drop non-finite samples).
  void add_sample(int x, int y, const Vec3f& L) {
    Pixel& p = pixels_[size_t(y) * size_t(width_) + size_t(x)];
    p.sum[0] += double(L.x);
    p.sum[1] += double(L.y);
    p.sum[2] += double(L.z);
    p.sum_sq[0] += L.x * L.x;
    p.sum_sq[1] += L.y * L.y;
    p.sum_sq[2] += L.z * L.z;
    ++p.count;
  }
  // Counts a sample that was dropped because it was not finite: the pixel's count still grows, so the
  // sample counts as zero. That biases the pixel towards black by the dropped share (counted in the
  // stats as nonfinite_samples_dropped, normally 0); NaN and Inf never reach the film.
  void add_dropped_sample(int x, int y) { ++pixels_[size_t(y) * size_t(width_) + size_t(x)].count; }

  // Mean of each pixel's samples (black where there are none).
  Image image() const;
  // Variance of each pixel's mean (sample variance / count), per channel.
  Image variance_of_mean() const;
  uint32_t sample_count(int x, int y) const { return pixels_[size_t(y) * size_t(width_) + size_t(x)].count; }
  uint64_t total_samples() const;

  // Copies the pixels of `rect` from `other` (same size), for merging tiles rendered apart.
  void copy_tile(const Film& other, const TileRect& rect);
  // The raw state of the pixels of `rect` (sums, sums of squares, counts), which set_tile_bytes restores
  // bit for bit: tiles sent to other processes and back, checkpoints. The whole image is
  // TileRect{0, 0, width, height}.
  std::vector<std::byte> tile_bytes(const TileRect& rect) const;
  // Throws std::invalid_argument when `bytes` does not hold exactly rect's pixels.
  void set_tile_bytes(const TileRect& rect, std::span<const std::byte> bytes);
  static constexpr size_t kPixelBytes = 40;

  int width() const { return width_; }
  int height() const { return height_; }

 private:
  struct Pixel {
    double sum[3] = {0, 0, 0};
    float sum_sq[3] = {0, 0, 0};
    uint32_t count = 0;
  };
  int width_, height_;
  std::vector<Pixel> pixels_;
};

}  // namespace candela
