// Plain-data messages: what a distributed render sends between processes (film tiles, the estimate's
// per-tile parts, the light cache's credits, ray counters) and what a checkpoint stores. Little-endian
// PODs in sequence, read back with bounds checks; the same bytes give the same values bit for bit.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "integrators/igi/igi.h"
#include "integrators/integrator.h"
#include "lights/frame_estimate.h"
#include "lights/importance.h"
#include "lights/lightcache.h"

namespace candela {

using Bytes = std::vector<std::byte>;

class WireWriter {
 public:
  template <typename T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const size_t at = bytes_.size();
    bytes_.resize(at + sizeof(T));
    std::memcpy(bytes_.data() + at, &v, sizeof(T));
  }
  void put_bytes(std::span<const std::byte> b) {
    put(uint64_t(b.size()));
    bytes_.insert(bytes_.end(), b.begin(), b.end());
  }
  template <typename T>
  void put_vector(const std::vector<T>& v) {
    put_bytes(std::as_bytes(std::span<const T>(v)));
  }
  void put_string(const std::string& s) { put_bytes(std::as_bytes(std::span<const char>(s.data(), s.size()))); }
  Bytes take() { return std::move(bytes_); }
  const Bytes& bytes() const { return bytes_; }

 private:
  Bytes bytes_;
};

// Throws std::runtime_error("truncated ...") when the data end early.
class WireReader {
 public:
  explicit WireReader(std::span<const std::byte> b) : bytes_(b) {}
  template <typename T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    T v;
    std::memcpy(&v, take(sizeof(T)).data(), sizeof(T));
    return v;
  }
  std::span<const std::byte> get_bytes() {
    const uint64_t n = get<uint64_t>();
    if (n > bytes_.size() - pos_) throw std::runtime_error("truncated data");
    return take(size_t(n));
  }
  template <typename T>
  std::vector<T> get_vector() {
    const std::span<const std::byte> b = get_bytes();
    if (b.size() % sizeof(T) != 0) throw std::runtime_error("malformed array");
    std::vector<T> v(b.size() / sizeof(T));
    if (!b.empty()) std::memcpy(v.data(), b.data(), b.size());  // an empty vector's data() may be null
    return v;
  }
  std::string get_string() {
    const std::span<const std::byte> b = get_bytes();
    return std::string(reinterpret_cast<const char*>(b.data()), b.size());
  }
  bool done() const { return pos_ == bytes_.size(); }

 private:
  std::span<const std::byte> take(size_t n) {
    if (n > bytes_.size() - pos_) throw std::runtime_error("truncated data");
    auto s = bytes_.subspan(pos_, n);
    pos_ += n;
    return s;
  }
  std::span<const std::byte> bytes_;
  size_t pos_ = 0;
};

// Sparse: only the lights with any non-zero sum (an estimation tile touches few of thousands).
void write_importance(WireWriter& w, const LightImportance& est);
LightImportance read_importance(WireReader& r, size_t light_count);

void write_cells(WireWriter& w, const CellCredit& cells);
CellCredit read_cells(WireReader& r);

// The G-buffer's pixels of one tile (the frame loop's workers shade them; the server filters)
void write_gbuffer_tile(WireWriter& w, const GBuffer& g, const TileRect& tile);
void read_gbuffer_tile(WireReader& r, GBuffer& g, const TileRect& tile);

// A frame's final pixels in 8 bytes (what a distributed frame's workers send, and what every frame is
// rounded to, so that one process shows the same bits): RGB as three 16-bit mantissas under the largest
// channel's exponent (16 bits), so that the largest channel keeps a relative error below 2^-16 and the
// others an absolute one below 2^-16 of it. Negative, NaN and infinite channels become 0, and so does a
// pixel whose largest channel is below 2^-100 (every scale then stays a normal float: no libm, no
// denormals, the same bits with or without flush-to-zero).
struct FramePixel {
  uint16_t m[3];
  int16_t e;
};
static_assert(sizeof(FramePixel) == 8);
FramePixel encode_pixel(const Vec3f& c);
Vec3f decode_pixel(const FramePixel& p);
inline Vec3f round_pixel(const Vec3f& c) { return decode_pixel(encode_pixel(c)); }
void write_pixel_tile(WireWriter& w, const Image& image, const TileRect& tile);
void read_pixel_tile(WireReader& r, Image& image, const TileRect& tile);

// A finished tile's credits (sparse light entries, paths, and the cache's cells)
void write_tile_credit(WireWriter& w, const TileCredit& c);
TileCredit read_tile_credit(WireReader& r);

// A frame's merged estimate (sparse: the lights that were credited)
void write_frame_estimate(WireWriter& w, const FrameEstimate& e);
FrameEstimate read_frame_estimate(WireReader& r, size_t light_count);

// Every counter as one array of integers (they merge by adding).
std::vector<uint64_t> flatten(const RayCounters& c);
RayCounters unflatten(std::span<const uint64_t> v);

}  // namespace candela
