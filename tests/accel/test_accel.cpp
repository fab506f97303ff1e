// Tests of the Embree layer (src/accel): closest hits (mesh, triangle, barycentrics, distance) against
// an analytic ray-triangle intersection in double precision, the [tmin, tmax] interval, rays that miss,
// occlusion of open segments, packets of 8 and 16 against single rays, the empty scene, and ray
// offsets that do not re-hit their own surface.
#include <gtest/gtest.h>

#include <cmath>
#include <array>
#include <string>
#include <random>
#include <vector>

#include "accel/accel.h"
#include "scene/scene.h"
#include "support/chi2.h"

namespace candela {
namespace {

// The quad p0, p0 + e1, p0 + e1 + e2, p0 + e2 as two triangles (0, 1, 2) and (0, 2, 3).
void add_quad(Mesh& m, const Vec3f& p0, const Vec3f& e1, const Vec3f& e2) {
  const uint32_t b = uint32_t(m.positions.size());
  m.positions.insert(m.positions.end(), {p0, p0 + e1, p0 + e1 + e2, p0 + e2});
  m.indices.insert(m.indices.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
}

// What finalize_scene does for Embree (which reads 16 bytes per vertex): one spare vertex of capacity.
// (finalize_scene itself would refuse these scenes: they have no lights.)
void pad_for_embree(Scene& s) {
  for (Mesh& m : s.meshes) m.positions.reserve(m.positions.size() + 1);
}

// Mesh 0: one triangle in the plane z = -2, (-1, -1), (1, -1), (-1, 1). Mesh 1: no triangles (ids of
// later meshes must stay their index). Mesh 2: a 6 x 6 quad in the plane z = -5. Mesh 3: a tilted
// triangle off to the side, x in [2, 4].
Scene test_scene() {
  Scene s;
  s.source = "test:accel";
  s.materials.push_back(Material{});
  s.meshes.resize(4);
  for (size_t i = 0; i < s.meshes.size(); ++i) s.meshes[i].name = "mesh" + std::to_string(i);
  Mesh& a = s.meshes[0];
  a.positions = {{-1, -1, -2}, {1, -1, -2}, {-1, 1, -2}};
  a.indices = {0, 1, 2};
  add_quad(s.meshes[2], {-3, -3, -5}, {6, 0, 0}, {0, 6, 0});
  Mesh& c = s.meshes[3];
  c.positions = {{2, -1, -1}, {4, -1, -3}, {3, 1, -2.5f}};
  c.indices = {0, 1, 2};
  pad_for_embree(s);
  return s;
}

struct Reference {
  uint32_t mesh = kInvalidId, triangle = 0;
  double t = INFINITY, u = 0, v = 0;
};

// Closest hit over every triangle of the scene in double precision (Moller-Trumbore), both faces, in
// the closed interval [tmin, tmax].
Reference reference_hit(const Scene& scene, const Ray& ray) {
  Reference best;
  auto d3 = [](const Vec3f& v) { return std::array<double, 3>{v.x, v.y, v.z}; };
  auto sub = [](std::array<double, 3> a, std::array<double, 3> b) {
    return std::array<double, 3>{a[0] - b[0], a[1] - b[1], a[2] - b[2]};
  };
  auto cross = [](std::array<double, 3> a, std::array<double, 3> b) {
    return std::array<double, 3>{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  };
  auto dot = [](std::array<double, 3> a, std::array<double, 3> b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  const auto o = d3(ray.o), d = d3(ray.d);
  for (uint32_t mi = 0; mi < scene.meshes.size(); ++mi) {
    const Mesh& m = scene.meshes[mi];
    for (uint32_t t = 0; t < m.triangle_count(); ++t) {
      const auto p0 = d3(m.positions[m.indices[3 * t]]), p1 = d3(m.positions[m.indices[3 * t + 1]]),
                 p2 = d3(m.positions[m.indices[3 * t + 2]]);
      const auto e1 = sub(p1, p0), e2 = sub(p2, p0);
      const auto pv = cross(d, e2);
      const double det = dot(e1, pv);
      if (std::abs(det) < 1e-15) continue;
      const auto tv = sub(o, p0);
      const double u = dot(tv, pv) / det;
      const auto qv = cross(tv, e1);
      const double v = dot(d, qv) / det;
      const double dist = dot(e2, qv) / det;
      if (u < 0 || v < 0 || u + v > 1 || dist < double(ray.tmin) || dist > double(ray.tmax)) continue;
      if (dist < best.t) best = {mi, t, dist, u, v};
    }
  }
  return best;
}

using test::uniform_float;

// Rays from around the origin into the -z half-space (most hit something, some miss), with directions
// of varying length: t is measured in units of |d|.
Ray random_ray(std::mt19937_64& rng) {
  Ray r;
  r.o = {uniform_float(rng) - 0.5f, uniform_float(rng) - 0.5f, uniform_float(rng) * 0.5f};
  r.d = Vec3f(2.5f * (uniform_float(rng) - 0.3f), 2 * (uniform_float(rng) - 0.5f), -1.0f) * (0.5f + 2 * uniform_float(rng));
  return r;
}

// How far a hit may be from the reference and still count as the same: the reference's distance to
// the nearest triangle edge decides whether a ray is too close to call.
bool near_edge(const Reference& ref) {
  const double w = 1 - ref.u - ref.v;
  return std::min({ref.u, ref.v, w}) < 1e-4;
}

void expect_matches(const Hit& hit, const Reference& ref, const char* what) {
  if (ref.mesh == kInvalidId) {
    EXPECT_FALSE(hit.valid()) << what << ": reference misses, Embree hit mesh " << hit.mesh << " at t " << hit.t;
    EXPECT_EQ(hit.mesh, kInvalidId) << what;
    return;
  }
  ASSERT_TRUE(hit.valid()) << what << ": reference hits mesh " << ref.mesh << " at t " << ref.t;
  EXPECT_EQ(hit.mesh, ref.mesh) << what;
  EXPECT_EQ(hit.triangle, ref.triangle) << what;
  EXPECT_NEAR(double(hit.t), ref.t, 1e-5 * ref.t) << what;
  EXPECT_NEAR(double(hit.u), ref.u, 1e-4) << what;
  EXPECT_NEAR(double(hit.v), ref.v, 1e-4) << what;
}

TEST(Accel, ClosestHitMatchesAnalyticAnswers) {
  const Scene scene = test_scene();
  const Accel accel(scene);
  // Straight down the axis through the triangle at z = -2: t = 2, point (0, 0, -2), whose barycentrics
  // are (u, v) = (0.5, 0.5) (p = p0 + u (p1 - p0) + v (p2 - p0)).
  Hit h = accel.intersect(Ray{{0, 0, 0}, {0, 0, -1}});
  ASSERT_TRUE(h.valid());
  EXPECT_EQ(h.mesh, 0u);
  EXPECT_EQ(h.triangle, 0u);
  EXPECT_FLOAT_EQ(h.t, 2.0f);
  EXPECT_NEAR(h.u, 0.5f, 1e-6f);
  EXPECT_NEAR(h.v, 0.5f, 1e-6f);
  // A direction of length 4: t in units of |d|, so 0.5.
  h = accel.intersect(Ray{{-0.5f, -0.5f, 0}, {0, 0, -4}});
  ASSERT_TRUE(h.valid());
  EXPECT_FLOAT_EQ(h.t, 0.5f);
  EXPECT_NEAR(h.u, 0.25f, 1e-6f);
  EXPECT_NEAR(h.v, 0.25f, 1e-6f);
  // Outside the triangle (x + y > 0 at z = -2) the quad behind it is hit, its second triangle
  // (0, 2, 3) for points above the diagonal y = x: at (0.5, 0.8) u = (x + 3) / 6 ... of that triangle,
  // p = p0 + u (p2 - p0) + v (p3 - p0) with p0 = (-3, -3), p2 = (3, 3), p3 = (-3, 3): u = (x + 3) / 6,
  // v = (y - x) / 6.
  h = accel.intersect(Ray{{0.5f, 0.8f, 1}, {0, 0, -1}});
  ASSERT_TRUE(h.valid());
  EXPECT_EQ(h.mesh, 2u) << "mesh ids are scene mesh indices, across an empty mesh";
  EXPECT_EQ(h.triangle, 1u);
  EXPECT_FLOAT_EQ(h.t, 6.0f);
  EXPECT_NEAR(h.u, 3.5f / 6, 1e-6f);
  EXPECT_NEAR(h.v, 0.3f / 6, 1e-6f);
  // Both faces are hit: from behind the triangle, going +z.
  h = accel.intersect(Ray{{-0.5f, -0.5f, -3}, {0, 0, 1}});
  ASSERT_TRUE(h.valid());
  EXPECT_EQ(h.mesh, 0u);
  EXPECT_FLOAT_EQ(h.t, 1.0f);
}

TEST(Accel, IntervalAndMisses) {
  const Scene scene = test_scene();
  const Accel accel(scene);
  // tmin past the triangle: the quad behind it.
  Hit h = accel.intersect(Ray{{0, 0, 0}, {0, 0, -1}, 3.0f});
  ASSERT_TRUE(h.valid());
  EXPECT_EQ(h.mesh, 2u);
  EXPECT_FLOAT_EQ(h.t, 5.0f);
  // tmax short of the triangle: nothing.
  h = accel.intersect(Ray{{0, 0, 0}, {0, 0, -1}, 0.0f, 1.9f});
  EXPECT_FALSE(h.valid());
  EXPECT_EQ(h.mesh, kInvalidId);
  EXPECT_EQ(h.t, kInfinity);
  // Away from everything, and parallel to the planes.
  EXPECT_FALSE(accel.intersect(Ray{{0, 0, 0}, {0, 0, 1}}).valid());
  EXPECT_FALSE(accel.intersect(Ray{{0, 0, -3}, {1, 0, 0}}).valid());
  EXPECT_FALSE(accel.intersect(Ray{{10, 10, 0}, {0, 0, -1}}).valid());
}

TEST(Accel, RandomRaysMatchTheReference) {
  const Scene scene = test_scene();
  const Accel accel(scene);
  std::mt19937_64 rng(17);
  int hits = 0, misses = 0, per_mesh[4] = {};
  for (int i = 0; i < 20000; ++i) {
    Ray r = random_ray(rng);
    if (i % 3 == 1) r.tmin = 2.5f * uniform_float(rng);
    if (i % 3 == 2) r.tmax = 1 + 4 * uniform_float(rng);
    const Reference ref = reference_hit(scene, r);
    if (ref.mesh != kInvalidId && near_edge(ref)) continue;
    expect_matches(accel.intersect(r), ref, "single ray");
    if (HasFailure()) {
      ADD_FAILURE() << "ray " << i << " o " << r.o.x << " " << r.o.y << " " << r.o.z << " d " << r.d.x << " " << r.d.y
                    << " " << r.d.z << " [" << r.tmin << ", " << r.tmax << "]";
      return;
    }
    if (ref.mesh == kInvalidId) {
      ++misses;
    } else {
      ++hits;
      ++per_mesh[ref.mesh];
    }
  }
  // The rays exercise every mesh and both outcomes.
  EXPECT_GT(misses, 1000);
  EXPECT_GT(per_mesh[0], 1000);
  EXPECT_GT(per_mesh[2], 1000);
  EXPECT_GT(per_mesh[3], 100);
}

TEST(Accel, OcclusionOfOpenSegments) {
  const Scene scene = test_scene();
  const Accel accel(scene);
  EXPECT_TRUE(accel.occluded(Ray{{0, 0, 0}, {0, 0, -1}, 0.0f, 2.5f}));
  EXPECT_FALSE(accel.occluded(Ray{{0, 0, 0}, {0, 0, -1}, 0.0f, 1.9f}));
  EXPECT_FALSE(accel.occluded(Ray{{0, 0, 0}, {0, 0, -1}, 2.1f, 4.9f})) << "between the triangle and the quad";
  EXPECT_FALSE(accel.occluded(Ray{{0, 0, 0}, {0, 0, 1}}));
  // segment_ray between two surface points that see each other, and across a blocker.
  EXPECT_FALSE(accel.occluded(segment_ray({-0.5f, -0.5f, -2}, {0, 0, 1}, {0, 0, 0}, Vec3f(0.0f))));
  EXPECT_TRUE(accel.occluded(segment_ray({-0.5f, -0.5f, -5}, {0, 0, 1}, {-0.5f, -0.5f, 0}, Vec3f(0.0f))));
  EXPECT_FALSE(accel.occluded(segment_ray({-0.5f, -0.5f, -5}, {0, 0, 1}, {-0.5f, -0.5f, -2}, {0, 0, -1})))
      << "the segment's own end surfaces do not block it";
  // Random segments against the reference: blocked exactly when the reference hits inside.
  std::mt19937_64 rng(5);
  int blocked = 0, clear = 0;
  for (int i = 0; i < 20000; ++i) {
    Ray r = random_ray(rng);
    r.tmin = uniform_float(rng);
    r.tmax = r.tmin + 4 * uniform_float(rng);
    const Reference ref = reference_hit(scene, r);
    if (ref.mesh != kInvalidId && near_edge(ref)) continue;
    if (ref.mesh != kInvalidId && (std::abs(ref.t - double(r.tmax)) < 1e-4 || std::abs(ref.t - double(r.tmin)) < 1e-4)) continue;
    const bool expected = ref.mesh != kInvalidId;
    ASSERT_EQ(accel.occluded(r), expected) << "segment " << i << " reference t " << ref.t;
    (expected ? blocked : clear) += 1;
  }
  EXPECT_GT(blocked, 2000);
  EXPECT_GT(clear, 2000);
}

template <int N>
void check_packets(const Scene& scene, const Accel& accel, uint64_t seed) {
  std::mt19937_64 rng(seed);
  int compared = 0;
  for (int p = 0; p < 500; ++p) {
    RayPacket<N> packet;
    for (int i = 0; i < N; ++i) {
      packet.rays[i] = random_ray(rng);
      if (i % 4 == 3) packet.rays[i].tmax = 1 + 4 * uniform_float(rng);
      packet.active[i] = (rng() % 5) != 0;
    }
    Hit hits[N];
    accel.intersect<N>(packet, hits);
    bool blocked[N] = {};
    accel.occluded<N>(packet, blocked);
    for (int i = 0; i < N; ++i) {
      if (!packet.active[i]) {
        EXPECT_FALSE(hits[i].valid()) << "inactive lane " << i << " keeps a miss";
        EXPECT_FALSE(blocked[i]) << "inactive lane " << i;
        continue;
      }
      const Hit single = accel.intersect(packet.rays[i]);
      ASSERT_EQ(hits[i].mesh, single.mesh) << "packet " << p << " lane " << i;
      if (single.valid()) {
        EXPECT_EQ(hits[i].triangle, single.triangle);
        EXPECT_NEAR(hits[i].t, single.t, 1e-6f * single.t);
        EXPECT_NEAR(hits[i].u, single.u, 1e-5f);
        EXPECT_NEAR(hits[i].v, single.v, 1e-5f);
      }
      ASSERT_EQ(blocked[i], accel.occluded(packet.rays[i])) << "packet " << p << " lane " << i;
      // and both against the reference, away from edges
      const Reference ref = reference_hit(scene, packet.rays[i]);
      if (ref.mesh == kInvalidId || !near_edge(ref)) expect_matches(hits[i], ref, "packet lane");
      ++compared;
    }
  }
  EXPECT_GT(compared, 500 * N / 2);
}

TEST(Accel, PacketsAgreeWithSingleRays) {
  const Scene scene = test_scene();
  const Accel accel(scene);
  check_packets<8>(scene, accel, 3);
  check_packets<16>(scene, accel, 4);
  const int w = Accel::native_packet_width();
  EXPECT_TRUE(w == 4 || w == 8 || w == 16) << w;
}

TEST(Accel, EmptySceneHitsNothing) {
  Scene empty;
  empty.source = "test:empty";
  const Accel accel(empty);
  EXPECT_FALSE(accel.intersect(Ray{{0, 0, 0}, {0, 0, -1}}).valid());
  EXPECT_FALSE(accel.occluded(Ray{{0, 0, 0}, {0, 0, -1}}));
  RayPacket<8> packet;
  for (int i = 0; i < 8; ++i) {
    packet.rays[i] = Ray{{0, 0, 0}, {float(i) - 4, 1, -1}};
    packet.active[i] = true;
  }
  Hit hits[8];
  bool blocked[8] = {};
  accel.intersect<8>(packet, hits);
  accel.occluded<8>(packet, blocked);
  for (int i = 0; i < 8; ++i) {
    EXPECT_FALSE(hits[i].valid());
    EXPECT_FALSE(blocked[i]);
  }
}

// Rays leaving a surface point from offset_ray_origin towards the side of the normal never re-hit that
// surface, at small and large coordinates (the offset scales with the point's magnitude); the offset
// point lies on the normal's side.
TEST(Accel, OffsetOriginsDoNotReHitTheirSurface) {
  for (float scale : {1.0f, 1000.0f, 1e5f}) {
    Scene s;
    s.source = "test:offset";
    s.materials.push_back(Material{});
    s.meshes.resize(1);
    Mesh& m = s.meshes[0];
    add_quad(m, Vec3f(-1, -1, -2) * scale, Vec3f(2, 0, 0.3f) * scale, Vec3f(0, 2, 0.1f) * scale);
    pad_for_embree(s);
    const Accel accel(s);
    const Vec3f n = normalize(cross(m.positions[1] - m.positions[0], m.positions[3] - m.positions[0]));
    std::mt19937_64 rng(9);
    int self_hits = 0;
    for (int i = 0; i < 2000; ++i) {
      const float b1 = uniform_float(rng), b2 = uniform_float(rng);
      const Vec3f p = m.positions[0] + b1 * (m.positions[1] - m.positions[0]) + b2 * (m.positions[3] - m.positions[0]);
      const Vec3f side = (i % 2) ? n : -n;
      const Vec3f o = offset_ray_origin(p, side);
      EXPECT_GT(dot(o - p, side), 0.0f) << "scale " << scale;
      // A direction in the hemisphere of `side`, down to grazing
      Vec3f d = normalize(Vec3f(uniform_float(rng) - 0.5f, uniform_float(rng) - 0.5f, uniform_float(rng) - 0.5f));
      if (dot(d, side) < 0) d = d - 2 * dot(d, side) * side;
      if (!(dot(d, side) > 1e-3f)) continue;
      self_hits += accel.intersect(Ray{o, d}).valid();
    }
    EXPECT_EQ(self_hits, 0) << "scale " << scale;
  }
}

}  // namespace
}  // namespace candela
