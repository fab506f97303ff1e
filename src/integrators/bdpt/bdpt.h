// Bidirectional path tracer (Veach 1997, ch. 10; Veach & Guibas 1995), in the style of pbrt-v4's
// BDPTIntegrator: for every pixel sample one camera subpath and one light subpath, and every connection
// strategy (s, t) between them, each weighted by multiple importance sampling over all strategies that
// could have produced the same path (balance or power heuristic, Veach 1997 sec. 9.2 and 10.2).
//
// Strategies (s light vertices, t camera vertices; depth = s + t - 2 bounces, as pbrt-v4 counts maxdepth,
// so max_depth means the same as for the path tracer):
//   s = 0        the camera subpath hits an area light;
//   s = 1        a point on a light chosen by the LightSampler from the camera vertex (sample(u, ctx) /
//                pmf(ctx, light)) and sample_li, as the path tracer's next-event estimation;
//   t = 1        a light subpath vertex connected to the eye, splatted onto the pixel it projects to;
//   s, t >= 2    the two subpath ends joined by a visibility ray.
// Light subpaths start at a light chosen with LightSampler::sample_emitter (pmf_emitter) and a ray from
// sample_le, or for a light at infinity (sun, environment) from sample_infinite_le: a line from a disc
// beyond the scene or through a window portal (the portal chosen near the camera). Camera subpaths that
// leave the scene end on a vertex at infinity, one strategy s = 0 per light at infinity; such vertices
// carry a direction, with pbrt-v4's convention for their densities (see Vertex in path_builder.h). Both subpaths use Russian roulette on their BSDF throughput after the second vertex.
//
// Splats (t = 1) land on any pixel, from any tile and thread; they go to an owned SplatFilm of
// fixed-point atomic sums, so images stay bit-identical for any thread count. The final image is
// film.image() + splat_image(samples per pixel).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "camera/importance.h"
#include "film/splat.h"
#include "integrators/integrator.h"
#include "scene/interaction.h"

namespace candela {

enum class MISHeuristic : uint8_t {
  Balance,  // w_s = p_s / sum_i p_i (pbrt-v4's choice)
  Power,    // w_s = p_s^2 / sum_i p_i^2 (the path tracer's choice)
};

struct BDPTSettings {
  MISHeuristic heuristic = MISHeuristic::Power;
};

// One contribution splatted at a film position (pixels, x right, y down).
struct BDPTSplat {
  Vec2f raster;
  Vec3f L;  // MIS-weighted, to be summed and divided by the samples per pixel
};

// The MIS-weighted contribution of one (s, t) strategy of one pixel sample (for tests and debugging).
struct BDPTStrategyRecord {
  int s = 0, t = 0;
  Vec3f L;           // weighted contribution (zero ones, blocked connections among them, are not recorded)
  float weight = 0;  // MIS weight in [0, 1]
};

// Everything one pixel sample produces.
struct BDPTSampleResult {
  Vec3f L;                       // sum of the t >= 2 strategies: radiance for the sample's own pixel
  std::vector<BDPTSplat> splats;  // t = 1 strategies
  std::vector<BDPTStrategyRecord> strategies;  // every strategy with a non-zero contribution, if recorded
  bool finite = true;            // false when any contribution was NaN or infinite (the sample is dropped)
};

class BDPTIntegrator final : public Integrator {
 public:
  // The splat film has the camera's resolution and starts empty.
  explicit BDPTIntegrator(const RenderContext& ctx, BDPTSettings settings = {});
  ~BDPTIntegrator() override;

  // As Integrator::render_tile. Splats go to the owned splat film (thread-safe, order-independent). A
  // sample with any non-finite contribution is dropped whole (film.add_dropped_sample, no splats).
  void render_tile(const TileRect& tile, uint32_t sample_begin, uint32_t sample_end, Film& film,
                   RayCounters& counters) const override;

  // The splat image for a render that took spp_total samples in every pixel: sum of splats / spp_total.
  // Add it to Film::image(). Black when spp_total is 0.
  Image splat_image(uint64_t spp_total) const;
  // The same for a render whose pixels have unequal sample counts (an interrupted pass): every pixel
  // sample traced one light subpath, so the splat sums are divided by pixel_samples / pixel count
  // (pass Film::total_samples()).
  Image splat_image_for_samples(uint64_t pixel_samples) const override;
  const SplatFilm& splats() const { return splats_; }
  SplatFilm* splat_film() override { return &splats_; }
  // Empties the splat film (e.g. before rendering again with the same integrator).
  void clear_splats() { splats_.clear(); }

  // Scratch memory for sample(); one per thread, reused across samples.
  class Workspace {
   public:
    Workspace();
    ~Workspace();
    Workspace(const Workspace&) = delete;
    Workspace& operator=(const Workspace&) = delete;
    struct Impl;  // defined in path_builder.h (the subpath vertices and MIS scratch)

   private:
    friend class BDPTIntegrator;
    std::unique_ptr<Impl> impl_;
  };

  // Traces one pixel sample: camera subpath from cs (whose ray and first hit come from
  // for_each_camera_ray with the same sample index), light subpath, and all connections. Random numbers
  // are Sampler(seed, pixel, sample_index) from dimension 1 on (0 is the pixel position). Writes `out`
  // (overwritten, its vectors reused); adds the rays it traces to `counters`; records every strategy's
  // contribution when record_strategies. Does not touch the film or the splat film.
  void sample(const CameraSample& cs, uint32_t sample_index, Workspace& ws, BDPTSampleResult& out,
              RayCounters& counters, bool record_strategies = false) const;

  const BDPTSettings& bdpt_settings() const { return bdpt_; }

  // For tests (tests/integrators/test_bdpt.cpp): the MIS weight the renderer's weight function gives
  // each strategy (s, n - s), s = 0 .. n - 1, when that strategy made the full path x_0 .. x_{n-1}.
  // points[0] is x_0 on light `light`: an area light's surface point, or for a point or spot light its
  // position (only p is read), for a light at infinity the direction towards it (p, any length);
  // points[1 ..] are the surface vertices x_1 .. x_{n-2} (not specular), in
  // order from the light; x_{n-1} is the camera's eye. For each s the subpaths get the densities
  // camera_subpath, light_subpath and the random walk would have given them had they sampled these
  // vertices (pdf_fwd from the predecessor, pdf_rev from the successor), and the connection vertex the
  // light sampler's or the camera's; then the same weight function render_tile uses runs. Weights of
  // strategies that cannot make the path (s = 0 for a delta light) are 0. The geometry must be
  // sampleable by every strategy (each vertex in front of its neighbours, x_{n-2} inside the image).
  std::vector<float> path_mis_weights(uint32_t light, std::span<const SurfacePoint> points) const;

 private:
  RenderContext ctx_;
  BDPTSettings bdpt_;
  CameraImportance camera_;
  std::vector<float> portal_pmf_;  // emission through the portals, chosen near the camera (portal_pmf_near)
  mutable SplatFilm splats_;  // atomic sums: written by const render_tile from many threads
};

}  // namespace candela
