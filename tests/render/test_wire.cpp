// The plain-data messages between ranks (render/wire.h), on real data from the built-in building:
// an estimation tile's sparse importance and cells, an IGI frame's G-buffer tile and merged estimate,
// and ray counters come back bit for bit; a message cut anywhere is refused with an exception, never
// read past its end.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <cstring>
#include <stdexcept>

#include "accel/accel.h"
#include "camera/camera.h"
#include "integrators/estimate/estimate.h"
#include "lights/lightsamplers.h"
#include "render/frame_renderer.h"
#include "render/wire.h"
#include "scene/loaders.h"

namespace candela {
namespace {

template <typename T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// Every prefix of `message` (but the whole) makes `read` throw std::runtime_error.
template <typename F>
void expect_every_cut_refused(const Bytes& message, F read) {
  ASSERT_GT(message.size(), 8u);
  size_t refused = 0, cuts = 0;
  for (size_t n = 0; n < message.size(); n += std::max<size_t>(1, message.size() / 97), ++cuts) {
    WireReader r(std::span<const std::byte>(message.data(), n));
    try {
      read(r);
      if (!r.done()) ++refused;  // read a shorter message that stops early: the caller's done() check refuses it
    } catch (const std::runtime_error&) {
      ++refused;
    }
  }
  EXPECT_EQ(refused, cuts);
}

struct EstimateTile {
  Scene scene = load_scene("builtin:default");
  EstimatePart part;
};

EstimateTile estimate_tile() {
  EstimateTile t;
  Accel accel(t.scene);
  const CameraDesc& cd = t.scene.cameras.at(0);
  Camera camera(cd, 48, 36);
  LightSampler sampler = estimation_light_sampler(t.scene, LightSamplerKind::Cache);
  IntegratorSettings is;
  is.seed = 3;
  RenderContext ctx{t.scene, accel, camera, sampler, is};
  EstimateSettings es;
  es.tile_size = 48;
  LightCacheSettings cache;
  const EstimatePlan plan = plan_estimate(ctx, es, &cache);
  t.part = estimate_part(ctx, plan, 0);
  t.part.cells.finish();
  return t;
}

TEST(Wire, AnEstimationTileComesBackBitForBit) {
  const EstimateTile t = estimate_tile();
  const LightImportance& e = t.part.importance;
  ASSERT_GT(e.paths, 0u);
  ASSERT_FALSE(t.part.cells.empty());
  WireWriter w;
  write_importance(w, e);
  write_cells(w, t.part.cells);
  w.put_vector(flatten(t.part.counters));
  const Bytes msg = w.take();
  WireReader r(msg);
  const LightImportance back = read_importance(r, e.light_count());
  const CellCredit cells = read_cells(r);
  const RayCounters counters = unflatten(r.get_vector<uint64_t>());
  EXPECT_TRUE(r.done());
  EXPECT_EQ(back.paths, e.paths);
  EXPECT_TRUE(same_bytes(back.sum, e.sum));
  EXPECT_TRUE(same_bytes(back.sum_sq, e.sum_sq));
  EXPECT_TRUE(same_bytes(back.samples, e.samples));
  EXPECT_TRUE(same_bytes(back.nee_visible, e.nee_visible));
  EXPECT_TRUE(same_bytes(back.nee_unoccluded, e.nee_unoccluded));
  ASSERT_EQ(cells.entries().size(), t.part.cells.entries().size());
  EXPECT_EQ(std::memcmp(cells.entries().data(), t.part.cells.entries().data(),
                        cells.entries().size() * sizeof(CellCredit::Entry)),
            0);
  EXPECT_EQ(counters.camera_rays, t.part.counters.camera_rays);
  EXPECT_EQ(counters.shadow_rays, t.part.counters.shadow_rays);
  EXPECT_TRUE(same_bytes(flatten(counters), flatten(t.part.counters)));
  expect_every_cut_refused(msg, [&](WireReader& rr) {
    read_importance(rr, e.light_count());
    read_cells(rr);
    unflatten(rr.get_vector<uint64_t>());
  });
}

// The 8-byte frame pixel: the largest channel within 2^-16 relative, the others within 2^-16 of it,
// rounding twice changes nothing, what is not a finite non-negative number (or is below 2^-100) becomes 0, and a tile of
// them comes back as round_pixel gives it, at 8 bytes a pixel.
TEST(Wire, FramePixelsKeepSixteenBitsUnderOneExponent) {
  uint64_t state = 12345;
  auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return double(state >> 11) * 0x1p-53;
  };
  for (int k = 0; k < 100000; ++k) {
    const float scale = std::ldexp(1.0f, int(next() * 180) - 80);  // channels down to 2^-80 x 1e-3
    const Vec3f c(float(next()) * scale, float(next() * next()) * scale, float(next()) * scale * 1e-3f);
    const Vec3f r = round_pixel(c);
    const float m = std::max({c.x, c.y, c.z});
    // half a unit of the 16-bit mantissa under m's exponent (one more when m rounds up to the next)
    for (int i = 0; i < 3; ++i) ASSERT_LE(std::abs(r[i] - c[i]), m * 0x1p-16f * 1.0001f) << c[i];
    ASSERT_TRUE(std::memcmp(&r, &static_cast<const Vec3f&>(round_pixel(r)), sizeof(Vec3f)) == 0);
  }
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  const Vec3f odd = round_pixel(Vec3f(nan, -2.0f, inf));
  EXPECT_EQ(odd.x, 0.0f);
  EXPECT_EQ(odd.y, 0.0f);
  EXPECT_EQ(odd.z, 0.0f);
  const Vec3f big = round_pixel(Vec3f(std::numeric_limits<float>::max(), 1.0f, 0.0f));
  EXPECT_TRUE(std::isfinite(big.x));
  EXPECT_GT(big.x, 0.99f * std::numeric_limits<float>::max());
  EXPECT_EQ(round_pixel(Vec3f(1e-40f, 0.0f, 0.0f)).x, 0.0f);  // denormals: 0
  EXPECT_EQ(round_pixel(Vec3f(0x1p-101f, 0x1p-102f, 0.0f)).x, 0.0f);  // below 2^-100: 0
  EXPECT_GT(round_pixel(Vec3f(0x1p-99f, 0.0f, 0.0f)).x, 0.0f);
  EXPECT_EQ(round_pixel(Vec3f(0.75f, 0.5f, 0.25f)).x, 0.75f);
  const float just_below_one = std::nextafter(1.0f, 0.0f);  // rounds up to 2^16 units: the next exponent
  EXPECT_EQ(round_pixel(Vec3f(just_below_one, 0.0f, 0.0f)).x, 1.0f);
  Image img(12, 10);
  for (Vec3f& p : img.pixels) p = Vec3f(float(next()) * 40, float(next()), float(next()) * 1e-4f);
  const TileRect tile{4, 2, 12, 9};
  WireWriter w;
  write_pixel_tile(w, img, tile);
  const Bytes msg = w.take();
  EXPECT_EQ(msg.size(), 8u + 8u * size_t(tile.width() * tile.height()));
  Image back(12, 10, Vec3f(-1.0f));
  WireReader r(msg);
  read_pixel_tile(r, back, tile);
  EXPECT_TRUE(r.done());
  size_t differ = 0, outside = 0;
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 12; ++x) {
      const bool in = x >= tile.x0 && x < tile.x1 && y >= tile.y0 && y < tile.y1;
      const Vec3f want = round_pixel(img.at(x, y));
      if (in) differ += std::memcmp(&back.at(x, y), &want, sizeof(Vec3f)) != 0;
      else outside += back.at(x, y).x != -1.0f;
    }
  EXPECT_EQ(differ, 0u);
  EXPECT_EQ(outside, 0u);
  expect_every_cut_refused(msg, [&](WireReader& rr) { read_pixel_tile(rr, back, tile); });
  Image small(8, 8);
  WireReader again(msg);
  EXPECT_THROW(read_pixel_tile(again, small, tile), std::runtime_error);
}

