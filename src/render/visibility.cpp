#include "render/visibility.h"

#include <tbb/parallel_for.h>

#include "core/sampling.h"
#include "lights/lights.h"

namespace candela {

std::vector<uint8_t> unoccluded_lights(const Scene& scene, const Accel& accel, const Vec3f& p, int area_samples) {
  std::vector<uint8_t> seen(scene.lights.size(), 0);
  tbb::parallel_for(size_t(0), scene.lights.size(), [&](size_t i) {
    const Light& light = scene.lights[i];
    if (const auto* pl = std::get_if<PointLight>(&light)) {
      seen[i] = !accel.occluded(segment_ray(p, Vec3f(0.0f), pl->position, Vec3f(0.0f)));
      return;
    }
    if (const auto* sl = std::get_if<SpotLight>(&light)) {
      seen[i] = !accel.occluded(segment_ray(p, Vec3f(0.0f), sl->position, Vec3f(0.0f)));
      return;
    }
    if (is_infinite_light(light)) {  // a few directions the light sends from, towards the sky
      for (int s = 0; s < area_samples && !seen[i]; ++s) {
        Sampler sampler(0x5eed, uint32_t(i), 0, uint32_t(s));
        if (auto ls = sample_li(scene, uint32_t(i), LightSampleContext{p, Vec3f(0.0f)}, sampler.get2d()))
          seen[i] = !accel.occluded(segment_ray(p, Vec3f(0.0f), ls->p_light, Vec3f(0.0f)));
      }
      return;
    }
    const auto& a = std::get<AreaLight>(light);
    const Mesh& mesh = scene.meshes[a.mesh];
    for (int s = 0; s < area_samples && !seen[i]; ++s) {
      Sampler sampler(0x5eed, uint32_t(i), 0, uint32_t(s));
      float u = sampler.get1d();
      const uint32_t tri = scene.area_triangles[a.first + pick_area_light_triangle(scene, a, u)];
      const Vec2f b = sample_uniform_triangle(sampler.get2d());
      const Vec3f p0 = triangle_vertex(mesh, tri, 0), p1 = triangle_vertex(mesh, tri, 1), p2 = triangle_vertex(mesh, tri, 2);
      const Vec3f q = p0 * (1 - b.x - b.y) + p1 * b.x + p2 * b.y;
      const Vec3f n = normalize(cross(p1 - p0, p2 - p0));
      seen[i] = !accel.occluded(segment_ray(p, Vec3f(0.0f), q, n));
    }
  });
  return seen;
}

}  // namespace candela
