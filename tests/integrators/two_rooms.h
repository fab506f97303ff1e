// A small test scene shared by the integrator tests: two closed rooms, one holding the camera and four
// lights of different kinds and powers, the other sealed with the two brightest lights.
#pragma once

#include <cmath>
#include <string>

#include "scene/scene.h"

namespace candela::test {

// Two rooms side by side, each a closed box of diffuse walls, 0.2 m apart. The camera's room holds a
// large ceiling panel (area light), a small bright wall panel, a dim point light and a spot light; the
// sealed room next door holds the two brightest lights (a point light and an area light), which no
// point of the camera's room can see. Light powers span two orders of magnitude, so uniform, power,
// bvh (which ignores walls and favours the bright lights next door), the importance samplers and the
// cache (which learn that the next room is dark) choose lights with very different distributions. The
// large panel close to the walls makes BSDF-sampled emission matter: its MIS weight reads the sampler's
// pmf() twin. glossy_floor adds a glossy rug (GGX) to the camera's room's floor.
inline Scene two_rooms(bool glossy_floor = false) {
  Scene s;
  s.source = "test:two-rooms";
  auto material = [&](Vec3f albedo, Vec3f emission) {
    Material m;
    m.name = "m" + std::to_string(s.materials.size());
    m.base_color = albedo;
    m.emission = emission;
    s.materials.push_back(m);
    return uint32_t(s.materials.size() - 1);
  };
  auto mesh = [&](uint32_t mat) -> Mesh& {
    s.meshes.emplace_back();
    s.meshes.back().name = "mesh" + std::to_string(s.meshes.size() - 1);
    s.meshes.back().material = mat;
    return s.meshes.back();
  };
  // The quad p0, p0 + e1, p0 + e1 + e2, p0 + e2, front face along cross(e1, e2).
  auto quad = [](Mesh& m, Vec3f p0, Vec3f e1, Vec3f e2) {
    const uint32_t b = uint32_t(m.positions.size());
    m.positions.insert(m.positions.end(), {p0, p0 + e1, p0 + e1 + e2, p0 + e2});
    m.indices.insert(m.indices.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
  };
  // A closed room with inward-facing walls.
  auto room = [&](Mesh& m, Vec3f lo, Vec3f hi) {
    const Vec3f d = hi - lo, ex(d.x, 0, 0), ey(0, d.y, 0), ez(0, 0, d.z);
    quad(m, lo, ex, ey);       // z = lo, normal +z
    quad(m, lo + ez, ey, ex);  // z = hi, normal -z
    quad(m, lo, ey, ez);       // x = lo, normal +x
    quad(m, lo + ex, ez, ey);  // x = hi, normal -x
    quad(m, lo, ez, ex);       // y = lo, normal +y
    quad(m, lo + ey, ex, ez);  // y = hi, normal -y
  };
  const uint32_t wall = material(Vec3f(0.6f), Vec3f(0.0f));
  room(mesh(wall), {0, 0, 0}, {4, 3, 4});
  if (glossy_floor) {
    // A glossy rug just above the floor of the camera's room
    const uint32_t rug = material(Vec3f(0.8f), Vec3f(0.0f));
    s.materials[rug].type = MaterialType::Glossy;
    s.materials[rug].roughness = 0.4f;
    quad(mesh(rug), {0.5f, 0.01f, 0.5f}, {0, 0, 3.0f}, {3.0f, 0, 0});
  }
  room(mesh(wall), {4.2f, 0, 0}, {8.2f, 3, 4});
  // Camera's room: ceiling panel facing down, small bright panel on the x = 0 wall facing +x
  quad(mesh(material(Vec3f(0.0f), Vec3f(2.0f, 1.8f, 1.5f))), {1.25f, 2.98f, 1.25f}, {1.5f, 0, 0}, {0, 0, 1.5f});
  quad(mesh(material(Vec3f(0.0f), Vec3f(20.0f, 30.0f, 40.0f))), {0.02f, 1.0f, 2.0f}, {0, 0.3f, 0}, {0, 0, 0.3f});
  s.lights.emplace_back(PointLight{{3.0f, 0.8f, 1.0f}, Vec3f(0.3f, 0.5f, 0.4f)});
  s.lights.emplace_back(SpotLight{{1.0f, 2.5f, 3.0f}, {0, -1, 0}, Vec3f(6.0f), std::cos(0.3f), std::cos(0.5f)});
  // Sealed room: the brightest lights, right behind the shared wall
  s.lights.emplace_back(PointLight{{4.5f, 1.5f, 2.0f}, Vec3f(60.0f)});
  quad(mesh(material(Vec3f(0.0f), Vec3f(10.0f))), {4.3f, 2.98f, 0.5f}, {3.0f, 0, 0}, {0, 0, 3.0f});
  s.cameras.push_back({"inside", {3.6f, 1.6f, 3.6f}, {0.5f, 1.0f, 0.8f}, {0, 1, 0}, 75.0f});
  finalize_scene(s, false);
  return s;
}

}  // namespace candela::test
