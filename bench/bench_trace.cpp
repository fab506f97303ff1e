// Ray throughput through Candela's tracing layer against a bare Embree loop over the same scene and the
// same rays, in one run; and path-tracer samples per second on nexuiz-bleach.
//
//   ./build/bench/bench_trace --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// Every benchmark runs on one thread: items_per_second is rays (or samples) per second per core.
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "accel/accel.h"
#include "camera/camera.h"
#include "core/sampling.h"
#include "render/renderer.h"
#include "scene/interaction.h"
#include "scene/loaders.h"

namespace candela {
namespace {

constexpr int kWidth = 640, kHeight = 480;

// The scene, Candela's accel, a bare Embree scene over the same buffers, and the rays.
struct Fixture {
  Scene scene;
  std::unique_ptr<Accel> accel;
  RTCDevice device = nullptr;
  RTCScene bare = nullptr;
  std::vector<Ray> camera_rays;  // 4x4 pixel blocks in order: packet k is rays [16k, 16k + 16)
  std::vector<Ray> shadow_rays;  // from each camera hit towards a light chosen by hash

  Fixture() {
    const std::string path = std::string(CANDELA_SHARED_DIR) + "/scenes/nexuiz-bleach/bleach.gltf";
    scene = load_scene(path);
    accel = std::make_unique<Accel>(scene);

    // Bare Embree: the same shared buffers, the same build quality.
    device = rtcNewDevice(nullptr);
    bare = rtcNewScene(device);
    rtcSetSceneBuildQuality(bare, RTC_BUILD_QUALITY_HIGH);
    for (unsigned mi = 0; mi < scene.meshes.size(); ++mi) {
      const Mesh& m = scene.meshes[mi];
      if (m.triangle_count() == 0) continue;
      RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
      rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, m.positions.data(), 0, 12,
                                 m.positions.size());
      rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, m.indices.data(), 0, 12,
                                 m.triangle_count());
      rtcCommitGeometry(g);
      rtcAttachGeometryByID(bare, g, mi);
      rtcReleaseGeometry(g);
    }
    rtcCommitScene(bare);

