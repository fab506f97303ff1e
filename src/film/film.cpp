#include "film/film.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <type_traits>

namespace candela {

std::vector<TileRect> make_tiles(int width, int height, int tile) {
  std::vector<TileRect> tiles;
  for (int y = 0; y < height; y += tile)
    for (int x = 0; x < width; x += tile) tiles.push_back({x, y, std::min(x + tile, width), std::min(y + tile, height)});
  return tiles;
}

Film::Film(int width, int height) : width_(width), height_(height), pixels_(size_t(width) * size_t(height)) {}

Image Film::image() const {
  Image img;
  img.width = width_;
  img.height = height_;
  img.pixels.resize(pixels_.size());
  for (size_t i = 0; i < pixels_.size(); ++i) {
    const Pixel& p = pixels_[i];
    if (p.count == 0) continue;
    double inv = 1.0 / double(p.count);
    img.pixels[i] = Vec3f(float(p.sum[0] * inv), float(p.sum[1] * inv), float(p.sum[2] * inv));
  }
  return img;
}

Image Film::variance_of_mean() const {
  Image img;
  img.width = width_;
  img.height = height_;
  img.pixels.resize(pixels_.size());
  for (size_t i = 0; i < pixels_.size(); ++i) {
    const Pixel& p = pixels_[i];
    if (p.count < 2) continue;
    double n = double(p.count);
    Vec3f v;
    for (int c = 0; c < 3; ++c) {
      double mean = p.sum[c] / n;
      double var = std::max(0.0, (double(p.sum_sq[c]) - n * mean * mean) / (n - 1));
      v[c] = float(var / n);
    }
    img.pixels[i] = v;
  }
  return img;
}

uint64_t Film::total_samples() const {
  uint64_t n = 0;
  for (const Pixel& p : pixels_) n += p.count;
  return n;
}

void Film::copy_tile(const Film& other, const TileRect& r) {
  for (int y = r.y0; y < r.y1; ++y)
    for (int x = r.x0; x < r.x1; ++x) {
      size_t i = size_t(y) * size_t(width_) + size_t(x);
      pixels_[i] = other.pixels_[i];
    }
}

std::vector<std::byte> Film::tile_bytes(const TileRect& r) const {
  static_assert(sizeof(Pixel) == kPixelBytes && std::is_trivially_copyable_v<Pixel>);
  std::vector<std::byte> out(size_t(r.width()) * size_t(r.height()) * sizeof(Pixel));
  std::byte* o = out.data();
  for (int y = r.y0; y < r.y1; ++y) {
    const size_t row = size_t(r.width()) * sizeof(Pixel);
    std::memcpy(o, &pixels_[size_t(y) * size_t(width_) + size_t(r.x0)], row);
    o += row;
  }
  return out;
}

void Film::set_tile_bytes(const TileRect& r, std::span<const std::byte> bytes) {
  if (r.x0 < 0 || r.y0 < 0 || r.x1 > width_ || r.y1 > height_ || r.x0 > r.x1 || r.y0 > r.y1 ||
      bytes.size() != size_t(r.width()) * size_t(r.height()) * sizeof(Pixel))
    throw std::invalid_argument("film tile data does not match its rectangle");
  const std::byte* in = bytes.data();
  for (int y = r.y0; y < r.y1; ++y) {
    const size_t row = size_t(r.width()) * sizeof(Pixel);
    std::memcpy(&pixels_[size_t(y) * size_t(width_) + size_t(r.x0)], in, row);
    in += row;
  }
}

}  // namespace candela
