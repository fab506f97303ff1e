// A small test scene shared by the integrator tests: two closed rooms, one holding the camera and four
// lights of different kinds and powers, the other sealed with the two brightest lights.
#pragma once

#include <cmath>

#include "scene/scene.h"
#include "support/scene_builder.h"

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
  // A closed room with inward-facing walls.
  auto room = [&](Mesh& m, Vec3f lo, Vec3f hi) {
    const Vec3f d = hi - lo, ex(d.x, 0, 0), ey(0, d.y, 0), ez(0, 0, d.z);
    add_quad(m, lo, ex, ey);       // z = lo, normal +z
    add_quad(m, lo + ez, ey, ex);  // z = hi, normal -z
    add_quad(m, lo, ey, ez);       // x = lo, normal +x
    add_quad(m, lo + ex, ez, ey);  // x = hi, normal -x
    add_quad(m, lo, ez, ex);       // y = lo, normal +y
    add_quad(m, lo + ey, ex, ez);  // y = hi, normal -y
  };
  const uint32_t wall = add_material(s, Vec3f(0.0f), Vec3f(0.6f));
  room(add_mesh(s, wall), {0, 0, 0}, {4, 3, 4});
  if (glossy_floor) {
    // A glossy rug just above the floor of the camera's room
    const uint32_t rug = add_material(s, Vec3f(0.0f), Vec3f(0.8f));
    s.materials[rug].type = MaterialType::Glossy;
    s.materials[rug].roughness = 0.4f;
    add_quad(add_mesh(s, rug), {0.5f, 0.01f, 0.5f}, {0, 0, 3.0f}, {3.0f, 0, 0});
  }
  room(add_mesh(s, wall), {4.2f, 0, 0}, {8.2f, 3, 4});
  // Camera's room: ceiling panel facing down, small bright panel on the x = 0 wall facing +x
  add_quad(add_mesh(s, add_material(s, Vec3f(2.0f, 1.8f, 1.5f), Vec3f(0.0f))), {1.25f, 2.98f, 1.25f}, {1.5f, 0, 0}, {0, 0, 1.5f});
  add_quad(add_mesh(s, add_material(s, Vec3f(20.0f, 30.0f, 40.0f), Vec3f(0.0f))), {0.02f, 1.0f, 2.0f}, {0, 0.3f, 0}, {0, 0, 0.3f});
  s.lights.emplace_back(PointLight{{3.0f, 0.8f, 1.0f}, Vec3f(0.3f, 0.5f, 0.4f)});
  s.lights.emplace_back(SpotLight{{1.0f, 2.5f, 3.0f}, {0, -1, 0}, Vec3f(6.0f), std::cos(0.3f), std::cos(0.5f)});
  // Sealed room: the brightest lights, right behind the shared wall
  s.lights.emplace_back(PointLight{{4.5f, 1.5f, 2.0f}, Vec3f(60.0f)});
  add_quad(add_mesh(s, add_material(s, Vec3f(10.0f), Vec3f(0.0f))), {4.3f, 2.98f, 0.5f}, {3.0f, 0, 0}, {0, 0, 3.0f});
  s.cameras.push_back({"inside", {3.6f, 1.6f, 3.6f}, {0.5f, 1.0f, 0.8f}, {0, 1, 0}, 75.0f});
  finalize_scene(s, false);
  return s;
}

}  // namespace candela::test
