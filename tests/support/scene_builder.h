// Building small scenes in code (header-only, no GoogleTest): materials, meshes, quads, boxes, random
// point and spot lights, and the 24,000-light scene that the light BVH test checks and
// bench/bench_build.cpp times. Shared by the tests and the benchmarks.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include <fmt/format.h>

#include "core/sampling.h"
#include "scene/scene.h"
#include "support/chi2.h"

namespace candela::test {

// A diffuse material of colour `albedo` emitting `emission`; returns its index.
inline uint32_t add_material(Scene& s, Vec3f emission, Vec3f albedo = Vec3f(0.5f)) {
  Material m;
  m.name = fmt::format("m{}", s.materials.size());  // (operator+ trips GCC 12's false -Wrestrict)
  m.base_color = albedo;
  m.emission = emission;
  s.materials.push_back(m);
  return uint32_t(s.materials.size() - 1);
}

inline Mesh& add_mesh(Scene& s, uint32_t material) {
  s.meshes.emplace_back();
  s.meshes.back().name = fmt::format("mesh{}", s.meshes.size() - 1);
  s.meshes.back().material = material;
  return s.meshes.back();
}

// The quad p0, p0 + e1, p0 + e1 + e2, p0 + e2 with front normal along cross(e1, e2).
inline void add_quad(Mesh& m, const Vec3f& p0, const Vec3f& e1, const Vec3f& e2) {
  const uint32_t b = uint32_t(m.positions.size());
  m.positions.insert(m.positions.end(), {p0, p0 + e1, p0 + e1 + e2, p0 + e2});
  m.indices.insert(m.indices.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
}

inline void add_triangle(Mesh& m, const Vec3f& a, const Vec3f& b, const Vec3f& c) {
  const uint32_t i = uint32_t(m.positions.size());
  m.positions.insert(m.positions.end(), {a, b, c});
  m.indices.insert(m.indices.end(), {i, i + 1, i + 2});
}

// Axis-aligned box with outward faces; its faces share corner positions, so it is one light.
inline void add_box(Mesh& m, const Vec3f& lo, const Vec3f& hi) {
  const Vec3f d = hi - lo;
  const Vec3f ex(d.x, 0, 0), ey(0, d.y, 0), ez(0, 0, d.z);
  add_quad(m, lo, ey, ex);
  add_quad(m, lo + ez, ex, ey);
  add_quad(m, lo, ez, ey);
  add_quad(m, lo + ex, ey, ez);
  add_quad(m, lo, ex, ez);
  add_quad(m, lo + ey, ez, ex);
}

inline Vec3f random_direction(std::mt19937_64& rng) {
  return sample_uniform_sphere({uniform_float(rng), uniform_float(rng)});
}

inline Vec3f random_in(std::mt19937_64& rng, const Vec3f& lo, const Vec3f& hi) {
  return {lo.x + (hi.x - lo.x) * uniform_float(rng), lo.y + (hi.y - lo.y) * uniform_float(rng),
          lo.z + (hi.z - lo.z) * uniform_float(rng)};
}

// `points` point lights then `spots` spot lights at random positions in [lo, hi], with random colours,
// powers over two orders of magnitude, and random cones.
inline void add_random_lights(Scene& s, std::mt19937_64& rng, int points, int spots, const Vec3f& lo, const Vec3f& hi) {
  for (int i = 0; i < points + spots; ++i) {
    const Vec3f p = random_in(rng, lo, hi);
    const float scale = 0.05f + 5.0f * uniform_float(rng);
    const Vec3f intensity = Vec3f(0.5f + uniform_float(rng), 0.5f + uniform_float(rng), 0.5f + uniform_float(rng)) * scale;
    if (i < points) {
      s.lights.emplace_back(PointLight{p, intensity});
    } else {
      const float outer = (10.0f + 70.0f * uniform_float(rng)) * kPi / 180;
      const float inner = outer * (0.1f + 0.8f * uniform_float(rng));
      s.lights.emplace_back(SpotLight{p, random_direction(rng), intensity, std::cos(inner), std::cos(outer)});
    }
  }
}

// A 120 m floor, 12,000 separate ceiling tiles facing down (one area light each), and 6,000 point and
// 6,000 spot lights drawn from `rng` above the floor: 24,000 lights, finalized.
inline Scene large_light_scene(std::mt19937_64& rng) {
  Scene s;
  s.source = "test:large";
  const uint32_t emit = add_material(s, Vec3f(3.0f));
  add_quad(add_mesh(s, add_material(s, Vec3f(0.0f))), {-60, 0, -60}, {0, 0, 120}, {120, 0, 0});
  Mesh& tiles = add_mesh(s, emit);
  for (int i = 0; i < 120; ++i)
    for (int j = 0; j < 100; ++j) add_quad(tiles, {-60 + float(i), 8, -50 + float(j)}, {0.5f, 0, 0}, {0, 0, 0.5f});
  add_random_lights(s, rng, 6000, 6000, {-60, 0.2f, -60}, {60, 7.5f, 60});
  finalize_scene(s, false);
  return s;
}

// A 4 x 3 x 4 m room with a 2 x 1 m window in its +x wall, lit by a sky map (and a sun 30 degrees up
// in front of the window); with and without the window's portal (its normal into the room).
inline Scene window_room(bool portal, bool with_sun, float albedo) {
  Scene s;
  s.source = "test:window-room";
  const uint32_t grey = test::add_material(s, Vec3f(0.0f), Vec3f(albedo));
  Mesh& m = test::add_mesh(s, grey);
  test::add_quad(m, {0, 0, 0}, {0, 0, 4}, {4, 0, 0});  // floor
  test::add_quad(m, {0, 3, 0}, {4, 0, 0}, {0, 0, 4});  // ceiling
  test::add_quad(m, {0, 0, 0}, {0, 3, 0}, {0, 0, 4});  // x = 0
  test::add_quad(m, {0, 0, 0}, {4, 0, 0}, {0, 3, 0});  // z = 0
  test::add_quad(m, {0, 0, 4}, {0, 3, 0}, {4, 0, 0});  // z = 4
  test::add_quad(m, {4, 0, 0}, {0, 0, 4}, {0, 1, 0});  // x = 4 below the window
  test::add_quad(m, {4, 2, 0}, {0, 0, 4}, {0, 1, 0});  // above it
  test::add_quad(m, {4, 1, 0}, {0, 0, 1}, {0, 1, 0});  // beside it
  test::add_quad(m, {4, 1, 3}, {0, 0, 1}, {0, 1, 0});
  DistantLight sun;
  sun.direction = normalize(Vec3f(std::sqrt(3.0f), 1, 0.4f));
  sun.irradiance = Vec3f(30.0f);
  sun.cos_max = std::cos(0.265f * kPi / 180);
  s.lights.emplace_back(sun);
  if (!with_sun) s.lights.pop_back();
  Environment env;
  env.name = "sky and ground";
  env.width = 32, env.height = 16;
  for (int y = 0; y < env.height; ++y)
    for (int x = 0; x < env.width; ++x)
      env.texels.push_back(y < 8 ? Vec3f(0.6f, 0.8f, 1.2f) * (1.0f + 0.1f * float(y)) : Vec3f(0.3f));
  s.environments.push_back(env);
  s.lights.emplace_back(InfiniteLight{0});
  if (portal) s.portals.push_back(Portal{{{4, 1, 1}, {4, 1, 3}, {4, 2, 3}, {4, 2, 1}}});
  s.cameras.push_back(CameraDesc{"in", {0.8f, 1.6f, 2.3f}, {4, 0.8f, 1.8f}, {0, 1, 0}, 70.0f});
  finalize_scene(s, false);
  return s;
}

}  // namespace candela::test
