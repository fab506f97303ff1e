// Built-in scenes: "default" (a small office floor: a corridor with rooms behind walls, so most lights
// are occluded from any one view, and a sealed storage room whose two lights nobody outside can see) and "furnace" (a closed emissive diffuse box with a known answer).
#include <fmt/format.h>

#include "core/error.h"
#include "scene/loaders.h"

namespace candela {

namespace {

// Appends the quad p0, p0 + e1, p0 + e1 + e2, p0 + e2 (front face normal cross(e1, e2)).
void add_quad(Mesh& m, const Vec3f& p0, const Vec3f& e1, const Vec3f& e2) {
  uint32_t b = uint32_t(m.positions.size());
  m.positions.insert(m.positions.end(), {p0, p0 + e1, p0 + e1 + e2, p0 + e2});
  m.indices.insert(m.indices.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
}

// Axis-aligned box with outward-facing sides.
void add_box(Mesh& m, const Vec3f& lo, const Vec3f& hi) {
  Vec3f d = hi - lo;
  Vec3f ex(d.x, 0, 0), ey(0, d.y, 0), ez(0, 0, d.z);
  add_quad(m, lo, ey, ex);                 // -z
  add_quad(m, lo + ez, ex, ey);            // +z
  add_quad(m, lo, ez, ey);                 // -x
  add_quad(m, lo + ex, ey, ez);            // +x
  add_quad(m, lo, ex, ez);                 // -y
  add_quad(m, lo + ey, ez, ex);            // +y
}

uint32_t add_material(Scene& s, const std::string& name, MaterialType type, Vec3f color, float roughness = 0.5f,
                      Vec3f emission = Vec3f(0.0f)) {
  Material m;
  m.name = name;
  m.type = type;
  m.base_color = color;
  m.roughness = roughness;
  m.emission = emission;
  s.materials.push_back(m);
  return uint32_t(s.materials.size() - 1);
}

Mesh& add_mesh(Scene& s, const std::string& name, uint32_t material) {
  s.meshes.emplace_back();
  s.meshes.back().name = name;
  s.meshes.back().material = material;
  return s.meshes.back();
}

// A wall along x (constant z range) from x0 to x1 with door openings [door_x, door_x + door_w) of
// height door_h.
void add_wall_x(Mesh& m, float x0, float x1, float z0, float z1, float height, const std::vector<float>& doors,
                float door_w, float door_h) {
  float x = x0;
  for (float dx : doors) {
    if (dx > x) add_box(m, {x, 0, z0}, {dx, height, z1});
    add_box(m, {dx, door_h, z0}, {dx + door_w, height, z1});  // lintel
    x = dx + door_w;
  }
  if (x < x1) add_box(m, {x, 0, z0}, {x1, height, z1});
}

Scene default_building() {
  Scene s;
  s.source = "builtin:default";
  const uint32_t wall = add_material(s, "wall", MaterialType::Diffuse, {0.6f, 0.6f, 0.6f});
  const uint32_t floor_mat = add_material(s, "floor", MaterialType::Diffuse, {0.45f, 0.4f, 0.35f});
  const uint32_t desk_mat = add_material(s, "desk", MaterialType::Diffuse, {0.5f, 0.32f, 0.18f});
  const uint32_t metal = add_material(s, "metal", MaterialType::Glossy, {0.9f, 0.85f, 0.75f}, 0.3f);
  const uint32_t mirror = add_material(s, "mirror", MaterialType::Mirror, {0.9f, 0.9f, 0.9f});

  // Layout (metres): corridor along x, z in [0, 2]; rooms north (z in [2.2, 6.2]) and south
  // (z in [-4.2, -0.2]); `rooms` rooms per side, each 4 m wide; walls 0.2 m thick; 3 m high.
  constexpr int rooms = 4;
  constexpr float room_w = 4.0f, t = 0.2f, h = 3.0f, door_w = 1.0f, door_h = 2.1f;
  const float length = rooms * room_w + t;

  Mesh& shell = add_mesh(s, "shell", wall);
  std::vector<float> doors;
  for (int r = 0; r < rooms; ++r) doors.push_back(t + float(r) * room_w + 1.4f);
  add_wall_x(shell, 0, length, -t, 0, h, doors, door_w, door_h);          // corridor south wall
  add_wall_x(shell, 0, length, 2, 2 + t, h, doors, door_w, door_h);       // corridor north wall
  add_box(shell, {0, 0, -4.2f - t}, {length, h, -4.2f});                  // south outer wall
  add_box(shell, {0, 0, 6.2f}, {length, h, 6.2f + t});                    // north outer wall
  for (int r = 0; r <= rooms; ++r) {                                       // walls between rooms, and ends
    float x = float(r) * room_w;
    add_box(shell, {x, 0, -4.2f}, {x + t, h, -t});
    add_box(shell, {x, 0, 2 + t}, {x + t, h, 6.2f});
  }
  add_box(shell, {-t, 0, -4.4f}, {0, h, 6.4f});                            // west end
  add_box(shell, {length, 0, -4.4f}, {length + t, h, 6.4f});               // east end
  add_box(shell, {-t, h, -4.4f}, {length + t, h + t, 6.4f});               // ceiling slab
  Mesh& floor_mesh = add_mesh(s, "floor", floor_mat);
  add_box(floor_mesh, {-t, -t, -4.4f}, {length + t, 0, 6.4f});

  // Furniture: a desk in every room, a metal cabinet, a mirror in one room.
  Mesh& desks = add_mesh(s, "desks", desk_mat);
  Mesh& cabinets = add_mesh(s, "cabinets", metal);
  for (int side = 0; side < 2; ++side)
    for (int r = 0; r < rooms; ++r) {
      float x0 = float(r) * room_w + t;
      float zc = side == 0 ? 4.6f : -2.6f;
      add_box(desks, {x0 + 0.8f, 0.72f, zc - 0.4f}, {x0 + 2.4f, 0.76f, zc + 0.4f});
      for (float lx : {x0 + 0.85f, x0 + 2.3f})
        for (float lz : {zc - 0.35f, zc + 0.3f}) add_box(desks, {lx, 0, lz}, {lx + 0.05f, 0.72f, lz + 0.05f});
      float zw = side == 0 ? 6.2f - 0.5f : -4.2f;
      add_box(cabinets, {x0 + 2.9f, 0, zw}, {x0 + 3.6f, 1.8f, zw + 0.5f});
    }
  Mesh& mirror_mesh = add_mesh(s, "mirror", mirror);
  add_quad(mirror_mesh, {room_w + t + 0.5f, 0.8f, 6.19f}, {0, 1.2f, 0}, {2.0f, 0, 0});  // faces -z

  // Lights: a ceiling panel per room (one room on each side is switched off), a desk lamp (spot) in
  // every other room, point lights along the corridor.
  for (int side = 0; side < 2; ++side)
    for (int r = 0; r < rooms; ++r) {
      bool off = (side == 0 && r == 2) || (side == 1 && r == 0);
      if (off) continue;
      float x0 = float(r) * room_w + t;
      float zc = side == 0 ? 4.2f : -2.2f;
      float radiance = 6.0f + 2.0f * float((r + 2 * side) % 3);
      uint32_t panel_mat = add_material(s, fmt::format("panel{}{}", side, r), MaterialType::Diffuse, Vec3f(0.8f),
                                        0.5f, Vec3f(radiance, radiance * 0.95f, radiance * 0.85f));
      Mesh& panel = add_mesh(s, fmt::format("panel_{}_{}", side == 0 ? "north" : "south", r), panel_mat);
      // 1.2 x 0.6 m, facing down (-y).
      add_quad(panel, {x0 + 1.3f, h - 0.01f, zc - 0.3f}, {1.2f, 0, 0}, {0, 0, 0.6f});
      if ((r + side) % 2 == 0) {
        float zd = side == 0 ? 4.6f : -2.6f;
        s.lights.emplace_back(SpotLight{{x0 + 1.0f, 1.35f, zd}, normalize(Vec3f(0.3f, -1, 0)), Vec3f(3.0f, 2.6f, 2.0f),
                                        std::cos(20.0f * kPi / 180), std::cos(35.0f * kPi / 180)});
      }
    }
  for (int i = 0; i < rooms; ++i)
    s.lights.emplace_back(PointLight{{float(i) * room_w + 2.2f, h - 0.4f, 1.0f}, Vec3f(1.5f, 1.5f, 1.6f)});

  // A sealed storage room behind the west end wall, x in [-3.2, -0.2], with its lights on: no camera
  // position outside it can receive any of its light.
  Mesh& storage = add_mesh(s, "storage", wall);
  add_box(storage, {-3.4f, -t, -0.2f}, {-t, 0, 2.2f});        // floor
  add_box(storage, {-3.4f, h, -0.2f}, {-t, h + t, 2.2f});     // ceiling
  add_box(storage, {-3.4f, 0, -0.2f}, {-3.2f, h, 2.2f});      // west wall
  add_box(storage, {-3.2f, 0, -0.2f}, {-t, h, 0.0f});         // south wall
  add_box(storage, {-3.2f, 0, 2.0f}, {-t, h, 2.2f});          // north wall
  uint32_t storage_panel = add_material(s, "storage_panel", MaterialType::Diffuse, Vec3f(0.8f), 0.5f, Vec3f(12.0f));
  add_quad(add_mesh(s, "panel_storage", storage_panel), {-2.4f, h - 0.01f, 0.7f}, {1.2f, 0, 0}, {0, 0, 0.6f});
  s.lights.emplace_back(PointLight{{-1.7f, 2.0f, 1.0f}, Vec3f(4.0f)});

  s.cameras.push_back({"corridor", {0.6f, 1.6f, 1.0f}, {10.0f, 1.3f, 1.0f}, {0, 1, 0}, 60.0f});
  s.cameras.push_back({"office", {room_w + t + 3.4f, 1.6f, 2.8f}, {room_w + t + 1.4f, 1.0f, 5.4f}, {0, 1, 0}, 65.0f});
  s.cameras.push_back({"doorway", {room_w + t + 1.9f, 1.6f, 1.0f}, {room_w + t + 1.9f, 1.3f, 5.0f}, {0, 1, 0}, 60.0f});
  s.settings.width = 640;
  s.settings.height = 480;
  return s;
}

// Closed cube [-1, 1]^3, every face diffuse with albedo 0.5 and emitting radiance 1 inwards, split into
// 2x2 separate quads per face (24 lights). The radiance everywhere inside is 1 / (1 - 0.5) = 2.
Scene furnace(float albedo) {
  Scene s;
  s.source = "builtin:furnace";
  const uint32_t mat = add_material(s, "furnace", MaterialType::Diffuse, Vec3f(albedo), 0.5f, Vec3f(1.0f));
  constexpr int k = 2;
  const float step = 2.0f / k;
  // Each face: origin corner and two edges whose cross product points into the box.
  struct Face {
    Vec3f o, e1, e2;
  };
  const Face faces[6] = {
      {{-1, -1, -1}, {0, 0, 2}, {2, 0, 0}},  // y = -1, normal +y
      {{-1, 1, -1}, {2, 0, 0}, {0, 0, 2}},   // y = +1, normal -y
      {{-1, -1, -1}, {2, 0, 0}, {0, 2, 0}},  // z = -1, normal +z
      {{-1, -1, 1}, {0, 2, 0}, {2, 0, 0}},   // z = +1, normal -z
      {{-1, -1, -1}, {0, 2, 0}, {0, 0, 2}},  // x = -1, normal +x
      {{1, -1, -1}, {0, 0, 2}, {0, 2, 0}},   // x = +1, normal -x
  };
  for (int f = 0; f < 6; ++f)
    for (int i = 0; i < k; ++i)
      for (int j = 0; j < k; ++j) {
        Mesh& m = add_mesh(s, fmt::format("face{}_{}{}", f, i, j), mat);
        const Face& fc = faces[f];
        Vec3f e1 = fc.e1 * (step / 2), e2 = fc.e2 * (step / 2);
        add_quad(m, fc.o + e1 * float(i) + e2 * float(j), e1, e2);
      }
  s.cameras.push_back({"inside", {0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 90.0f});
  s.settings.width = 64;
  s.settings.height = 64;
  return s;
}

}  // namespace

Scene builtin_scene(const std::string& name) {
  Scene s;
  if (name == "default") s = default_building();
  else if (name == "furnace") s = furnace(0.5f);
  else throw_user_error("builtin:{}: no such built-in scene (choose default or furnace)", name);
  finalize_scene(s, false);
  return s;
}

}  // namespace candela
