// The integrator interface and what every integrator shares: the render context, the ray counters,
// and camera rays traced in packets.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "accel/accel.h"
#include "camera/camera.h"
#include "core/enum_names.h"
#include "film/film.h"
#include "film/splat.h"
#include "lights/lightsamplers.h"
#include "scene/scene.h"

namespace candela {

class PathGuide;
class GuideCredit;
struct InfiniteLeSample;

// Counts of work done, merged across tiles (sums of integers: independent of thread count and order).
struct RayCounters {
  uint64_t camera_rays = 0;
  uint64_t bounce_rays = 0;  // extension rays after the first hit
  uint64_t shadow_rays = 0;
  uint64_t nee_rays = 0;             // shadow rays towards a light chosen by the light sampler
  uint64_t nee_rays_unoccluded = 0;  // those of them that reached the light
  uint64_t samples = 0;      // pixel samples taken
  uint64_t nonfinite = 0;    // pixel samples dropped because they were NaN or infinite
  std::vector<uint64_t> light_selected;  // per light: how often next-event estimation chose it

  explicit RayCounters(size_t light_count = 0) : light_selected(light_count, 0) {}
  uint64_t total_rays() const { return camera_rays + bounce_rays + shadow_rays; }
  void merge(const RayCounters& o);
};

struct IntegratorSettings {
  int max_depth = 5;     // as pbrt-v4's maxdepth: 0 = emitters seen directly, 1 = direct light only
  uint64_t seed = 0;
  int packet_width = 16;  // camera-ray packet size: 8 or 16
};

// Everything an integrator reads while rendering; shared by all threads, never written.
struct RenderContext {
  const Scene& scene;
  const Accel& accel;
  const Camera& camera;
  const LightSampler& light_sampler;
  IntegratorSettings settings;
  // The path tracer's guide of its bounces (integrators/guide/guide.h); null or empty: BSDF sampling alone.
  // The driver may rebuild the object it points to between whole passes.
  const PathGuide* guide = nullptr;
};

// What the render's own samples teach between passes (render/renderer.cpp): the light cache's cells from
// the light sampler's shadow rays (`cells`, on `cell_grid`: the cache's progressive refinement), and the
// guide from every sampled bounce (`guide`, on `guide_grid`). Null parts learn nothing. As a credit sink
// of the path tracer, only the cells' add_local records.
struct PassLearning {
  CellCredit* cells = nullptr;
  CellGrid cell_grid;
  GuideCredit* guide = nullptr;
  CellGrid guide_grid;
  void add_nee(uint32_t, double, double) {}
  void add_hit(uint32_t, double) {}
  void add_local(const LightSampleContext& ctx, uint32_t light, double local, double pmf) {
    if (cells) cells->add(cell_grid.key(ctx.p, ctx.n), light, local, pmf);
  }
};

// Coarse object: one per render, virtual dispatch (per-sample types are closed sets elsewhere).
class Integrator {
 public:
  virtual ~Integrator() = default;
  // Adds samples [sample_begin, sample_end) of every pixel of `tile` to `film`. Different tiles may be
  // rendered concurrently; each pixel's samples are added in index order, so the result does not depend
  // on threads or tile size. Every random number comes from Sampler(seed, pixel, sample index).
  virtual void render_tile(const TileRect& tile, uint32_t sample_begin, uint32_t sample_end, Film& film,
                           RayCounters& counters) const = 0;
  // Light an integrator splats onto arbitrary pixels (BDPT's light paths reaching the camera), per pixel,
  // for a film holding `pixel_samples` samples in all; empty for integrators that splat nothing. The
  // image is film.image() plus this.
  virtual Image splat_image_for_samples(uint64_t /*pixel_samples*/) const { return {}; }
  // The film light paths splat onto (BDPT), or nullptr: distributed renders add the processes' sums,
  // checkpoints save and restore them.
  virtual SplatFilm* splat_film() { return nullptr; }
  // render_tile that also records what `learning` asks for (the light cache's cells, the guide's
  // samples); integrators that cannot just render.
  virtual void render_tile_learning(const TileRect& tile, uint32_t sample_begin, uint32_t sample_end, Film& film,
                                    RayCounters& counters, const PassLearning& /*learning*/) const {
    render_tile(tile, sample_begin, sample_end, film, counters);
  }
};

// The integrators (--integrator): the path tracer, BDPT, and Instant Global Illumination (which renders
// frames through the frame loop, render/frame_renderer.h, not tiles of samples).
enum class IntegratorKind : uint8_t { Path, Bdpt, Igi };
template <>
struct EnumNames<IntegratorKind> {
  static constexpr std::array<EnumName<IntegratorKind>, 3> table{
      {{IntegratorKind::Path, "path"}, {IntegratorKind::Bdpt, "bdpt"}, {IntegratorKind::Igi, "igi"}}};
};

// "path", "bdpt", "igi": the names --integrator accepts, for --help and error messages.
std::vector<std::string> integrator_names();
// The integrator named `name`; throws UserError "unknown integrator 'x' (choose one of: path, bdpt, igi)".
IntegratorKind parse_integrator(std::string_view name);
// Throws UserError for igi (it renders frames, not tiles).
std::unique_ptr<Integrator> create_integrator(IntegratorKind kind, const RenderContext& ctx);

// Camera rays for one sample index over a tile, traced in packets of 4x4 (16) or 4x2 (8) pixels aligned
// to the image grid, so the packets, and so the hits, do not depend on the tile size (which must be a
// multiple of 4). Calls fn(x, y, ray, hit) for each pixel of the tile in packet order. Sampler dimension
// 0 of each (pixel, sample) is the position inside the pixel.
struct CameraSample {
  int x, y;
  Ray ray;
  Hit hit;
};
template <typename Fn>
void for_each_camera_ray(const RenderContext& ctx, const TileRect& tile, uint32_t sample_index, Fn&& fn);

// The ray an emission sample of a light at infinity (lights/emission.h: sample_infinite_le) starts into
// the scene (IGI's VPL paths, BDPT's light subpaths): from the disc as sampled; from a portal offset into
// the room, and only when the portal sees the sky behind it along wi (one occlusion ray, added to
// `rays`). Empty when it does not: the sample carries nothing.
std::optional<Ray> infinite_emission_ray(const Scene& scene, const Accel& accel, const InfiniteLeSample& s, uint64_t& rays);

}  // namespace candela

#include "integrators/camera_packets.inl"
