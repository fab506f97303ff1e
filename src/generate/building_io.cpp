// write_building: the .glb (through save_gltf) and Candela's JSON scene file that includes it.
#include <cmath>
#include <cstdint>

#include <nlohmann/json.hpp>

#include "core/files.h"
#include "generate/building.h"
#include "scene/export.h"

namespace candela {

namespace {
// Coordinates to 0.1 mm, so that the file reads well (a float widened to double prints 17 digits).
double tidy(float v) { return std::round(double(v) * 1e4) / 1e4; }

// A whole number as an integer (-7, not -7.0), anything else as it is.
nlohmann::ordered_json number(double v) {
  if (v == std::round(v) && std::abs(v) < 1e15) return nlohmann::ordered_json(int64_t(v));
  return nlohmann::ordered_json(v);
}

// The "sun", "environment" and "portals" keys of a building with daylight (docs/BUILDINGS.md).
void add_daylight(const Building& building, nlohmann::ordered_json& root) {
  using nlohmann::ordered_json;
  const DaylightParams& d = building.params.daylight;
  root["sun"] = {{"latitude", number(d.latitude)}, {"longitude", number(d.longitude)}, {"date", d.date},
                 {"time", d.time}, {"utc_offset", number(d.utc_offset)}, {"angle", number(d.sun_angle)}};
  root["environment"] = {{"type", "sky"}, {"turbidity", number(d.turbidity)}};
  ordered_json portals = ordered_json::array();
  for (const BuildingPortal& p : building.portals) {
    ordered_json corners = ordered_json::array();
    for (const Vec3f& c : p.corners) corners.push_back({tidy(c.x), tidy(c.y), tidy(c.z)});
    portals.push_back({{"corners", std::move(corners)}});
  }
  root["portals"] = std::move(portals);
}
}  // namespace

std::filesystem::path write_building(const Building& building, const std::filesystem::path& json_path) {
  std::filesystem::path glb = json_path;
  glb.replace_extension(".glb");
  save_gltf(building.scene, glb);

  using nlohmann::ordered_json;
  ordered_json root;
  // Each ceiling panel is its own light: the .glb holds a lit room's panels as one primitive.
  root["include"] = ordered_json::array({{{"file", glb.filename().string()}, {"emitters", "per-surface"}}});
  ordered_json paths = ordered_json::array();
  for (const CameraPath& p : building.scene.camera_paths) {
    ordered_json keys = ordered_json::array();
    for (const CameraKey& k : p.keys)
      keys.push_back({{"time", tidy(k.time)},
                      {"eye", {tidy(k.eye.x), tidy(k.eye.y), tidy(k.eye.z)}},
                      {"target", {tidy(k.target.x), tidy(k.target.y), tidy(k.target.z)}}});
    paths.push_back({{"name", p.name}, {"fps", tidy(p.fps)}, {"fov", tidy(p.vfov_degrees)}, {"keys", std::move(keys)}});
  }
  root["camera_paths"] = std::move(paths);
  root["render"] = {{"width", 640}, {"height", 480}, {"max_depth", 5}};
  if (building.params.daylight.enabled) add_daylight(building, root);
  write_file_atomic(json_path, root.dump(1) + "\n");
  return glb;
}

}  // namespace candela