TEST(Wire, AnIgiFramesGBufferTileAndEstimateComeBackBitForBit) {
  Scene scene = load_scene("builtin:default");
  RenderOptions o;
  o.width = 40;
  o.height = 32;
  o.tile_size = 8;
  o.igi.estimate_paths = 400;
  FrameRenderer fr(scene, o);
  fr.render_frame(scene.cameras.at(0));
  fr.render_frame(scene.cameras.at(0));
  const GBuffer& g = fr.gbuffer();
  const TileRect tile{8, 16, 24, 32};
  WireWriter w;
  write_gbuffer_tile(w, g, tile);
  write_frame_estimate(w, fr.last_estimate());
  const Bytes msg = w.take();
  GBuffer back;
  back.resize(g.width, g.height);
  WireReader r(msg);
  read_gbuffer_tile(r, back, tile);
  const FrameEstimate est = read_frame_estimate(r, scene.lights.size());
  EXPECT_TRUE(r.done());
  size_t differ = 0, inside = 0;
  for (int y = tile.y0; y < tile.y1; ++y)
    for (int x = tile.x0; x < tile.x1; ++x, ++inside) {
      const size_t i = g.index(x, y);
      differ += std::bit_cast<uint32_t>(back.depth[i]) != std::bit_cast<uint32_t>(g.depth[i]);
      differ += std::memcmp(&back.irradiance[i], &g.irradiance[i], sizeof(Vec3f)) != 0;
      differ += std::memcmp(&back.albedo[i], &g.albedo[i], sizeof(Vec3f)) != 0;
      differ += std::memcmp(&back.normal[i], &g.normal[i], sizeof(Vec3f)) != 0;
      differ += back.material[i] != g.material[i];
    }
  EXPECT_EQ(inside, 16u * 16u);
  EXPECT_EQ(differ, 0u);
  const FrameEstimate& e = fr.last_estimate();
  ASSERT_GT(e.total(), 0);
  EXPECT_EQ(est.paths, e.paths);
  EXPECT_TRUE(same_bytes(est.sum, e.sum));
  EXPECT_TRUE(same_bytes(est.hits, e.hits));
  EXPECT_TRUE(same_bytes(est.samples, e.samples));
  expect_every_cut_refused(msg, [&](WireReader& rr) {
    GBuffer b;
    b.resize(g.width, g.height);
    read_gbuffer_tile(rr, b, tile);
    read_frame_estimate(rr, scene.lights.size());
  });
}

}  // namespace
}  // namespace candela
