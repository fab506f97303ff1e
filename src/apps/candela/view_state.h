// A view as a small JSON file: the pose, the render settings and the scene edits a picture was made
// with. The viewer writes one beside every screenshot; `candela render --view FILE` renders the same
// frame headless (bit-identical: docs/VIEWER.md).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "apps/candela/scene_edits.h"
#include "render/renderer.h"
#include "scene/scene.h"

namespace candela {

struct ViewState {
  std::string scene;
  // The scene as loaded, before any edit (scene_fingerprint, apps/candela/distributed.h): a view is
  // refused on another scene. Empty in views written before it was recorded (format candela-view-1).
  std::string scene_fingerprint;
  CameraDesc pose;
  RenderOptions options;  // width, height, seed, max_depth, integrator ("igi" or "path"), light_sampler, igi, spp
  float exposure = 0;
  SceneEdits edits;  // the file's lights_off and material_colors (apply_scene_edits)
};

// Written atomically (format candela-view-2).
void save_view_state(const std::string& path, const ViewState& v);

// Reads a view file with the scene JSON's strictness: unknown keys, wrong types, integers that would
// wrap or truncate, settings out of the ranges the command line allows, material colours outside
// [0, 1] and poses the camera cannot use (pose_problem) are refused, each in one UserError line naming
// the file and the key ("v.json: igi.interleave: 4 must be 1, 3 or 5"), never a command-line option.
// With `scene` (the scene as loaded, before edits), also refuses a view of another scene and light or
// material indices the scene does not have.
ViewState load_view_state(const std::string& path, const Scene* scene = nullptr);

// The scene a view file names ("" when it names none), to load before the whole view is checked
// against it. Throws UserError for a file that is not a readable JSON object.
std::string load_view_scene(const std::string& path);

}  // namespace candela
