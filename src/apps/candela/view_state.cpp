#include "apps/candela/view_state.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string_view>
#include <type_traits>
#include <vector>

#include "apps/candela/cli_common.h"
#include "apps/candela/distributed.h"
#include "core/error.h"
#include "core/files.h"
#include "integrators/integrator.h"
#include "lights/lightsamplers.h"
#include "render/igi_settings.h"
#include "scene/daylight.h"
#include "scene/json_fields.h"

namespace candela {

namespace {

constexpr const char* kFormat = "candela-view-2";
constexpr const char* kFormatWithoutScene = "candela-view-1";  // before the scene's fingerprint was recorded

nlohmann::json vec(const Vec3f& v) { return {v.x, v.y, v.z}; }

// The view file's "igi" object: every setting with a key (visit_igi_fields), written as its type is (a
// mode by its name).
nlohmann::json igi_json(const IgiSettings& s) {
  nlohmann::json g = nlohmann::json::object();
  visit_igi_fields(s, [&g](const auto& value, const IgiField& field) {
    if constexpr (NamedEnum<std::decay_t<decltype(value)>>) {
      if (*field.key) g[field.key] = name(value);
    } else {
      if (*field.key) g[field.key] = value;
    }
  });
  return g;
}

// One setting from a view file, read with the strictness of its type.
template <class T>
T igi_value(const JsonFields& f, const nlohmann::json& j, const std::string& where) {
  if constexpr (std::is_same_v<T, bool>) return f.boolean(j, where);
  else if constexpr (std::is_same_v<T, float>) return f.number(j, where);
  else if constexpr (std::is_same_v<T, double>) return f.real(j, where);
  else return f.integer<T>(j, where);
}

// The "igi" object: its keys (those of visit_igi_fields), read in that order, then the ranges and the
// modes' names checked, a setting out of its range named by its key ("igi.interleave: 4 must be 1, 3 or
// 5", "igi.vpl_counts: 'x' must be 'dither' or 'diffusion'").
IgiSettings read_igi_settings(const JsonFields& f, const nlohmann::json& j) {
  IgiSettings s;
  std::vector<std::string_view> keys;
  visit_igi_fields(s, [&keys](const auto&, const IgiField& field) {
    if (*field.key) keys.push_back(field.key);
  });
  const auto& g = f.object(f.required(j, "", "igi"), "igi", keys);
  std::optional<IgiBadName> bad_name;
  size_t index = 0;
  visit_igi_fields(s, [&](auto& value, const IgiField& field) {
    using T = std::decay_t<decltype(value)>;
    const size_t i = index++;
    if (!*field.key) return;
    // The keys a view need not hold came later (older views lack them): their defaults stay
    if (!field.key_required && !g.contains(field.key)) return;
    const nlohmann::json& v = f.required(g, "igi", field.key);
    const std::string where = JsonFields::dot("igi", field.key);
    if constexpr (NamedEnum<T>) read_igi_name(f.string(v, where), value, field, i, bad_name);
    else value = igi_value<T>(f, v, where);
  });
  if (const std::optional<IgiProblem> p = igi_settings_problem(s, bad_name)) f.fail(JsonFields::dot("igi", p->field.key), p->what);
  return s;
}

// One of E's names, else a message listing them.
template <NamedEnum E>
E one_of(const JsonFields& f, const nlohmann::json& j, const std::string& where) {
  const std::string v = f.string(j, where);
  const std::optional<E> named = find_enum<E>(v);
  if (!named) f.fail(where, fmt::format("'{}' is not one of {}", v, fmt::join(enum_names<E>(), ", ")));
  return *named;
}

}  // namespace

void save_view_state(const std::string& path, const ViewState& v) {
  const RenderOptions& o = v.options;
  nlohmann::json j;
  j["format"] = kFormat;
  j["scene"] = v.scene;
  j["scene_fingerprint"] = v.scene_fingerprint;
  j["pose"] = {{"eye", vec(v.pose.eye)}, {"target", vec(v.pose.target)}, {"up", vec(v.pose.up)}, {"vfov", v.pose.vfov_degrees}};
  j["resolution"] = {o.width, o.height};
  j["integrator"] = name(o.integrator);
  j["light_sampler"] = name(o.light_sampler);
  j["spp"] = o.spp;
  j["seed"] = o.seed;
  j["max_depth"] = o.max_depth;
  j["exposure"] = v.exposure;
  j["igi"] = igi_json(o.igi);
  if (v.edits.time_of_day) j["time_of_day"] = clock_text(*v.edits.time_of_day);
  j["lights_off"] = v.edits.lights_off();
  nlohmann::json mats = nlohmann::json::array();
  for (const auto& [m, c] : v.edits.material_colors) mats.push_back({{"material", m}, {"color", vec(c)}});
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
                   "seed", "max_depth", "exposure", "igi", "time_of_day", "lights_off", "material_colors"});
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
  o.integrator = one_of<IntegratorKind>(f, f.required(j, "", "integrator"), "integrator");
  if (j.contains("light_sampler")) o.light_sampler = one_of<LightSamplerKind>(f, j["light_sampler"], "light_sampler");
  o.spp = f.integer<int>(f.required(j, "", "spp"), "spp", 1);
  o.seed = f.integer<uint64_t>(f.required(j, "", "seed"), "seed");
  o.max_depth = f.integer<int>(f.required(j, "", "max_depth"), "max_depth", 0, kMaxDepthSetting);
  if (j.contains("exposure"))
    v.exposure = float(f.number_in(j["exposure"], "exposure", -double(kMaxExposureStops), double(kMaxExposureStops)));

  o.igi = read_igi_settings(f, j);

  // Edits: the time of day (for a sun placed by date), lights off, colours a material can have
  if (j.contains("time_of_day")) {
    const std::string text = f.string(j["time_of_day"], "time_of_day");
    v.edits.time_of_day = parse_clock(text);
    if (!v.edits.time_of_day) f.fail("time_of_day", fmt::format("'{}' is not a time of day HH:MM", text));
    if (scene && !scene->daylight) f.fail("time_of_day", "the scene's sun is not placed by date and time");
  }
  // Indices read as 64-bit, so that one beyond 2^32 is named, not wrapped onto a light that exists
  const auto& off = f.array(f.required(j, "", "lights_off"), "lights_off");
  const size_t lights = scene ? scene->lights.size() : size_t(UINT32_MAX), materials = scene ? scene->materials.size() : size_t(UINT32_MAX);
  for (size_t i = 0; i < off.size(); ++i) {
    const std::string w = JsonFields::at("lights_off", i);
    const uint64_t id = f.integer<uint64_t>(off[i], w);
    if (id >= lights) f.fail(w, fmt::format("light {} does not exist (the scene has {})", id, lights));
    v.edits.lights.emplace_back(uint32_t(id), false);
  }
  const auto& mats = f.array(f.required(j, "", "material_colors"), "material_colors");
  for (size_t i = 0; i < mats.size(); ++i) {
    const std::string w = JsonFields::at("material_colors", i);
    const auto& m = f.object(mats[i], w, {"material", "color"});
    const uint64_t id = f.integer<uint64_t>(f.required(m, w, "material"), JsonFields::dot(w, "material"));
    if (id >= materials)
      f.fail(JsonFields::dot(w, "material"), fmt::format("material {} does not exist (the scene has {})", id, materials));
    v.edits.material_colors.emplace_back(uint32_t(id), f.color(f.required(m, w, "color"), JsonFields::dot(w, "color"), 1.0f));
  }

  return v;
}

}  // namespace candela
