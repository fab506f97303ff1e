// Helpers of the tests that render the built-in building (builtin:default): its sealed storage room,
// small doorway renders, image means with their standard error, and the paired-difference check of two
// renders' means.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <variant>
#include <vector>

#include "render/renderer.h"
#include "scene/scene.h"

namespace candela::test {

// Lights of the built-in building inside its sealed storage room (x < -0.2).
inline std::vector<uint32_t> storage_lights(const Scene& s) {
  std::vector<uint32_t> ids;
  for (uint32_t i = 0; i < s.lights.size(); ++i) {
    Vec3f p;
    if (auto* pl = std::get_if<PointLight>(&s.lights[i])) p = pl->position;
    else if (auto* sl = std::get_if<SpotLight>(&s.lights[i])) p = sl->position;
    else {
      const auto& a = std::get<AreaLight>(s.lights[i]);
      p = triangle_vertex(s.meshes[a.mesh], s.area_triangles[a.first], 0);
    }
    if (p.x < -0.2f) ids.push_back(i);
  }
  return ids;
}

// Mean of the pixels' channel averages, and its standard error.
inline double image_mean(const Image& img, double* stderr_out) {
  double s = 0, s2 = 0;
  for (const Vec3f& p : img.pixels) {
    const double v = double(average(p));
    s += v;
    s2 += v * v;
  }
  const double n = double(img.pixels.size());
  const double m = s / n;
  *stderr_out = std::sqrt(std::max(0.0, (s2 / n - m * m)) / n);
  return m;
}

// Two independent 64x48 renders of the same image (a: the reference, e.g. uniform selection), as paired
// per-pixel differences: their means agree within 4.5 standard errors (two-sided, false-positive rate
// about 7e-6) over the whole image and over each of its 4 x 4 regions (16 x 12 pixels); a's mean is
// above min_mean. Returns the standard error of the whole image's mean difference (for a power check).
inline double expect_same_mean(const Image& a, const Image& b, double min_mean) {
  EXPECT_EQ(a.width, 64);
  EXPECT_EQ(a.height, 48);
  EXPECT_EQ(b.pixels.size(), a.pixels.size());
  if (a.width != 64 || a.height != 48 || b.pixels.size() != a.pixels.size()) return 0.0;
  Image d = a;
  for (size_t i = 0; i < d.pixels.size(); ++i) d.pixels[i] = a.pixels[i] - b.pixels[i];
  double se = 0, se_a = 0;
  const double mean_a = image_mean(a, &se_a), mean_diff = image_mean(d, &se);
  EXPECT_GT(mean_a, min_mean);
  EXPECT_NEAR(mean_diff, 0.0, 4.5 * se) << "reference mean " << mean_a;
  for (int ry = 0; ry < 4; ++ry)
    for (int rx = 0; rx < 4; ++rx) {
      Image block(16, 12);
      for (int y = 0; y < 12; ++y)
        for (int x = 0; x < 16; ++x) block.at(x, y) = d.at(rx * 16 + x, ry * 12 + y);
      double bse = 0;
      const double bm = image_mean(block, &bse);
      EXPECT_NEAR(bm, 0.0, 4.5 * bse + 1e-7) << "region " << rx << "," << ry;
    }
  return se;
}

// A 64x48 render of the doorway camera on 2 threads.
inline RenderOptions doorway_options(const char* sampler, int spp, uint64_t seed) {
  RenderOptions o;
  o.width = 64;
  o.height = 48;
  o.spp = spp;
  o.camera = "doorway";
  o.light_sampler = parse_light_sampler(sampler);
  o.seed = seed;
  o.threads = 2;
  return o;
}

}  // namespace candela::test
