// write_building: the .glb (through save_gltf) and Candela's JSON scene file that includes it.
#include <cmath>

#include <nlohmann/json.hpp>

#include "core/files.h"
#include "generate/building.h"
#include "scene/export.h"

namespace candela {

namespace {
// Coordinates to 0.1 mm, so that the file reads well (a float widened to double prints 17 digits).
double tidy(float v) { return std::round(double(v) * 1e4) / 1e4; }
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
  write_file_atomic(json_path, root.dump(1) + "\n");
  return glb;
}

}  // namespace candela
