// A ray hit turned into a surface point: position, normals, texture coordinates, material and light.
#pragma once

#include <cstdint>

#include "core/math.h"
#include "scene/scene.h"

namespace candela {

struct SurfacePoint {
  Vec3f p;             // world-space position (from barycentrics, not o + t d)
  Vec3f ng;            // unit geometric normal of the front face (counter-clockwise winding)
  Vec3f ns;            // unit shading normal, on the same side as ng
  Vec2f uv;
  uint32_t material = 0;
  uint32_t light = 0xffffffffu;  // area light this triangle belongs to, or 0xffffffff
  bool is_emitter() const { return light != 0xffffffffu; }
};

// Surface point of triangle `tri` of `mesh` at barycentrics (b1, b2) of vertices 1 and 2.
inline SurfacePoint surface_point(const Scene& scene, uint32_t mesh_index, uint32_t tri, float b1, float b2) {
  const Mesh& m = scene.meshes[mesh_index];
  const uint32_t i0 = m.indices[3 * tri], i1 = m.indices[3 * tri + 1], i2 = m.indices[3 * tri + 2];
  const float b0 = 1 - b1 - b2;
  const Vec3f p0 = m.positions[i0], p1 = m.positions[i1], p2 = m.positions[i2];
  SurfacePoint sp;
  sp.p = b0 * p0 + b1 * p1 + b2 * p2;
  sp.ng = normalize(cross(p1 - p0, p2 - p0));
  sp.ns = sp.ng;
  if (!m.normals.empty()) {
    Vec3f n = b0 * m.normals[i0] + b1 * m.normals[i1] + b2 * m.normals[i2];
    float len2 = length_squared(n);
    if (len2 > 0 && std::isfinite(len2)) sp.ns = face_forward(n / std::sqrt(len2), sp.ng);
  }
  if (!m.uvs.empty()) {
    Vec2f t0 = m.uvs[i0], t1 = m.uvs[i1], t2 = m.uvs[i2];
    sp.uv = {b0 * t0.x + b1 * t1.x + b2 * t2.x, b0 * t0.y + b1 * t1.y + b2 * t2.y};
  } else {
    sp.uv = {b1, b2};
  }
  sp.material = m.material;
  if (!m.triangle_light.empty()) sp.light = m.triangle_light[tri];
  return sp;
}

}  // namespace candela
