#include "apps/candela/view_state.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string_view>

#include "apps/candela/cli_common.h"
#include "apps/candela/distributed.h"
#include "core/error.h"
#include "core/files.h"
#include "integrators/integrator.h"
#include "lights/lightsamplers.h"
#include "render/frame_renderer.h"
#include "scene/json_fields.h"

namespace candela {

namespace {

constexpr const char* kFormat = "candela-view-2";
constexpr const char* kFormatWithoutScene = "candela-view-1";  // before the scene's fingerprint was recorded

nlohmann::json vec(const Vec3f& v) { return {v.x, v.y, v.z}; }

// The view file's igi keys and the options they mirror. validate_igi_settings (the one range check
// of the IGI settings, shared with the command line) names the option; a view file's message must
// name its key instead.
constexpr std::pair<std::string_view, std::string_view> kIgiKeys[] = {
    {"vpl_paths", "--vpl-paths"},         {"vpl_pdf", "--vpl-pdf"},
    {"interleave", "--interleave"},       {"clamp_distance", "--vpl-clamp"},
    {"estimate_fraction", "--estimate-fraction"}, {"estimate_paths", "--estimate-paths"},
    {"alpha", "--alpha"},                 {"estimate_floor", "--estimate-floor"},
    {"vpl_temper", "--vpl-temper"},       {"vpl_threshold", "--vpl-threshold"},
    {"vpl_floor", "--vpl-floor"},         {"vpl_counts", "--vpl-counts"},
    {"vpl_whole", "--vpl-whole"},         {"vpl_hold", "--vpl-hold"},
    {"reuse_frames", "--reuse-frames"},
    {"warmup", "--igi-warmup"},           {"clusters", "--vpl-clusters"}};

void check_igi_settings(const JsonFields& f, const IgiSettings& s) {
  try {
    validate_igi_settings(s);
  } catch (const UserError& e) {
    const std::string_view m = e.what();
    const size_t colon = m.find(": ");
    for (const auto& [key, option] : kIgiKeys)
      if (colon != std::string_view::npos && m.substr(0, colon) == option)
        f.fail(JsonFields::dot("igi", key), std::string(m.substr(colon + 2)));
    f.fail("igi", std::string(m));
  }
}

// One of `names`, else a message listing them.
std::string one_of(const JsonFields& f, const nlohmann::json& j, const std::string& where, const std::vector<std::string>& names) {
  const std::string v = f.string(j, where);
  if (std::find(names.begin(), names.end(), v) == names.end())
    f.fail(where, fmt::format("'{}' is not one of {}", v, fmt::join(names, ", ")));
  return v;
}

}  // namespace

void save_view_state(const std::string& path, const ViewState& v) {
  const RenderOptions& o = v.options;
  const IgiSettings& g = o.igi;
  nlohmann::json j;
  j["format"] = kFormat;
  j["scene"] = v.scene;
  j["scene_fingerprint"] = v.scene_fingerprint;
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
              {"estimate_paths", g.estimate_paths}, {"estimate_cache", g.estimate_cache},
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

namespace {

nlohmann::json read_view_json(const JsonFields& f) {
  const std::string text = read_regular_file(f.file(), "the view");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    f.fail("", fmt::format("malformed JSON: {}", e.what()));
  }
  if (!j.is_object()) f.fail("", "expected a JSON object, found " + JsonFields::describe(j));
  return j;
}

}  // namespace

std::string load_view_scene(const std::string& path) {
  const JsonFields f(path);
  const nlohmann::json j = read_view_json(f);
  return j.contains("scene") ? f.string(j["scene"], "scene") : "";
}

ViewState load_view_state(const std::string& path, const Scene* scene) {
  const JsonFields f(path);
  const nlohmann::json j = read_view_json(f);
  f.object(j, "", {"format", "scene", "scene_fingerprint", "pose", "resolution", "integrator", "light_sampler", "spp",
                   "seed", "max_depth", "exposure", "igi", "lights_off", "material_colors"});
  ViewState v;
  const std::string format = j.contains("format") && j["format"].is_string() ? j["format"].get<std::string>() : "";
  if (format != kFormat && format != kFormatWithoutScene)
    f.fail("format", fmt::format("not a Candela view (expected '{}')", kFormat));
  if (j.contains("scene")) v.scene = f.string(j["scene"], "scene");
  if (format == kFormat) v.scene_fingerprint = f.string(f.required(j, "", "scene_fingerprint"), "scene_fingerprint");
  // The scene the view was made on: its contents, not just its path
  if (scene && !v.scene_fingerprint.empty() && v.scene_fingerprint != scene_fingerprint(*scene))
    f.fail("scene_fingerprint", fmt::format("the view was made on another scene (recorded as '{}'), not on {} as it "
                                            "loads now", v.scene, scene->source));

  // The pose, checked as every pose is (pose_problem)
  const auto& p = f.object(f.required(j, "", "pose"), "pose", {"eye", "target", "up", "vfov"});
  v.pose.name = "view";
  v.pose.eye = f.vec3(f.required(p, "pose", "eye"), "pose.eye");
  v.pose.target = f.vec3(f.required(p, "pose", "target"), "pose.target");
  v.pose.up = f.vec3(f.required(p, "pose", "up"), "pose.up");
  v.pose.vfov_degrees = f.number(f.required(p, "pose", "vfov"), "pose.vfov");
  if (const std::string problem = pose_problem(v.pose); !problem.empty()) f.fail("pose", problem);

  // Render settings, in the ranges the command line allows
  RenderOptions& o = v.options;
  const auto& res = f.array(f.required(j, "", "resolution"), "resolution");
  if (res.size() != 2) f.fail("resolution", "expected [width, height], found " + JsonFields::describe(res));
  o.width = f.integer<int>(res[0], "resolution[0]", 1, kMaxImageSide);
  o.height = f.integer<int>(res[1], "resolution[1]", 1, kMaxImageSide);
  o.integrator = one_of(f, f.required(j, "", "integrator"), "integrator", integrator_names());
  if (j.contains("light_sampler")) o.light_sampler = one_of(f, j["light_sampler"], "light_sampler", light_sampler_names());
  o.spp = f.integer<int>(f.required(j, "", "spp"), "spp", 1);
  o.seed = f.integer<uint64_t>(f.required(j, "", "seed"), "seed");
  o.max_depth = f.integer<int>(f.required(j, "", "max_depth"), "max_depth", 0, kMaxDepthSetting);
  if (j.contains("exposure"))
    v.exposure = float(f.number_in(j["exposure"], "exposure", -double(kMaxExposureStops), double(kMaxExposureStops)));

  const auto& g = f.object(f.required(j, "", "igi"), "igi",
                           {"vpl_paths", "vpl_pdf", "interleave", "filter", "clamp_distance", "estimate_fraction",
                            "estimate_paths", "estimate_cache", "alpha", "estimate_floor", "vpl_temper", "vpl_threshold",
                            "vpl_floor", "vpl_counts", "vpl_whole", "vpl_hold", "fast_attack", "still_average", "reuse",
                            "reuse_frames", "clusters", "warmup"});
  auto key = [&](const char* k) -> const nlohmann::json& { return f.required(g, "igi", k); };
  auto where = [](const char* k) { return JsonFields::dot("igi", k); };
  IgiSettings& s = o.igi;
  s.vpl_paths = f.integer<uint32_t>(key("vpl_paths"), where("vpl_paths"));
  s.vpl_pdf = f.string(key("vpl_pdf"), where("vpl_pdf"));
  s.interleave = f.integer<int>(key("interleave"), where("interleave"));
  s.filter = f.boolean(key("filter"), where("filter"));
  s.clamp_distance = f.number(key("clamp_distance"), where("clamp_distance"));
  s.estimate_fraction = f.real(key("estimate_fraction"), where("estimate_fraction"));
  if (g.contains("estimate_paths")) s.estimate_paths = f.integer<uint32_t>(g["estimate_paths"], where("estimate_paths"));
  if (g.contains("estimate_cache")) s.estimate_cache = f.boolean(g["estimate_cache"], where("estimate_cache"));
  s.alpha = f.real(key("alpha"), where("alpha"));
  s.estimate_floor = f.real(key("estimate_floor"), where("estimate_floor"));
  s.vpl_temper = f.real(key("vpl_temper"), where("vpl_temper"));
  s.vpl_threshold = f.real(key("vpl_threshold"), where("vpl_threshold"));
  s.vpl_floor = f.real(key("vpl_floor"), where("vpl_floor"));
  s.vpl_counts = f.string(key("vpl_counts"), where("vpl_counts"));
  // Added with the frame loop's whole paths, held shares and temporal reuse (older views lack them)
  if (g.contains("vpl_whole")) s.vpl_whole = f.real(g["vpl_whole"], where("vpl_whole"));
  if (g.contains("vpl_hold")) s.vpl_hold = f.real(g["vpl_hold"], where("vpl_hold"));
  if (g.contains("fast_attack")) s.fast_attack = f.boolean(g["fast_attack"], where("fast_attack"));
  if (g.contains("still_average")) s.still_average = f.boolean(g["still_average"], where("still_average"));
  if (g.contains("reuse")) s.reuse = f.boolean(g["reuse"], where("reuse"));
  if (g.contains("reuse_frames")) s.reuse_frames = f.integer<int>(g["reuse_frames"], where("reuse_frames"));
  s.clusters = f.integer<uint32_t>(key("clusters"), where("clusters"));
  s.warmup = f.integer<int>(key("warmup"), where("warmup"));
  check_igi_settings(f, s);

  // Edits, with colours a material can have
  // Indices read as 64-bit, so that one beyond 2^32 is named, not wrapped onto a light that exists
  const auto& off = f.array(f.required(j, "", "lights_off"), "lights_off");
  const size_t lights = scene ? scene->lights.size() : size_t(UINT32_MAX), materials = scene ? scene->materials.size() : size_t(UINT32_MAX);
  for (size_t i = 0; i < off.size(); ++i) {
    const std::string w = JsonFields::at("lights_off", i);
    const uint64_t id = f.integer<uint64_t>(off[i], w);
    if (id >= lights) f.fail(w, fmt::format("light {} does not exist (the scene has {})", id, lights));
    v.lights_off.push_back(uint32_t(id));
  }
  const auto& mats = f.array(f.required(j, "", "material_colors"), "material_colors");
  for (size_t i = 0; i < mats.size(); ++i) {
    const std::string w = JsonFields::at("material_colors", i);
    const auto& m = f.object(mats[i], w, {"material", "color"});
    const uint64_t id = f.integer<uint64_t>(f.required(m, w, "material"), JsonFields::dot(w, "material"));
    if (id >= materials)
      f.fail(JsonFields::dot(w, "material"), fmt::format("material {} does not exist (the scene has {})", id, materials));
    v.material_colors.emplace_back(uint32_t(id), f.color(f.required(m, w, "color"), JsonFields::dot(w, "color"), 1.0f));
  }

  return v;
}

}  // namespace candela
