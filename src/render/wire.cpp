#include "render/wire.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

namespace candela {

void write_importance(WireWriter& w, const LightImportance& e) {
  w.put(e.paths);
  w.put(uint64_t(e.light_count()));
  std::vector<uint32_t> ids;
  for (size_t l = 0; l < e.light_count(); ++l)
    if (e.sum[l] != 0 || e.sum_sq[l] != 0 || e.samples[l] != 0 || e.nee_visible[l] != 0 || e.nee_unoccluded[l] != 0)
      ids.push_back(uint32_t(l));
  w.put(uint64_t(ids.size()));
  for (uint32_t l : ids) {
    w.put(l);
    w.put(e.sum[l]);
    w.put(e.sum_sq[l]);
    w.put(e.samples[l]);
    w.put(e.nee_visible[l]);
    w.put(e.nee_unoccluded[l]);
  }
}

LightImportance read_importance(WireReader& r, size_t light_count) {
  LightImportance e(light_count);
  e.paths = r.get<uint64_t>();
  if (r.get<uint64_t>() != light_count) throw std::runtime_error("estimate for another light count");
  const uint64_t n = r.get<uint64_t>();
  for (uint64_t k = 0; k < n; ++k) {
    const uint32_t l = r.get<uint32_t>();
    if (l >= light_count) throw std::runtime_error("light index out of range");
    e.sum[l] = r.get<double>();
    e.sum_sq[l] = r.get<double>();
    e.samples[l] = r.get<uint64_t>();
    e.nee_visible[l] = r.get<double>();
    e.nee_unoccluded[l] = r.get<double>();
  }
  return e;
}

void write_cells(WireWriter& w, const CellCredit& cells) {
  std::vector<CellCredit::Entry> e(cells.entries().begin(), cells.entries().end());
  w.put_vector(e);
}

CellCredit read_cells(WireReader& r) {
  CellCredit c;
  for (const CellCredit::Entry& e : r.get_vector<CellCredit::Entry>()) c.append(e);
  return c;
}

namespace {

template <typename T>
void put_rows(WireWriter& w, const std::vector<T>& v, int width, const TileRect& t) {
  for (int y = t.y0; y < t.y1; ++y)
    w.put_bytes(std::as_bytes(std::span<const T>(v.data() + size_t(y) * size_t(width) + size_t(t.x0), size_t(t.width()))));
}

template <typename T>
void get_rows(WireReader& r, std::vector<T>& v, int width, const TileRect& t) {
  for (int y = t.y0; y < t.y1; ++y) {
    const std::span<const std::byte> b = r.get_bytes();
    if (b.size() != size_t(t.width()) * sizeof(T)) throw std::runtime_error("G-buffer row of another size");
    std::memcpy(v.data() + size_t(y) * size_t(width) + size_t(t.x0), b.data(), b.size());
  }
}

}  // namespace

void write_gbuffer_tile(WireWriter& w, const GBuffer& g, const TileRect& t) {
  put_rows(w, g.depth, g.width, t);
  put_rows(w, g.position, g.width, t);
  put_rows(w, g.normal, g.width, t);
  put_rows(w, g.material, g.width, t);
  put_rows(w, g.albedo, g.width, t);
  put_rows(w, g.irradiance, g.width, t);
  put_rows(w, g.emission, g.width, t);
}

void read_gbuffer_tile(WireReader& r, GBuffer& g, const TileRect& t) {
  if (t.x0 < 0 || t.y0 < 0 || t.x1 > g.width || t.y1 > g.height) throw std::runtime_error("tile outside the G-buffer");
  get_rows(r, g.depth, g.width, t);
  get_rows(r, g.position, g.width, t);
  get_rows(r, g.normal, g.width, t);
  get_rows(r, g.material, g.width, t);
  get_rows(r, g.albedo, g.width, t);
  get_rows(r, g.irradiance, g.width, t);
  get_rows(r, g.emission, g.width, t);
}

namespace {
// 2^k from its bits, for k in the normal range (-126 .. 127): exact, and no libm call
float pow2(int k) { return std::bit_cast<float>(uint32_t(k + 127) << 23); }
}  // namespace

FramePixel encode_pixel(const Vec3f& c) {
  auto clean = [](float v) { return std::isfinite(v) && v > 0 ? v : 0.0f; };
  const float r = clean(c.x), g = clean(c.y), b = clean(c.z);
  const float m = std::max({r, g, b});
  FramePixel p{{0, 0, 0}, 0};
  if (!(m >= 0x1p-100f)) return p;  // zero (and what is below 2^-100: every scale below stays a normal float)
  int e = int(std::bit_cast<uint32_t>(m) >> 23) - 126;  // m / 2^e in [0.5, 1) (m normal): 32768 .. 65535 units of 2^(e-16)
  // Half up; m rounds up to 2^16 units: the next exponent (but at the top of the range, 65535 units: finite)
  if (uint32_t(m * pow2(16 - e) + 0.5f) > 65535u && e < std::numeric_limits<float>::max_exponent) ++e;
  const float scale = pow2(16 - e);
  auto mantissa = [scale](float v) { return uint16_t(std::min(65535u, uint32_t(v * scale + 0.5f))); };
  p.m[0] = mantissa(r);
  p.m[1] = mantissa(g);
  p.m[2] = mantissa(b);
  p.e = int16_t(e);
  return p;
}

Vec3f decode_pixel(const FramePixel& p) {
  if (p.e < -99 || p.e > std::numeric_limits<float>::max_exponent) return Vec3f(0.0f);  // zero, or not a pixel we wrote
  const float s = pow2(int(p.e) - 16);
  return {float(p.m[0]) * s, float(p.m[1]) * s, float(p.m[2]) * s};
}

void write_pixel_tile(WireWriter& w, const Image& image, const TileRect& t) {
  std::vector<FramePixel> px;
  px.reserve(size_t(t.width()) * size_t(t.height()));
  for (int y = t.y0; y < t.y1; ++y)
    for (int x = t.x0; x < t.x1; ++x) px.push_back(encode_pixel(image.at(x, y)));
  w.put_vector(px);
}

void read_pixel_tile(WireReader& r, Image& image, const TileRect& t) {
  if (t.x0 < 0 || t.y0 < 0 || t.x1 > image.width || t.y1 > image.height) throw std::runtime_error("tile outside the image");
  // Decoded straight from the message (the server decodes every pixel of every frame)
  const std::span<const std::byte> b = r.get_bytes();
  if (b.size() != size_t(t.width()) * size_t(t.height()) * sizeof(FramePixel)) throw std::runtime_error("a pixel tile of another size");
  const std::byte* src = b.data();
  for (int y = t.y0; y < t.y1; ++y) {
    Vec3f* row = &image.at(t.x0, y);
    for (int x = 0; x < t.width(); ++x, src += sizeof(FramePixel)) {
      FramePixel p;
      std::memcpy(&p, src, sizeof(FramePixel));
      row[x] = decode_pixel(p);
    }
  }
}

void write_tile_credit(WireWriter& w, const TileCredit& c) {
  w.put(c.paths());
  w.put_vector(std::vector<TileCredit::Entry>(c.entries().begin(), c.entries().end()));
  write_cells(w, c.cells);
}

TileCredit read_tile_credit(WireReader& r) {
  TileCredit c;
  c.add_paths(r.get<uint64_t>());
  for (const TileCredit::Entry& e : r.get_vector<TileCredit::Entry>()) c.append(e);
  c.cells = read_cells(r);
  return c;
}

void write_frame_estimate(WireWriter& w, const FrameEstimate& e) {
  w.put(e.paths);
  w.put(uint64_t(e.sum.size()));
  std::vector<uint32_t> ids;
  for (size_t l = 0; l < e.sum.size(); ++l)
    if (e.sum[l] != 0 || e.samples[l] != 0) ids.push_back(uint32_t(l));
  w.put(uint64_t(ids.size()));
  for (uint32_t l : ids) {
    w.put(l);
    w.put(e.sum[l]);
    w.put(e.samples[l]);
    w.put(e.hits[l]);
  }
}

FrameEstimate read_frame_estimate(WireReader& r, size_t light_count) {
  FrameEstimate e(light_count);
  e.paths = r.get<uint64_t>();
  if (r.get<uint64_t>() != light_count) throw std::runtime_error("frame estimate for another light count");
  const uint64_t n = r.get<uint64_t>();
  for (uint64_t k = 0; k < n; ++k) {
    const uint32_t l = r.get<uint32_t>();
    if (l >= light_count) throw std::runtime_error("light index out of range");
    e.sum[l] = r.get<int64_t>();
    e.samples[l] = r.get<uint64_t>();
    e.hits[l] = r.get<uint64_t>();
  }
  return e;
}

std::vector<uint64_t> flatten(const RayCounters& c) {
  std::vector<uint64_t> v = {c.camera_rays, c.bounce_rays, c.shadow_rays, c.nee_rays, c.nee_rays_unoccluded, c.samples, c.nonfinite};
  v.insert(v.end(), c.light_selected.begin(), c.light_selected.end());
  return v;
}

RayCounters unflatten(std::span<const uint64_t> v) {
  if (v.size() < 7) throw std::runtime_error("truncated ray counters");
  RayCounters c(v.size() - 7);
  c.camera_rays = v[0];
  c.bounce_rays = v[1];
  c.shadow_rays = v[2];
  c.nee_rays = v[3];
  c.nee_rays_unoccluded = v[4];
  c.samples = v[5];
  c.nonfinite = v[6];
  std::copy(v.begin() + 7, v.end(), c.light_selected.begin());
  return c;
}

}  // namespace candela
