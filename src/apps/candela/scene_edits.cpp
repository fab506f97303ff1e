#include "apps/candela/scene_edits.h"

#include <unordered_map>

#include "render/frame_renderer.h"
#include "core/error.h"
#include "scene/daylight.h"
#include "scene/scene.h"

namespace candela {

std::vector<uint32_t> SceneEdits::lights_off() const {
  std::unordered_map<uint32_t, bool> last_on;
  for (const auto& [l, on] : lights) last_on[l] = on;
  std::vector<uint32_t> off;
  for (const auto& [l, on] : lights) {
    auto it = last_on.find(l);
    if (it == last_on.end() || it->second) continue;
    off.push_back(l);
    last_on.erase(it);  // once, at its first switch
  }
  return off;
}

void apply_scene_edits(const SceneEdits& edits, FrameRenderer& fr) {
  if (edits.time_of_day) fr.set_time_of_day(*edits.time_of_day);
  for (const auto& [l, on] : edits.lights) fr.set_light_enabled(l, on);
  for (const auto& [m, c] : edits.material_colors) fr.set_material_color(m, c);
}

void apply_scene_edits(const SceneEdits& edits, Scene& scene) {
  if (edits.time_of_day)
    if (const std::string problem = set_time_of_day(scene, *edits.time_of_day); !problem.empty())
      throw_user_error("{}: {}", scene.source, problem);
  for (uint32_t l : edits.lights_off()) scene.lights[l] = switched_off(scene.lights[l]);
  for (const auto& [m, c] : edits.material_colors) scene.materials[m].base_color = c;
}

}  // namespace candela
