#include "integrators/bdpt/bdpt.h"

#include <algorithm>

#include "integrators/bdpt/path_builder.h"

namespace candela {

using bdpt::PathBuilder;
using bdpt::Vertex;
using bdpt::VertexType;

BDPTIntegrator::Workspace::Workspace() : impl_(std::make_unique<Impl>()) {}
BDPTIntegrator::Workspace::~Workspace() = default;

BDPTIntegrator::BDPTIntegrator(const RenderContext& ctx, BDPTSettings settings)
    : ctx_(ctx),
      bdpt_(settings),
      camera_(ctx.camera),
      portal_pmf_(portal_pmf_near(ctx.scene, camera_.eye)),
      splats_(ctx.camera.width(), ctx.camera.height()) {}

BDPTIntegrator::~BDPTIntegrator() = default;

void BDPTIntegrator::sample(const CameraSample& cs, uint32_t sample_index, Workspace& ws, BDPTSampleResult& out,
                            RayCounters& counters, bool record_strategies) const {
  out.L = Vec3f(0.0f);
  out.splats.clear();
  out.strategies.clear();
  out.finite = true;
  Sampler sampler(ctx_.settings.seed, uint32_t(cs.x), uint32_t(cs.y), sample_index, 1);
  PathBuilder builder(ctx_, camera_, bdpt_.heuristic, portal_pmf_, *ws.impl_, sampler, counters);

  // Both subpaths, as long as pbrt-v4 makes them: max_depth + 2 camera vertices (with the eye) and
  // max_depth + 1 light vertices (with the point on the light)
  const int64_t max_depth = std::max(0, ctx_.settings.max_depth);
  builder.camera_subpath(cs.ray, cs.hit, max_depth + 1);
  builder.light_subpath(max_depth);
  const int n_camera = int(ws.impl_->camera.size());
  const int n_light = int(ws.impl_->light.size());

  // Every strategy (s, t) with depth s + t - 2 <= max_depth. s = 1 samples its own light point, so it
  // runs even when the light subpath is empty.
  Vertex sampled;
  auto add = [&](int s, int t, Vec3f L, const Vec2f& raster) {
    if (is_black(L)) return;
    float w = builder.mis_weight(s, t, sampled);
    L *= w;
    if (!is_finite(L)) out.finite = false;
    if (record_strategies) out.strategies.push_back({s, t, L, w});
    if (t == 1) out.splats.push_back({raster, L});
    else out.L += L;
  };
  for (int t = 1; t <= n_camera; ++t) {
    // A camera subpath that left the scene ends at infinity: only s = 0 joins there, once per light at
    // infinity (each with its own MIS weight)
    const bool at_infinity = ws.impl_->camera[size_t(t - 1)].infinite;
    for (int s = 0; s <= std::max(n_light, 1); ++s) {
      const int64_t depth = int64_t(s) + int64_t(t) - 2;
      if ((s == 1 && t == 1) || depth < 0 || depth > max_depth) continue;
      if (s > n_light && s != 1) continue;
      Vec2f raster;
      if (at_infinity) {
        if (s > 0) break;
        for (const uint32_t light : ctx_.scene.infinite_lights) {
          builder.set_infinite_end(light);
          add(0, t, builder.connect(0, t, sampled, raster), raster);
        }
        continue;
      }
      add(s, t, builder.connect(s, t, sampled, raster), raster);
    }
  }
}

std::vector<float> BDPTIntegrator::path_mis_weights(uint32_t light, std::span<const SurfacePoint> points) const {
  Sampler sampler(ctx_.settings.seed, 0, 0, 0, 1);
  RayCounters counters(ctx_.scene.lights.size());
  Workspace ws;
  PathBuilder builder(ctx_, camera_, bdpt_.heuristic, portal_pmf_, *ws.impl_, sampler, counters);
  // The full path as vertices: x_0 on the light (as light_subpath makes it), the surfaces, the eye
  std::vector<Vertex> full;
  const int n = int(points.size()) + 1;
  for (int j = 0; j < n; ++j) {
    Vertex v;
    if (j == 0 && is_infinite_light(ctx_.scene.lights[light])) {
      // At infinity: points[0].p is the direction towards the light
      v.type = VertexType::Light;
      v.infinite = true;
      v.dir = normalize(points[0].p);
      v.p = (points.size() > 1 ? points[1].p : camera_.eye) + v.dir;
      v.light = light;
      v.delta_light = builder.is_delta_infinite(light);
      v.pdf_fwd = ctx_.light_sampler.pmf_emitter(light);
    } else if (j == 0) {
      const SurfacePoint& sp = points[0];
      const bool delta = !std::holds_alternative<AreaLight>(ctx_.scene.lights[light]);
      v.type = VertexType::Light;
      v.p = sp.p;
      v.ng = delta ? Vec3f(0.0f) : sp.ng;
      v.ns = delta ? Vec3f(0.0f) : sp.ns;
      v.light = light;
      v.delta_light = delta;
      v.pdf_fwd = ctx_.light_sampler.pmf_emitter(light) * pdf_le(ctx_.scene, light, v.p, v.ng, Vec3f(0.0f)).pdf_pos;
      // For s = 0 the camera subpath reaches x_0 as an emissive surface, with its BSDF
      if (!delta) v.bsdf.emplace(ctx_.scene, sp);
    } else if (j == n - 1) {
      v.type = VertexType::Camera;
      v.p = camera_.eye;
    } else {
      const SurfacePoint& sp = points[size_t(j)];
      v.type = VertexType::Surface;
      v.p = sp.p;
      v.ng = sp.ng;
      v.ns = sp.ns;
      v.light = sp.light;
      v.bsdf.emplace(ctx_.scene, sp);
    }
    full.push_back(std::move(v));
  }
  std::vector<float> w(size_t(n), 0.0f);
  Vertex sampled;
  for (int s = 0; s < n; ++s) {
    if (s == 0 && full[0].delta_light) continue;
    w[size_t(s)] = builder.fixed_path_weight(full, s, sampled);
  }
  return w;
}

void BDPTIntegrator::render_tile(const TileRect& tile, uint32_t sample_begin, uint32_t sample_end, Film& film,
                                 RayCounters& counters) const {
  Workspace ws;
  BDPTSampleResult result;
  for (uint32_t s = sample_begin; s < sample_end; ++s) {
    for_each_camera_ray(ctx_, tile, s, [&](const CameraSample& cs) {
      ++counters.camera_rays;
      ++counters.samples;
      sample(cs, s, ws, result, counters);
      if (result.finite && is_finite(result.L)) {
        film.add_sample(cs.x, cs.y, result.L);
        for (const BDPTSplat& sp : result.splats) splats_.add(sp.raster.x, sp.raster.y, sp.L);
      } else {
        ++counters.nonfinite;
        film.add_dropped_sample(cs.x, cs.y);
      }
    });
  }
}

Image BDPTIntegrator::splat_image(uint64_t spp_total) const {
  return splats_.image(spp_total > 0 ? 1.0 / double(spp_total) : 0.0);
}

Image BDPTIntegrator::splat_image_for_samples(uint64_t pixel_samples) const {
  const double pixels = double(splats_.width()) * double(splats_.height());
  return splats_.image(pixel_samples > 0 ? pixels / double(pixel_samples) : 0.0);
}

}  // namespace candela
