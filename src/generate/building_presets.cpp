// Building presets (building.h): the named parameter sets of `candela generate building --preset`.
#include <fmt/format.h>

#include "core/error.h"
#include "generate/building.h"

namespace candela {

std::vector<std::string> building_presets() { return {"small", "erw10", "ellipse", "conference", "soda"}; }

BuildingParams building_preset(const std::string& name) {
  BuildingParams p;
  p.preset = name;
  if (name == "small") {
    // Two storeys of six rooms: the tests' building and the README's default scene.
    p.storeys = 2;
    p.wings = 1;
    p.rooms_per_side = 3;
    p.bookcases_max = 1;
    p.lights_off_share = 0.15f;
  } else if (name == "erw10") {
    // Ten heavily furnished rooms on one corridor, about 100 lights.
    p.storeys = 1;
    p.rooms_per_side = 5;
    p.desks_min = 4, p.desks_max = 4;
    p.bookcases_min = 3, p.bookcases_max = 5;
    p.pencils_per_desk = 6;
    p.panel_spacing = 2.0f;
    p.lamp_share = 0.8f;
    p.lights_off_share = 0.0f;
    p.corridor_light_spacing = 4.5f;
  } else if (name == "ellipse") {
    // Few triangles, many small lights: 24 sparsely furnished rooms under dense downlight grids.
    p.storeys = 1;
    p.wings = 2;
    p.rooms_per_side = 6;
    p.desks_min = 1, p.desks_max = 2;
    p.bookcases_min = 0, p.bookcases_max = 0;
    p.pencils_per_desk = 0;
    p.panel_spacing = 0.72f;
    p.panel_housings = false;
    p.lamp_share = 0.0f;
    p.lights_off_share = 0.0f;
  } else if (name == "conference") {
    // One large open hall: the unoccluded control.
    p.storeys = 1;
    p.hall = true;
    p.lights_off_share = 0.0f;
  } else if (name == "soda") {
    // Seven storeys of six wings: at least the paper's 2.5M triangles and 23,256 lights.
    p.storeys = 7;
    p.wings = 6;
    p.rooms_per_side = 14;
    p.bookcases_min = 0, p.bookcases_max = 2;
    p.panel_spacing = 1.1f;
    p.lights_off_share = 0.08f;
  } else {
    throw_user_error("unknown building preset '{}' (presets: {})", name, fmt::join(building_presets(), ", "));
  }
  return p;
}

}  // namespace candela
