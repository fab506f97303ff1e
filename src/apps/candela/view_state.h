// A view as a small JSON file: the pose, the render settings and the scene edits a picture was made
// with. The viewer writes one beside every screenshot; `candela render --view FILE` renders the same
// frame headless (bit-identical: docs/VIEWER.md).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "render/renderer.h"
#include "scene/scene.h"

namespace candela {

struct ViewState {
  std::string scene;
  CameraDesc pose;
  RenderOptions options;  // width, height, seed, max_depth, integrator ("igi" or "path"), light_sampler, igi, spp
  float exposure = 0;
  std::vector<uint32_t> lights_off;
  std::vector<std::pair<uint32_t, Vec3f>> material_colors;
};

// Written atomically.
void save_view_state(const std::string& path, const ViewState& v);
// Throws UserError naming the file and the field for anything malformed, and for light or material
// indices the scene (when given) does not have.
ViewState load_view_state(const std::string& path, const Scene* scene = nullptr);

}  // namespace candela
