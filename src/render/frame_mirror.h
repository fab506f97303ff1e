// The viewer on several ranks (docs/DISTRIBUTED.md): rank 0's calls to its FrameRenderer (frames,
// light and material edits, settings, resets) and its progressive path-tracing passes are mirrored on
// every other rank's renderer, so all ranks keep the same frame state and render the tiles rank 0
// hands out. Without a farm of several processes it simply forwards to the renderer.
#pragma once

#include <memory>
#include <optional>

#include "film/film.h"
#include "lights/lightsamplers.h"
#include "render/frame_renderer.h"

namespace candela {

class FrameMirror {
 public:
  // The server (or a single process): `options` as FrameRenderer takes them. Workers construct theirs
  // in follow().
  FrameMirror(Scene& scene, const RenderOptions& options, TileFarm* farm);
  ~FrameMirror();  // the server tells the workers to stop following

  const Image& render_frame(const CameraDesc& pose);
  void set_light_enabled(uint32_t light, bool on);
  void set_material_color(uint32_t material, const Vec3f& color);
  void set_time_of_day(double hours);
  void set_options(const RenderOptions& options);
  void reset();
  // One progressive path-tracing pass (sample index `spp`) of `pose` into `film`, with the light BVH
  // over the scene's lights as they are now (the viewer's M mode).
  void path_pass(const CameraDesc& pose, const RenderOptions& options, uint32_t spp, Film& film);

  const FrameStats& stats() const { return fr_->stats(); }
  std::span<const double> light_pdf() const { return fr_->light_pdf(); }
  const RenderOptions& options() const { return fr_->options(); }
  bool light_enabled(uint32_t light) const { return fr_->light_enabled(light); }
  const Accel& accel() const { return fr_->accel(); }

  // A worker: builds its renderer from the server's first message and applies the server's calls
  // until the server's mirror goes away.
  static void follow(Scene& scene, TileFarm& farm);

 private:
  FrameMirror() = default;
  void path_tiles(const CameraDesc& pose, const RenderOptions& options, uint32_t spp, Film& film);

  Scene* scene_ = nullptr;
  TileFarm* farm_ = nullptr;  // null: forward only
  std::unique_ptr<FrameRenderer> fr_;
  std::optional<LightSampler> bvh_;  // the path passes' light choice, rebuilt after light edits
};

}  // namespace candela
