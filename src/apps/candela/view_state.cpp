#include "apps/candela/view_state.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/files.h"

namespace candela {

namespace {

nlohmann::json vec(const Vec3f& v) { return {v.x, v.y, v.z}; }

Vec3f read_vec(const nlohmann::json& j, const std::string& path, const char* field) {
  if (!j.is_array() || j.size() != 3) throw_user_error("{}: '{}' must be an array of 3 numbers", path, field);
  Vec3f v(j[0].get<float>(), j[1].get<float>(), j[2].get<float>());
  if (!is_finite(v)) throw_user_error("{}: '{}' is not finite", path, field);
  return v;
}

}  // namespace

void save_view_state(const std::string& path, const ViewState& v) {
  const RenderOptions& o = v.options;
  const IgiSettings& g = o.igi;
  nlohmann::json j;
  j["format"] = "candela-view-1";
  j["scene"] = v.scene;
  j["pose"] = {{"eye", vec(v.pose.eye)}, {"target", vec(v.pose.target)}, {"up", vec(v.pose.up)}, {"vfov", v.pose.vfov_degrees}};
  j["resolution"] = {o.width, o.height};
  j["integrator"] = o.integrator;
  j["light_sampler"] = o.light_sampler;
  j["spp"] = o.spp;
  j["seed"] = o.seed;
  j["max_depth"] = o.max_depth;
  j["exposure"] = v.exposure;
  j["igi"] = {{"vpl_paths", g.vpl_paths},       {"vpl_pdf", g.vpl_pdf},
              {"interleave", g.interleave},     {"filter", g.filter},
              {"clamp_distance", g.clamp_distance}, {"estimate_fraction", g.estimate_fraction},
              {"estimate_paths", g.estimate_paths},
              {"alpha", g.alpha},               {"estimate_floor", g.estimate_floor},
              {"vpl_temper", g.vpl_temper},     {"vpl_threshold", g.vpl_threshold},
              {"vpl_floor", g.vpl_floor},       {"vpl_counts", g.vpl_counts},
              {"vpl_whole", g.vpl_whole},       {"vpl_hold", g.vpl_hold},
              {"fast_attack", g.fast_attack},
              {"still_average", g.still_average}, {"reuse", g.reuse},
              {"reuse_frames", g.reuse_frames},
              {"clusters", g.clusters},         {"warmup", g.warmup}};
  j["lights_off"] = v.lights_off;
  nlohmann::json mats = nlohmann::json::array();
  for (const auto& [m, c] : v.material_colors) mats.push_back({{"material", m}, {"color", vec(c)}});
  j["material_colors"] = mats;
  write_file_atomic(path, j.dump(1) + "\n");
}

ViewState load_view_state(const std::string& path, const Scene* scene) {
  if (!std::filesystem::is_regular_file(path)) throw_user_error("{}: cannot read the view (no such file)", path);
  std::ifstream in(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw_user_error("{}: malformed JSON: {}", path, e.what());
  }
  ViewState v;
  try {
    if (j.value("format", "") != "candela-view-1") throw_user_error("{}: not a Candela view (format 'candela-view-1')", path);
    v.scene = j.value("scene", "");
    const auto& p = j.at("pose");
    v.pose.name = "view";
    v.pose.eye = read_vec(p.at("eye"), path, "pose.eye");
    v.pose.target = read_vec(p.at("target"), path, "pose.target");
    v.pose.up = read_vec(p.at("up"), path, "pose.up");
    v.pose.vfov_degrees = p.at("vfov").get<float>();
    if (!(v.pose.vfov_degrees > 0 && v.pose.vfov_degrees < 180)) throw_user_error("{}: pose.vfov must be in (0, 180)", path);
    RenderOptions& o = v.options;
    o.width = j.at("resolution").at(0).get<int>();
    o.height = j.at("resolution").at(1).get<int>();
    o.integrator = j.at("integrator").get<std::string>();
    o.light_sampler = j.value("light_sampler", o.light_sampler);
    o.spp = j.at("spp").get<int>();
    o.seed = j.at("seed").get<uint64_t>();
    o.max_depth = j.at("max_depth").get<int>();
    v.exposure = j.value("exposure", 0.0f);
    const auto& g = j.at("igi");
    IgiSettings& s = o.igi;
    s.vpl_paths = g.at("vpl_paths").get<uint32_t>();
    s.vpl_pdf = g.at("vpl_pdf").get<std::string>();
    s.interleave = g.at("interleave").get<int>();
    s.filter = g.at("filter").get<bool>();
    s.clamp_distance = g.at("clamp_distance").get<float>();
    s.estimate_fraction = g.at("estimate_fraction").get<double>();
    s.estimate_paths = g.value("estimate_paths", s.estimate_paths);
    s.alpha = g.at("alpha").get<double>();
    s.estimate_floor = g.at("estimate_floor").get<double>();
    s.vpl_temper = g.at("vpl_temper").get<double>();
    s.vpl_threshold = g.at("vpl_threshold").get<double>();
    s.vpl_floor = g.at("vpl_floor").get<double>();
    s.vpl_counts = g.at("vpl_counts").get<std::string>();
    s.vpl_whole = g.value("vpl_whole", s.vpl_whole);
    s.vpl_hold = g.value("vpl_hold", s.vpl_hold);
    s.fast_attack = g.value("fast_attack", s.fast_attack);
    s.still_average = g.value("still_average", s.still_average);
    s.reuse = g.value("reuse", s.reuse);
    s.reuse_frames = g.value("reuse_frames", s.reuse_frames);
    s.clusters = g.at("clusters").get<uint32_t>();
    s.warmup = g.at("warmup").get<int>();
    for (const auto& l : j.at("lights_off")) {
      const uint32_t id = l.get<uint32_t>();
      if (scene && id >= scene->lights.size())
        throw_user_error("{}: lights_off: light {} does not exist (the scene has {})", path, id, scene->lights.size());
      v.lights_off.push_back(id);
    }
    for (const auto& m : j.at("material_colors")) {
      const uint32_t id = m.at("material").get<uint32_t>();
      if (scene && id >= scene->materials.size()) throw_user_error("{}: material_colors: material {} does not exist", path, id);
      v.material_colors.emplace_back(id, read_vec(m.at("color"), path, "material_colors.color"));
    }
  } catch (const nlohmann::json::exception& e) {
    throw_user_error("{}: malformed view: {}", path, e.what());
  }
  return v;
}

}  // namespace candela
