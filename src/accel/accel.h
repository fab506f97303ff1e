// The ray-tracing layer: the only code in Candela that includes Embree.
//
// It returns ids, barycentrics and distance only (yocto's bvh_intersection); turning a hit into a
// surface point is the scene's business (scene/interaction.h). One Embree device per process with an
// error callback; the scene's vertex and index arrays are shared with Embree, not copied.
// Queries: single incoherent rays for paths, occlusion for shadow rays, and packets of 8 or 16 coherent
// rays for camera rays.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <memory>

#include "core/math.h"
#include "scene/scene.h"

namespace candela {

inline constexpr uint32_t kInvalidId = 0xffffffffu;

struct Ray {
  Vec3f o;
  Vec3f d;  // need not be unit length; t is measured in units of |d|
  float tmin = 0.0f;
  float tmax = kInfinity;
};

struct Hit {
  uint32_t mesh = kInvalidId;  // index into Scene::meshes, kInvalidId for a miss
  uint32_t triangle = 0;       // triangle index within the mesh
  float u = 0, v = 0;          // barycentrics of vertices 1 and 2
  float t = kInfinity;
  bool valid() const { return mesh != kInvalidId; }
};

// Packet of N rays (N = 8 or 16); lanes with active[i] == false are ignored and keep a miss.
template <int N>
struct RayPacket {
  Ray rays[N];
  bool active[N] = {};
};

// Offsets a ray origin off the surface at p with geometric normal n (pointing to the side the ray
// leaves from), scaled to p's magnitude in float ulps (Wächter & Binder 2019, Ray Tracing Gems ch. 6).
// Inline: every shadow ray takes two.
inline Vec3f offset_ray_origin(const Vec3f& p, const Vec3f& n) {
  constexpr float kOrigin = 1.0f / 32.0f;
  constexpr float kFloatScale = 1.0f / 65536.0f;
  constexpr float kIntScale = 256.0f;
  Vec3f out;
  for (int i = 0; i < 3; ++i) {
    int32_t of = int32_t(kIntScale * n[i]);
    int32_t bits = std::bit_cast<int32_t>(p[i]) + (p[i] < 0 ? -of : of);
    float pi = std::bit_cast<float>(bits);
    out[i] = std::abs(p[i]) < kOrigin ? p[i] + kFloatScale * n[i] : pi;
  }
  return out;
}

// Visibility ray for the open segment between points a and b, each offset along its geometric normal
// towards the other (na or nb zero: a point with no surface, such as a point light or the eye, is not
// offset). For Accel::occluded: t runs over (0, 1 - 1e-4) of the offset segment.
inline Ray segment_ray(const Vec3f& a, const Vec3f& na, const Vec3f& b, const Vec3f& nb) {
  const Vec3f d = b - a;
  const Vec3f o = is_black(na) ? a : offset_ray_origin(a, face_forward(na, d));
  const Vec3f target = is_black(nb) ? b : offset_ray_origin(b, face_forward(nb, -d));
  Ray r;
  r.o = o;
  r.d = target - o;
  r.tmin = 0.0f;
  r.tmax = 1.0f - 1e-4f;
  return r;
}

class Accel {
 public:
  // Builds the BVH over every mesh of the scene. The scene must outlive the Accel and must not change.
  explicit Accel(const Scene& scene);
  ~Accel();
  Accel(const Accel&) = delete;
  Accel& operator=(const Accel&) = delete;

  // Closest hit along an incoherent ray in [tmin, tmax]; a miss leaves hit.valid() false.
  Hit intersect(const Ray& ray) const;
  // True when anything blocks the open segment (tmin, tmax).
  bool occluded(const Ray& ray) const;

  // Closest hits of a packet of coherent rays (camera rays). N is 8 or 16.
  template <int N>
  void intersect(const RayPacket<N>& packet, Hit hits[N]) const;

  // Occlusion of a packet of N (8 or 16) segments (tmin, tmax) that share an end point (shadow rays
  // from many shading points towards one VPL, Wald et al. 2002): blocked[i] is set for active lanes
  // only. Traced with the coherent context flag.
  template <int N>
  void occluded(const RayPacket<N>& packet, bool blocked[N]) const;

  // Widest packet this Embree build traverses natively on this CPU (16, 8 or 4).
  static int native_packet_width();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

extern template void Accel::intersect<8>(const RayPacket<8>&, Hit[8]) const;
extern template void Accel::intersect<16>(const RayPacket<16>&, Hit[16]) const;
extern template void Accel::occluded<8>(const RayPacket<8>&, bool[8]) const;
extern template void Accel::occluded<16>(const RayPacket<16>&, bool[16]) const;

}  // namespace candela
