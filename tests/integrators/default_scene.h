// Helpers of the tests that render the built-in building (builtin:default): its sealed storage room,
// small doorway renders, and image means with their standard error.
#pragma once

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
