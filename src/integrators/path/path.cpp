#include "integrators/path/path.h"

#include <array>
#include <type_traits>

#include "core/sampling.h"
#include "integrators/guide/guide.h"
#include "lights/lights.h"
#include "materials/bsdf.h"
#include "scene/interaction.h"

namespace candela {

namespace {

// Sampler dimensions: 0 is the pixel position; each bounce then uses a fixed block of four, so that
// a dimension always means the same thing whatever happened before.
constexpr uint32_t kDimsPerBounce = 4;
constexpr uint32_t bounce_dimension(int depth) { return 1 + kDimsPerBounce * uint32_t(depth); }
// The guide's choice between its distribution and the BSDF's: one dimension per bounce in a range of its
// own (the sampler's dimensions are independent hashes), so that every other dimension, and so every
// image rendered without a guide, stays what it was.
constexpr uint32_t kGuideDimension = 1u << 24;

// What trains the guide, at most this many records per path (two per vertex; deeper ones are left out)
constexpr int kMaxGuideRecords = 24;
struct GuideRecord {
  uint64_t key;   // the vertex's cell
  uint32_t bin;   // the bounce direction's bin, or kGuideRadianceBin: the arrival at the vertex
  Vec3f beta;     // throughput after the bounce, or on arrival (both before Russian roulette)
  Vec3f L;        // radiance gathered before it
  float weight;   // |cos theta_i| / pdf of the bounce; 1 for an arrival
};

// The steps of PathIntegrator::li_impl, inline: the per-path loop stays one function for the compiler.

// Emission of the area light at sp hit by the camera or a BSDF-sampled ray: adds beta Le to L,
// MIS-weighted against next-event estimation from prev_ctx when a non-specular bounce found it, and
// credits the light with it (the frame loop's TileCredit not for emitters the camera sees directly).
template <typename Credit>
inline void add_emission(const RenderContext& ctx, const SurfacePoint& sp, const Vec3f& wo, int depth,
                         bool specular_bounce, float prev_bsdf_pdf, const LightSampleContext& prev_ctx,
                         const Vec3f& beta, Vec3f& L, Credit* credit) {
  Vec3f Le = area_emission(ctx.scene, sp.light, sp.ng, wo);
  if (!is_black(Le)) {
    Vec3f contribution = beta * Le;
    if (depth > 0 && !specular_bounce) {
      float light_pdf = ctx.light_sampler.pmf(prev_ctx, sp.light) * pdf_li(ctx.scene, sp.light, prev_ctx, sp.p, sp.ng);
      contribution *= power_heuristic(prev_bsdf_pdf, light_pdf);
    }
    L += contribution;
    constexpr bool kCreditsDirectView = !std::is_same_v<Credit, TileCredit>;
    if (credit && (kCreditsDirectView || depth > 0)) credit->add_hit(sp.light, double(luminance(contribution)));
  }
}

// Emission of the lights at infinity along a ray that left the scene in unit direction d (the camera's
// or a BSDF-sampled one), weighted as add_emission weights an area light's.
template <typename Credit>
inline void add_infinite_emission(const RenderContext& ctx, const Vec3f& d, int depth, bool specular_bounce,
                                  float prev_bsdf_pdf, const LightSampleContext& prev_ctx, const Vec3f& beta, Vec3f& L,
                                  Credit* credit) {
  for (const uint32_t light : ctx.scene.infinite_lights) {
    const Vec3f Le = infinite_le(ctx.scene, light, d);
    if (is_black(Le)) continue;
    Vec3f contribution = beta * Le;
    if (depth > 0 && !specular_bounce) {
      const float light_pdf = ctx.light_sampler.pmf(prev_ctx, light) * pdf_li_infinite(ctx.scene, light, prev_ctx, d);
      contribution *= power_heuristic(prev_bsdf_pdf, light_pdf);
    }
    L += contribution;
    constexpr bool kCreditsDirectView = !std::is_same_v<Credit, TileCredit>;
    if (credit && (kCreditsDirectView || depth > 0)) credit->add_hit(light, double(luminance(contribution)));
  }
}

// Russian roulette on arrival, by what the cell's paths brought back (Vorba & Křivánek 2016): a path
// that can bring little against its pixel's estimate plays, one that can bring much goes on; cells
// without an estimate keep the throughput rule (pbrt-v4's, from the third vertex on). At depth 0 it
// takes the pixel's estimate; false when the path ends here.
inline bool guided_roulette(const PathGuide& guide, int64_t cell, int depth, float u_rr, Vec3f& beta,
                            float& pixel_estimate) {
  if (depth == 0) {
    pixel_estimate = guide.radiance(cell);
  } else {
    float survive = guide.survival(luminance(beta), cell, pixel_estimate);
    if (survive < 0) survive = depth >= 2 ? std::min(1.0f, max_component(beta)) : 1.0f;
    if (survive < 1) {
      if (u_rr >= survive) return false;
      beta /= survive;
    }
  }
  return true;
}

// Next-event estimation at the non-specular vertex sp: one light from the light sampler, MIS-weighted
// (power heuristic) against `sampling`'s density; adds the visible part to L and credits the sink with
// the visible and unoccluded values (and, for the cache's sinks, the value at the vertex).
template <typename Credit>
inline void sample_direct(const RenderContext& ctx, const SurfacePoint& sp, const Vec3f& wo,
                          const LightSampleContext& lctx, const BSDF& bsdf, const GuidedBSDF& sampling, float u_light,
                          const Vec2f& u_light_point, const Vec3f& beta, Vec3f& L, RayCounters& counters,
                          Credit* credit) {
  if (auto sampled = ctx.light_sampler.sample(u_light, lctx)) {
    if (sampled->light < counters.light_selected.size()) ++counters.light_selected[sampled->light];
    if (auto ls = sample_li(ctx.scene, sampled->light, lctx, u_light_point)) {
      Vec3f f = bsdf.f(wo, ls->wi) * absdot(ls->wi, sp.ns);
      if (!is_black(f) && !is_black(ls->L)) {
        ++counters.shadow_rays;
        const bool visible = !ctx.accel.occluded(segment_ray(sp.p, sp.ng, ls->p_light, ls->n_light));
        ++counters.nee_rays;
        counters.nee_rays_unoccluded += visible;
        if (visible || credit) {
          float light_pdf = sampled->pmf * ls->pdf;
          float w = ls->delta ? 1.0f : power_heuristic(light_pdf, sampling.pdf(wo, ls->wi));
          Vec3f contribution = beta * f * ls->L * (w / light_pdf);
          if (visible) L += contribution;
          if (credit) {
            double lum = double(luminance(contribution));
            credit->add_nee(sampled->light, visible ? lum : 0.0, lum);
            if constexpr (requires { credit->add_local(lctx, 0u, 0.0, 1.0); })
              credit->add_local(lctx, sampled->light,
                                visible ? double(luminance(f * ls->L)) / double(ls->pdf) : 0.0, double(sampled->pmf));
          }
        }
      }
    }
  }
}

// Guide training: what came back after each bounce, over the throughput after it, is the incident
// radiance along it (an unbiased estimate: Russian roulette's weight is in what came back), credited
// as luminance(L_i) |cos| / pdf to its bin; what came back after each arrival, over the throughput
// on arrival, to the cell's radiance (guide.h). L is the path's radiance.
inline void train_guide(GuideCredit* training, const GuideRecord* records, int count, const Vec3f& L) {
  for (int k = 0; k < count; ++k) {
    const GuideRecord& v = records[k];
    const Vec3f rest = L - v.L;
    Vec3f li(0.0f);
    for (int c = 0; c < 3; ++c) li[c] = v.beta[c] > 0 ? std::max(0.0f, rest[c]) / v.beta[c] : 0.0f;
    training->add(v.key, v.bin, double(luminance(li)) * double(v.weight));
  }
}

}  // namespace

Vec3f PathIntegrator::li(const Ray& camera_ray, const Hit& first_hit, Sampler& sampler, RayCounters& counters,
                         LightImportance* credit) const {
  return li_impl(camera_ray, first_hit, sampler, counters, credit);
}

Vec3f PathIntegrator::li(const Ray& camera_ray, const Hit& first_hit, Sampler& sampler, RayCounters& counters,
                         TileCredit* credit) const {
  return li_impl(camera_ray, first_hit, sampler, counters, credit);
}

Vec3f PathIntegrator::li(const Ray& camera_ray, const Hit& first_hit, Sampler& sampler, RayCounters& counters,
                         CacheLearningSink* credit) const {
  return li_impl(camera_ray, first_hit, sampler, counters, credit);
}

Vec3f PathIntegrator::li(const Ray& camera_ray, const Hit& first_hit, Sampler& sampler, RayCounters& counters,
                         PassLearning* credit) const {
  return li_impl(camera_ray, first_hit, sampler, counters, credit);
}

template <typename Credit>
Vec3f PathIntegrator::li_impl(const Ray& camera_ray, const Hit& first_hit, Sampler& sampler, RayCounters& counters,
                              Credit* credit) const {
  const Scene& scene = ctx_.scene;
  const int max_depth = ctx_.settings.max_depth;
  Vec3f L(0.0f), beta(1.0f);
  bool specular_bounce = false;
  float prev_bsdf_pdf = 0;
  LightSampleContext prev_ctx;
  Ray ray = camera_ray;
  Hit hit = first_hit;
  const PathGuide* guide = ctx_.guide && !ctx_.guide->empty() ? ctx_.guide : nullptr;
  // Russian roulette by the guide's learnt radiance (PathGuide::survival) against the pixel's estimate
  const bool guided_rr = guide && guide->rr_enabled();
  float pixel_estimate = -1;
  // Guide training: each arrival's and each sampled bounce's cell, throughput and the radiance so far
  constexpr bool kTrains = std::is_same_v<Credit, PassLearning>;
  GuideCredit* training = nullptr;
  if constexpr (kTrains) training = credit ? credit->guide : nullptr;
  std::array<GuideRecord, kTrains ? kMaxGuideRecords : 1> trained;
  int trained_count = 0;

  for (int depth = 0;; ++depth) {
    if (!hit.valid()) {  // the ray leaves the scene: the lights at infinity (none: the background is black)
      if (!scene.infinite_lights.empty())
        add_infinite_emission(ctx_, normalize(ray.d), depth, specular_bounce, prev_bsdf_pdf, prev_ctx, beta, L, credit);
      break;
    }
    SurfacePoint sp = surface_point(scene, hit.mesh, hit.triangle, hit.u, hit.v);
    Vec3f wo = normalize(-ray.d);

    // Emission of an area light hit by the camera or a BSDF-sampled ray
    if (sp.is_emitter()) add_emission(ctx_, sp, wo, depth, specular_bounce, prev_bsdf_pdf, prev_ctx, beta, L, credit);

    // Depth limit, as pbrt-v4: maxdepth 1 gives emission plus direct light
    if (depth == max_depth) break;

    BSDF bsdf(scene, sp);
    sampler.set_dimension(bounce_dimension(depth));
    const float u_light = sampler.get1d();
    const Vec2f u_light_point = sampler.get2d();
    const Vec2f u_bsdf = sampler.get2d();
    const float u_rr = sampler.get1d();
    LightSampleContext lctx{sp.p, sp.ng};
    const int64_t cell = guide ? guide->cell_of(sp.p, sp.ng) : -1;
    if constexpr (kTrains) {
      if (training && trained_count < kMaxGuideRecords) {
        const uint64_t key = credit->guide_grid.key(sp.p, sp.ng);
        if (key != kNoCell) trained[size_t(trained_count++)] = {key, kGuideRadianceBin, beta, L, 1.0f};
      }
    }
    // Russian roulette on arrival, by the guide's learnt radiance
    if (guided_rr && !guided_roulette(*guide, cell, depth, u_rr, beta, pixel_estimate)) break;
    // The bounce's distribution: the guide's mixture in a guided cell, else the BSDF (mirrors stay specular)
    const GuidedBSDF sampling(bsdf, guide, bsdf.is_specular() ? -1 : cell, guide ? guide->alpha() : 0.0f);

    // Next-event estimation: one light from the light sampler, MIS-weighted against BSDF sampling
    if (!bsdf.is_specular())
      sample_direct(ctx_, sp, wo, lctx, bsdf, sampling, u_light, u_light_point, beta, L, counters, credit);

    // BSDF (or guided) sampling for the next direction
    float u_guide = 0;
    if (sampling.guided()) {
      sampler.set_dimension(kGuideDimension + uint32_t(depth));
      u_guide = sampler.get1d();
    }
    auto bs = sampling.sample(wo, u_guide, u_bsdf);
    if (!bs) break;
    const float cos_i = absdot(bs->wi, sp.ns);
    beta *= bs->f * (cos_i / bs->pdf);
    specular_bounce = bs->specular;
    prev_bsdf_pdf = bs->pdf;
    prev_ctx = lctx;
    if constexpr (kTrains) {
      if (training && !bs->specular && trained_count < kMaxGuideRecords) {
        const uint64_t key = credit->guide_grid.key(sp.p, sp.ng);
        if (key != kNoCell) trained[size_t(trained_count++)] = {key, guide_bin(uint32_t(key & 7), bs->wi), beta, L, cos_i / bs->pdf};
      }
    }

    // Russian roulette (pbrt-v4: after two bounces, when the throughput has dropped below one), unless
    // the guide's roulette on arrival replaces it
    float rr = max_component(beta);
    if (!guided_rr && depth >= 1 && rr < 1) {
      float q = std::max(0.0f, 1 - rr);
      if (u_rr < q) break;
      beta /= 1 - q;
    }
    if (is_black(beta)) break;

    ray.o = offset_ray_origin(sp.p, face_forward(sp.ng, bs->wi));
    ray.d = bs->wi;
    ray.tmin = 0;
    ray.tmax = kInfinity;
    ++counters.bounce_rays;
    hit = ctx_.accel.intersect(ray);
  }
  // Guide training: the incident radiance after each recorded bounce and arrival
  train_guide(training, trained.data(), trained_count, L);
  return L;
}

void PathIntegrator::render_tile(const TileRect& tile, uint32_t sample_begin, uint32_t sample_end, Film& film,
                                 RayCounters& counters) const {
  render_tile_impl(tile, sample_begin, sample_end, film, counters, static_cast<LightImportance*>(nullptr));
}

void PathIntegrator::render_tile_learning(const TileRect& tile, uint32_t sample_begin, uint32_t sample_end, Film& film,
                                          RayCounters& counters, const PassLearning& learning) const {
  PassLearning sink = learning;
  render_tile_impl(tile, sample_begin, sample_end, film, counters, &sink);
  if (sink.guide) sink.guide->finish();  // merge the tile's duplicates now: the pass's parts stay small
}

template <typename Sink>
void PathIntegrator::render_tile_impl(const TileRect& tile, uint32_t sample_begin, uint32_t sample_end, Film& film,
                                      RayCounters& counters, Sink* sink) const {
  for (uint32_t s = sample_begin; s < sample_end; ++s) {
    for_each_camera_ray(ctx_, tile, s, [&](const CameraSample& cs) {
      ++counters.camera_rays;
      ++counters.samples;
      Sampler sampler(ctx_.settings.seed, uint32_t(cs.x), uint32_t(cs.y), s, 1);
      Vec3f L = li(cs.ray, cs.hit, sampler, counters, sink);
      if (is_finite(L)) {
        film.add_sample(cs.x, cs.y, L);
      } else {
        ++counters.nonfinite;
        film.add_dropped_sample(cs.x, cs.y);
      }
    });
  }
}

}  // namespace candela
