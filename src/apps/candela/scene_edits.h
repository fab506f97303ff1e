// Edits of a scene as loaded: the time of day (a sun placed by date), lights switched on or off and
// materials' base colours, as a view file
// records them (the viewer's edits at a screenshot) and as `walk --edits` times them. One value, applied
// by one function to the interactive frame loop or to the scene itself.
#pragma once

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "core/math.h"

namespace candela {

class FrameRenderer;
struct Scene;

struct SceneEdits {
  std::optional<double> time_of_day;                        // clock hours for the sun and sky (set_time_of_day)
  std::vector<std::pair<uint32_t, bool>> lights;            // (light, on), in the order given
  std::vector<std::pair<uint32_t, Vec3f>> material_colors;  // (material, base colour), in the order given
  // The lights the edits leave off (each one's last switch is off), in the order they were first switched.
  std::vector<uint32_t> lights_off() const;
};

// Through the frame loop (IGI), which keeps every light's emission as loaded to switch it on again:
// the time of day, the light switches, then the colours, each in order. Indices must exist (checked by the readers).
void apply_scene_edits(const SceneEdits& edits, FrameRenderer& fr);
// On the scene as loaded, for the renderers that take the scene as it is (path tracing, BDPT): the time
// of day, the lights left off get no emission (switched_off), then the colours in order. Throws
// UserError when a time is given for a scene whose sun is not placed by date.
void apply_scene_edits(const SceneEdits& edits, Scene& scene);

}  // namespace candela
