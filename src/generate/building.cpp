// The building generator (building.h): its entry point, the Space helpers, and the Generator's shared
// parts (materials, meshes, spaces, walls, lights). The layout, furniture and cameras are in
// building_layout.cpp, building_furnish.cpp and building_cameras.cpp (generator.h describes the split).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "generate/generator.h"

namespace candela {

const char* space_kind_name(SpaceKind kind) {
  switch (kind) {
    case SpaceKind::Room: return "room";
    case SpaceKind::Corridor: return "corridor";
    case SpaceKind::Lobby: return "lobby";
    case SpaceKind::Stairs: return "stairs";
    case SpaceKind::Hall: return "hall";
  }
  return "?";
}

int space_containing(const std::vector<Space>& spaces, const Vec3f& p, float slack) {
  for (size_t i = 0; i < spaces.size(); ++i) {
    const Bounds3f& b = spaces[i].bounds;
    if (p.x >= b.lo.x - slack && p.y >= b.lo.y - slack && p.z >= b.lo.z - slack && p.x <= b.hi.x + slack &&
        p.y <= b.hi.y + slack && p.z <= b.hi.z + slack)
      return int(i);
  }
  return -1;
}

namespace generator {

Generator::Generator(const BuildingParams& p, uint64_t seed) : p_(p), seed_(seed), rng_(seed) {
  b_.params = p;
  b_.seed = seed;
  b_.scene.source = fmt::format("building:{}", p.preset);
}

Building Generator::run() {
  check_daylight_params();
  make_materials();
  if (p_.hall) build_hall();
  else build_offices();
  return std::move(b_);
}

// ---- Materials and meshes ----
uint32_t Generator::material(const std::string& name, Vec3f color, MaterialType type, float roughness,
                             Vec3f emission) {
  Material m;
  m.name = name;
  m.type = type;
  m.base_color = color;
  m.roughness = roughness;
  m.emission = emission;
  b_.scene.materials.push_back(m);
  return uint32_t(b_.scene.materials.size() - 1);
}

void Generator::make_materials() {
  wall_ = material("wall", {0.72f, 0.70f, 0.66f});
  floor_ = material("carpet", {0.30f, 0.28f, 0.26f});
  ceiling_ = material("ceiling", {0.80f, 0.80f, 0.78f});
  door_ = material("door", {0.45f, 0.30f, 0.18f});
  desk_ = material("desk", {0.55f, 0.42f, 0.28f});
  chair_ = material("chair", {0.12f, 0.16f, 0.30f});
  // Diffuse only, like the shared scenes: glossy metal under a desk lamp's spot makes caustics that
  // path tracing finds by chance, and they, not light selection, then decide the error of a view.
  metal_ = material("metal", {0.55f, 0.55f, 0.56f});
  screen_ = material("screen", {0.04f, 0.04f, 0.05f});
  paper_ = material("paper", {0.85f, 0.85f, 0.82f});
  pencil_ = material("pencil", {0.80f, 0.58f, 0.10f});
  shelf_ = material("shelf", {0.48f, 0.34f, 0.22f});
  housing_ = material("panel housing", {0.85f, 0.85f, 0.85f});
  panel_off_ = material("panel (off)", {0.80f, 0.80f, 0.80f});
  stairs_ = material("concrete", {0.50f, 0.49f, 0.47f});
  lamp_ = material("lamp", {0.15f, 0.15f, 0.15f});
  const Vec3f book_colors[] = {{0.50f, 0.08f, 0.07f}, {0.08f, 0.18f, 0.45f}, {0.10f, 0.35f, 0.15f},
                               {0.65f, 0.55f, 0.30f}, {0.20f, 0.20f, 0.22f}, {0.70f, 0.68f, 0.62f}};
  for (size_t i = 0; i < std::size(book_colors); ++i) books_.push_back(material(fmt::format("book{}", i), book_colors[i]));
}

Mesh& Generator::mesh(uint32_t mat) {
  auto key = std::make_pair(group_, mat);
  auto it = meshes_.find(key);
  if (it == meshes_.end()) {
    b_.scene.meshes.emplace_back();
    Mesh& m = b_.scene.meshes.back();
    m.name = fmt::format("{} {}", group_ < 0 ? std::string("stairs") : fmt::format("storey{}", group_),
                         b_.scene.materials[mat].name);
    m.material = mat;
    it = meshes_.emplace(key, b_.scene.meshes.size() - 1).first;
  }
  return b_.scene.meshes[it->second];
}

uint32_t Generator::add_space(Space s) {
  b_.spaces.push_back(std::move(s));
  return uint32_t(b_.spaces.size() - 1);
}
void Generator::join(uint32_t a, uint32_t b) {
  b_.spaces[a].open_to.push_back(b);
  b_.spaces[b].open_to.push_back(a);
}

// ---- Walls ----
// A wall along x (z in [z0, z1]) or along z (x in [z0, z1]) from `a` to `b`, heights [y0, y1], with
// openings (coordinates along the wall, absolute heights).
void Generator::wall(bool along_x, float a, float b, float z0, float z1, float y0, float y1, std::vector<Opening> openings,
          uint32_t mat) {
  std::sort(openings.begin(), openings.end(), [](const Opening& l, const Opening& r) { return l.a < r.a; });
  Mesh& m = mesh(mat);
  auto put = [&](float s0, float s1, float h0, float h1) {
    if (s1 <= s0 || h1 <= h0) return;
    if (along_x) Geo::box(m, {s0, h0, z0}, {s1, h1, z1});
    else Geo::box(m, {z0, h0, s0}, {z1, h1, s1});
  };
  float cursor = a;
  for (const Opening& o : openings) {
    put(cursor, o.a, y0, y1);
    put(o.a, o.b, y0, o.ylo);
    put(o.a, o.b, o.yhi, y1);
    cursor = o.b;
  }
  put(cursor, b, y0, y1);
}

// ---- Lights ----
void Generator::point_light(const Vec3f& p, float ceiling_y, float intensity) {
  Geo::box(mesh(housing_), {p.x - 0.15f, ceiling_y - 0.05f, p.z - 0.15f}, {p.x + 0.15f, ceiling_y + 0.01f, p.z + 0.15f});
  const Vec3f tint = Vec3f(1.0f, 0.92f, 0.8f);
  b_.scene.lights.emplace_back(PointLight{{p.x, ceiling_y - 0.3f, p.z}, tint * intensity});
}

// Ceiling panels over [x0, x1] x [z0, z1] at ceiling height `c`: one emissive quad each (a separate
// light), in a housing; `radiance` zero draws them switched off.
void Generator::ceiling_panels(float x0, float x1, float z0, float z1, float c, float spacing, Vec3f radiance, const std::string& name) {
  const int nx = std::max(1, int(std::lround((x1 - x0) / spacing)));
  const int nz = std::max(1, int(std::lround((z1 - z0) / spacing)));
  const float px = (x1 - x0) / float(nx), pz = (z1 - z0) / float(nz);
  const float s = std::min(0.6f, 0.5f * std::min(px, pz));
  const bool lit = !is_black(radiance);
  size_t emit_index = 0;  // an index, not a reference: mesh() below may grow the vector
  if (lit) {
    Mesh m;
    m.name = fmt::format("panels {}", name);
    m.material = material(m.name, Vec3f(0.8f), MaterialType::Diffuse, 0.5f, radiance);
    b_.scene.meshes.push_back(std::move(m));
    emit_index = b_.scene.meshes.size() - 1;
  }
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < nz; ++j) {
      const float cx = x0 + (float(i) + 0.5f) * px, cz = z0 + (float(j) + 0.5f) * pz;
      if (p_.panel_housings)
        Geo::box(mesh(housing_), {cx - s / 2 - 0.03f, c - 0.03f, cz - s / 2 - 0.03f}, {cx + s / 2 + 0.03f, c + 0.01f, cz + s / 2 + 0.03f});
      const Vec3f corner{cx - s / 2, c - 0.031f, cz - s / 2};
      if (lit) {
        Geo::quad(b_.scene.meshes[emit_index], corner, {s, 0, 0}, {0, 0, s});  // faces down
        ++b_.panel_lights;
      } else {
        Geo::quad(mesh(panel_off_), corner, {s, 0, 0}, {0, 0, s});
      }
    }
}

Vec3f Generator::panel_radiance() {
  static const Vec3f tints[] = {{1.0f, 0.86f, 0.70f}, {1.0f, 0.95f, 0.88f}, {0.90f, 0.95f, 1.0f}};
  // Named draws: the order of a call's arguments or an operator's operands is unspecified in C++; these
  // are in the order the buildings have always been generated with (GCC's), so the files stay the same
  const float strength = rng_.uniform(6.0f, 14.0f);
  const int tint = rng_.range(0, 2);
  return tints[tint] * strength;
}

}  // namespace generator

Building generate_building(const BuildingParams& params, uint64_t seed) { return generator::Generator(params, seed).run(); }

}  // namespace candela