    Camera camera(scene.cameras[0], kWidth, kHeight);
    for (int by = 0; by < kHeight; by += 4)
      for (int bx = 0; bx < kWidth; bx += 4)
        for (int i = 0; i < 16; ++i)
          camera_rays.push_back(camera.generate_ray(float(bx + i % 4) + 0.5f, float(by + i / 4) + 0.5f));
    for (size_t k = 0; k < camera_rays.size(); ++k) {
      const Ray& r = camera_rays[k];
      Hit h = accel->intersect(r);
      if (!h.valid()) continue;
      SurfacePoint sp = surface_point(scene, h.mesh, h.triangle, h.u, h.v);
      uint32_t li = uint32_t(mix64(k) % scene.lights.size());
      Vec3f target = std::visit(
          [&](const auto& l) -> Vec3f {
            using T = std::decay_t<decltype(l)>;
            if constexpr (std::is_same_v<T, PointLight> || std::is_same_v<T, SpotLight>) return l.position;
            else return sp.p + sp.ng;
          },
          scene.lights[li]);
      Ray s;
      s.o = offset_ray_origin(sp.p, face_forward(sp.ng, target - sp.p));
      s.d = target - s.o;
      s.tmax = 1.0f - 1e-4f;
      shadow_rays.push_back(s);
    }
  }
  ~Fixture() {
    rtcReleaseScene(bare);
    rtcReleaseDevice(device);
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void to_rtc(const Ray& r, RTCRay& out) {
  out.org_x = r.o.x;
  out.org_y = r.o.y;
  out.org_z = r.o.z;
  out.tnear = r.tmin;
  out.dir_x = r.d.x;
  out.dir_y = r.d.y;
  out.dir_z = r.d.z;
  out.time = 0;
  out.tfar = r.tmax;
  out.mask = 0xffffffffu;
  out.id = 0;
  out.flags = 0;
}

// ---- Camera rays ----

void BM_CameraPacket16_Candela(benchmark::State& state) {
  Fixture& f = fixture();
  RayPacket<16> packet;
  Hit hits[16];
  for (auto _ : state) {
    for (size_t k = 0; k < f.camera_rays.size(); k += 16) {
      for (int i = 0; i < 16; ++i) {
        packet.rays[i] = f.camera_rays[k + size_t(i)];
        packet.active[i] = true;
      }
      f.accel->intersect<16>(packet, hits);
      benchmark::DoNotOptimize(hits[0].t);
    }
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(f.camera_rays.size()));
}

void BM_CameraPacket16_Embree(benchmark::State& state) {
  Fixture& f = fixture();
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[16];
  uint32_t geom[16];
  float u[16], v[16], t[16];
  for (auto _ : state) {
    for (size_t k = 0; k < f.camera_rays.size(); k += 16) {
      for (int i = 0; i < 16; ++i) {
        const Ray& r = f.camera_rays[k + size_t(i)];
        valid[i] = -1;
        rh.ray.org_x[i] = r.o.x;
        rh.ray.org_y[i] = r.o.y;
        rh.ray.org_z[i] = r.o.z;
        rh.ray.tnear[i] = r.tmin;
        rh.ray.dir_x[i] = r.d.x;
        rh.ray.dir_y[i] = r.d.y;
        rh.ray.dir_z[i] = r.d.z;
        rh.ray.time[i] = 0;
        rh.ray.tfar[i] = r.tmax;
        rh.ray.mask[i] = 0xffffffffu;
        rh.ray.id[i] = unsigned(i);
        rh.ray.flags[i] = 0;
        rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
      }
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      rtcIntersect16(valid, f.bare, &ctx, &rh);
      // Read the results as a caller would (Candela's layer copies them into Hit records).
      for (int i = 0; i < 16; ++i) {
        geom[i] = rh.hit.geomID[i];
        u[i] = rh.hit.u[i];
        v[i] = rh.hit.v[i];
        t[i] = rh.ray.tfar[i];
      }
      benchmark::DoNotOptimize(geom[0]);
      benchmark::DoNotOptimize(u[0] + v[0] + t[0]);
    }
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(f.camera_rays.size()));
}

void BM_CameraSingle_Candela(benchmark::State& state) {
  Fixture& f = fixture();
  for (auto _ : state) {
    for (const Ray& r : f.camera_rays) {
      Hit h = f.accel->intersect(r);
      benchmark::DoNotOptimize(h.t);
    }
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(f.camera_rays.size()));
}

void BM_CameraSingle_Embree(benchmark::State& state) {
  Fixture& f = fixture();
  for (auto _ : state) {
    for (const Ray& r : f.camera_rays) {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
      RTCRayHit rh;
      to_rtc(r, rh.ray);
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(f.bare, &ctx, &rh);
      benchmark::DoNotOptimize(rh.ray.tfar);
    }
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(f.camera_rays.size()));
}

// ---- Shadow rays ----

void BM_Shadow_Candela(benchmark::State& state) {
  Fixture& f = fixture();
  for (auto _ : state) {
    size_t blocked = 0;
    for (const Ray& r : f.shadow_rays) blocked += f.accel->occluded(r);
    benchmark::DoNotOptimize(blocked);
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(f.shadow_rays.size()));
}

void BM_Shadow_Embree(benchmark::State& state) {
  Fixture& f = fixture();
  for (auto _ : state) {
    size_t blocked = 0;
    for (const Ray& r : f.shadow_rays) {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
      RTCRay ray;
      to_rtc(r, ray);
      rtcOccluded1(f.bare, &ctx, &ray);
      blocked += ray.tfar < 0;
    }
    benchmark::DoNotOptimize(blocked);
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(f.shadow_rays.size()));
}

// ---- Path tracer ----

void BM_PathTracer_Bleach(benchmark::State& state) {
  Fixture& f = fixture();
  RenderOptions o;
  o.width = 160;
  o.height = 120;
  o.spp = 4;
  o.threads = 1;
  o.light_sampler = state.range(0) == 0 ? LightSamplerKind::Uniform : LightSamplerKind::Power;
  uint64_t samples = 0, rays = 0;
  for (auto _ : state) {
    RenderResult r = render(f.scene, o);
    samples += r.counters.samples;
    rays += r.counters.total_rays();
    state.SetIterationTime(r.render_seconds);  // the passes only, not the BVH build
  }
  state.SetItemsProcessed(int64_t(samples));
  state.counters["rays_per_sample"] = double(rays) / double(samples);
  state.SetLabel(name(o.light_sampler));
}

BENCHMARK(BM_CameraPacket16_Candela)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CameraPacket16_Embree)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CameraSingle_Candela)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CameraSingle_Embree)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Shadow_Candela)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Shadow_Embree)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PathTracer_Bleach)->Arg(0)->Arg(1)->UseManualTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace candela

BENCHMARK_MAIN();
