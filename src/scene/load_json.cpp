// Candela's JSON scene description (docs/SCENE_FORMAT.md): cameras, included OBJ/glTF files with a
// transform each, point/spot/quad lights, the sun, the environment and window portals, render settings, checked strictly (unknown keys and wrong
// types are errors that name the JSON path, e.g. "scene.json: cameras[0].eye: expected 3 numbers").
#include <cmath>
#include <algorithm>
#include <cstdio>
#include <optional>
#include <initializer_list>
#include <limits>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "film/image.h"
#include "scene/import.h"
#include "scene/json_fields.h"
#include "scene/loaders.h"
#include "scene/daylight.h"
#include "scene/sky.h"

namespace candela {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kDegrees = 3.14159265358979323846 / 180.0;

// Typed access to the JSON tree; every failure names the file and the JSON path.
class JsonScene {
 public:
  JsonScene(const fs::path& path, Scene& scene) : path_(path), file_(path.string()), scene_(scene) {}

  void load() {
    // Parse
    const std::string text = importers::read_text_file(path_);
    json root;
    try {
      root = json::parse(text, nullptr, /*allow_exceptions=*/true, /*ignore_comments=*/true);
    } catch (const json::exception& e) {
      throw_user_error("{}: {}", file_, importers::one_line(e.what()));
    }
    if (!root.is_object()) throw_user_error("{}: the top level must be a JSON object", file_);
    for (const auto& [key, value] : root.items())
      if (key != "cameras" && key != "camera_paths" && key != "include" && key != "lights" && key != "render" &&
          key != "sun" && key != "environment" && key != "portals")
        throw_user_error("{}: unknown top-level key '{}' (expected cameras, camera_paths, include, lights, render, "
                         "sun, environment, portals)",
                         file_, key);

    // Everything that lives in this file is checked before any included file is read.
    if (root.contains("render")) read_render(root["render"], "render");
    if (root.contains("cameras")) read_cameras(array(root["cameras"], "cameras"), "cameras");
    if (root.contains("camera_paths")) read_camera_paths(array(root["camera_paths"], "camera_paths"), "camera_paths");
    std::vector<Light> lights;
    std::vector<Quad> quads;
    if (root.contains("lights")) read_lights(array(root["lights"], "lights"), "lights", lights, quads);
    // Daylight: the sun first (the sky follows its position), then the environment and the portals
    std::optional<DistantLight> sun;
    float turbidity = 3.0f;
    if (root.contains("environment") && root["environment"].is_object() && root["environment"].contains("turbidity"))
      turbidity = number(root["environment"]["turbidity"], "environment.turbidity");
    if (root.contains("sun")) sun = read_sun(root["sun"], "sun", turbidity);
    if (root.contains("environment")) read_environment(root["environment"], "environment", sun);
    if (sun) lights.emplace_back(*sun);
    if (root.contains("portals")) read_portals(array(root["portals"], "portals"), "portals");
    std::vector<Include> includes;
    if (root.contains("include")) includes = read_includes(array(root["include"], "include"), "include");

    // Included files, in order
    for (size_t i = 0; i < includes.size(); ++i) {
      const Include& inc = includes[i];
      const size_t first_mesh = scene_.meshes.size();
      try {
        if (inc.gltf) importers::append_gltf(scene_, inc.path, inc.to_world);
        else importers::append_obj(scene_, inc.path, inc.to_world);
      } catch (const UserError& e) {
        throw_user_error("{}: include[{}]: {}", file_, i, e.what());
      }
      if (inc.per_surface)
        for (size_t m = first_mesh; m < scene_.meshes.size(); ++m) scene_.meshes[m].one_light = false;
    }

    // Lights of this file
    for (const Light& l : lights) scene_.lights.push_back(l);
    if (daylight_) {  // the sun is the last of this file's lights
      daylight_->sun = uint32_t(scene_.lights.size() - 1);
      scene_.daylight = daylight_;
    }
    for (size_t i = 0; i < quads.size(); ++i) add_quad(quads[i], i);
  }

 private:
  struct Include {
    fs::path path;
    bool gltf = false;
    bool per_surface = false;  // "emitters": "per-surface": one light per connected emissive surface
    Transform to_world;
  };
  struct Quad {
    Vec3f corner, edge1, edge2, radiance;
  };

  fs::path path_;
  std::string file_;
  Scene& scene_;

  JsonFields f_{file_};
  std::optional<Daylight> daylight_;  // a sun placed by date and time

  // ---- Typed values (scene/json_fields.h) ----
  [[noreturn]] void fail(const std::string& where, const std::string& what) const { f_.fail(where, what); }
  static std::string describe(const json& j) { return JsonFields::describe(j); }
  const json& object(const json& j, const std::string& where, std::initializer_list<std::string_view> keys) const {
    return f_.object(j, where, keys);
  }
  const json& array(const json& j, const std::string& where) const { return f_.array(j, where); }
  float number(const json& j, const std::string& where) const { return f_.number(j, where); }
  Vec3f vec3(const json& j, const std::string& where) const { return f_.vec3(j, where); }
  Vec3f color(const json& j, const std::string& where) const { return f_.color(j, where); }
  std::string string(const json& j, const std::string& where) const { return f_.string(j, where); }
  int integer(const json& j, const std::string& where, int lo, int hi) const { return f_.integer<int>(j, where, lo, hi); }
  static std::string at(const std::string& where, size_t i) { return JsonFields::at(where, i); }
  static std::string dot(const std::string& where, const char* key) { return JsonFields::dot(where, key); }

  // ---- Sections ----
  void read_render(const json& j, const std::string& where) {
    object(j, where, {"width", "height", "spp", "max_depth", "integrator", "light_sampler"});
    RenderSettings& s = scene_.settings;
    if (j.contains("width")) s.width = integer(j["width"], dot(where, "width"), 1, kMaxImageSide);
    if (j.contains("height")) s.height = integer(j["height"], dot(where, "height"), 1, kMaxImageSide);
    if (j.contains("spp")) s.spp = integer(j["spp"], dot(where, "spp"), 1, std::numeric_limits<int>::max());
    if (j.contains("max_depth")) s.max_depth = integer(j["max_depth"], dot(where, "max_depth"), 0, kMaxDepthSetting);
    if (j.contains("integrator")) s.integrator = string(j["integrator"], dot(where, "integrator"));
    if (j.contains("light_sampler")) s.light_sampler = string(j["light_sampler"], dot(where, "light_sampler"));
  }

  void read_cameras(const json& list, const std::string& where) {
    std::set<std::string> names;
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string w = at(where, i);
      const json& j = object(list[i], w, {"name", "eye", "target", "up", "fov"});
      CameraDesc c;
      c.name = j.contains("name") ? string(j["name"], dot(w, "name")) : fmt::format("camera{}", i);
      if (!names.insert(c.name).second) fail(dot(w, "name"), fmt::format("a camera named '{}' exists already", c.name));
      if (!j.contains("eye")) fail(w, "missing \"eye\"");
      if (!j.contains("target")) fail(w, "missing \"target\"");
      c.eye = vec3(j["eye"], dot(w, "eye"));
      c.target = vec3(j["target"], dot(w, "target"));
      if (j.contains("up")) c.up = vec3(j["up"], dot(w, "up"));
      if (j.contains("fov")) c.vfov_degrees = number(j["fov"], dot(w, "fov"));
      if (!(c.vfov_degrees > 0 && c.vfov_degrees < 180)) fail(dot(w, "fov"), "must be in (0, 180) degrees");
      if (const std::string problem = pose_problem(c); !problem.empty()) fail(w, problem);
      scene_.cameras.push_back(c);
    }
  }

  void read_camera_paths(const json& list, const std::string& where) {
    std::set<std::string> names;
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string w = at(where, i);
      const json& j = object(list[i], w, {"name", "fps", "fov", "up", "keys"});
      CameraPath p;
      if (!j.contains("name")) fail(w, "missing \"name\"");
      p.name = string(j["name"], dot(w, "name"));
      if (!names.insert(p.name).second) fail(dot(w, "name"), fmt::format("a camera path named '{}' exists already", p.name));
      if (j.contains("fps")) p.fps = number(j["fps"], dot(w, "fps"));
      if (!(p.fps > 0 && p.fps <= 1000)) fail(dot(w, "fps"), "must be in (0, 1000]");
      if (j.contains("fov")) p.vfov_degrees = number(j["fov"], dot(w, "fov"));
      if (!(p.vfov_degrees > 0 && p.vfov_degrees < 180)) fail(dot(w, "fov"), "must be in (0, 180) degrees");
      if (j.contains("up")) p.up = vec3(j["up"], dot(w, "up"));
      if (length_squared(p.up) == 0) fail(dot(w, "up"), "must not be zero");
      if (!j.contains("keys")) fail(w, "missing \"keys\"");
      const json& keys = array(j["keys"], dot(w, "keys"));
      if (keys.empty()) fail(dot(w, "keys"), "needs at least one key");
      for (size_t k = 0; k < keys.size(); ++k) {
        const std::string wk = at(dot(w, "keys"), k);
        const json& jk = object(keys[k], wk, {"time", "eye", "target"});
        if (!jk.contains("time") || !jk.contains("eye") || !jk.contains("target")) fail(wk, "needs \"time\", \"eye\" and \"target\"");
        CameraKey key{number(jk["time"], dot(wk, "time")), vec3(jk["eye"], dot(wk, "eye")), vec3(jk["target"], dot(wk, "target"))};
        if (!p.keys.empty() && !(key.time > p.keys.back().time)) fail(dot(wk, "time"), "times must increase strictly");
        if (const std::string problem = pose_problem(CameraDesc{p.name, key.eye, key.target, p.up, p.vfov_degrees});
            !problem.empty())
          fail(wk, problem);
        p.keys.push_back(key);
      }
      scene_.camera_paths.push_back(std::move(p));
    }
  }

  void read_lights(const json& list, const std::string& where, std::vector<Light>& lights, std::vector<Quad>& quads) const {
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string w = at(where, i);
      if (!list[i].is_object()) fail(w, "expected an object, found " + describe(list[i]));
      if (!list[i].contains("type")) fail(w, "missing \"type\" (point, spot or quad)");
      const std::string type = string(list[i]["type"], dot(w, "type"));
      auto require = [&](const json& j, const char* key) -> const json& {
        if (!j.contains(key)) fail(w, fmt::format("missing \"{}\"", key));
        return j[key];
      };
      if (type == "point") {
        const json& j = object(list[i], w, {"type", "position", "intensity"});
        lights.emplace_back(PointLight{vec3(require(j, "position"), dot(w, "position")),
                                       color(require(j, "intensity"), dot(w, "intensity"))});
      } else if (type == "spot") {
        const json& j = object(list[i], w, {"type", "position", "direction", "target", "intensity", "cone_degrees", "inner_degrees"});
        SpotLight s;
        s.position = vec3(require(j, "position"), dot(w, "position"));
        if (j.contains("direction") == j.contains("target")) fail(w, "give exactly one of \"direction\" and \"target\"");
        Vec3f d = j.contains("direction") ? vec3(j["direction"], dot(w, "direction"))
                                          : vec3(j["target"], dot(w, "target")) - s.position;
        if (length_squared(d) == 0) fail(w, "the spot direction is zero");
        s.direction = normalize(d);
        s.intensity = color(require(j, "intensity"), dot(w, "intensity"));
        float outer = number(require(j, "cone_degrees"), dot(w, "cone_degrees"));
        if (!(outer > 0 && outer <= 90)) fail(dot(w, "cone_degrees"), "must be in (0, 90] degrees");
        float inner = j.contains("inner_degrees") ? number(j["inner_degrees"], dot(w, "inner_degrees")) : 0.0f;
        if (!(inner >= 0 && inner <= outer)) fail(dot(w, "inner_degrees"), "must be in [0, cone_degrees]");
        s.cos_outer = float(std::cos(double(outer) * kDegrees));
        s.cos_inner = float(std::cos(double(inner) * kDegrees));
        lights.emplace_back(s);
      } else if (type == "quad") {
        const json& j = object(list[i], w, {"type", "corner", "edge1", "edge2", "radiance"});
        Quad q;
        q.corner = vec3(require(j, "corner"), dot(w, "corner"));
        q.edge1 = vec3(require(j, "edge1"), dot(w, "edge1"));
        q.edge2 = vec3(require(j, "edge2"), dot(w, "edge2"));
        q.radiance = color(require(j, "radiance"), dot(w, "radiance"));
        if (length_squared(cross(q.edge1, q.edge2)) == 0) fail(w, "edge1 and edge2 span no area");
        quads.push_back(q);
      } else {
        fail(dot(w, "type"), fmt::format("unknown light type '{}' (expected point, spot or quad)", type));
      }
    }
  }

  // "YYYY-MM-DD" and "HH:MM" (or "HH:MM:SS"), checked by sun_place_problem afterwards
  void read_date(const json& j, const std::string& where, SunPlace& place) const {
    const std::string text = string(j, where);
    int y = 0, m = 0, d = 0;
    char tail = 0;
    if (std::sscanf(text.c_str(), "%d-%d-%d%c", &y, &m, &d, &tail) != 3) fail(where, fmt::format("'{}' is not a date YYYY-MM-DD", text));
    place.year = y, place.month = m, place.day = d;
  }
  void read_clock(const json& j, const std::string& where, SunPlace& place) const {
    const std::string text = string(j, where);
    const auto hours = parse_clock(text);
    if (!hours) fail(where, fmt::format("'{}' is not a time of day HH:MM", text));
    place.local_hours = *hours;
  }

  // The sun: a direction, or a place, date and time (sun_direction); its irradiance, else the sky
  // model's direct beam for `turbidity`; its angular diameter in degrees (0: a delta direction).
  DistantLight read_sun(const json& jv, const std::string& w, float turbidity) {
    const json& j = object(jv, w, {"direction", "latitude", "longitude", "date", "time", "utc_offset", "irradiance", "angle"});
    DistantLight d;
    const bool by_place = j.contains("latitude") || j.contains("date") || j.contains("time");
    if (j.contains("direction") == by_place) fail(w, "give either \"direction\" or \"latitude\", \"date\" and \"time\"");
    if (j.contains("direction")) {
      const Vec3f v = vec3(j["direction"], dot(w, "direction"));
      if (!(length_squared(v) > 0)) fail(dot(w, "direction"), "must not be zero");
      d.direction = normalize(v);
    } else {
      if (!j.contains("latitude") || !j.contains("date") || !j.contains("time"))
        fail(w, "a sun placed by date needs \"latitude\", \"date\" and \"time\"");
      SunPlace place;
      place.latitude_deg = f_.real(j["latitude"], dot(w, "latitude"));
      place.longitude_deg = j.contains("longitude") ? f_.real(j["longitude"], dot(w, "longitude")) : 0.0;
      place.utc_offset_hours = j.contains("utc_offset") ? f_.real(j["utc_offset"], dot(w, "utc_offset"))
                                                         : std::round(place.longitude_deg / 15.0);
      read_date(j["date"], dot(w, "date"), place);
      read_clock(j["time"], dot(w, "time"), place);
      if (const std::string problem = sun_place_problem(place); !problem.empty()) fail(w, problem);
      d.direction = sun_direction(place);
      daylight_.emplace();
      daylight_->place = place;
      daylight_->turbidity = turbidity;
      daylight_->irradiance_from_sky = !j.contains("irradiance");
      if (d.direction.y < 0)
        importers::warn(fmt::format("{}: {}: the sun is {:.1f} degrees below the horizon at that time: it gives no light", file_, w,
                                    -std::asin(std::clamp(double(d.direction.y), -1.0, 1.0)) / kDegrees));
    }
    if (j.contains("irradiance")) {
      d.irradiance = color(j["irradiance"], dot(w, "irradiance"));
    } else {
      const SkyModel sky{d.direction, turbidity};
      if (const std::string problem = sky_problem(sky); !problem.empty()) fail(w, problem);
      d.irradiance = preetham_sun_irradiance_sky_units(sky);  // in the sky's units (scene/sky.h)
    }
    const float angle = j.contains("angle") ? number(j["angle"], dot(w, "angle")) : 0.53f;
    if (!(angle >= 0 && angle <= 10)) fail(dot(w, "angle"), "must be in [0, 10] degrees (the angular diameter)");
    d.cos_max = float(std::cos(0.5 * double(angle) * kDegrees));
    return d;
  }

  // The environment: a constant colour, a map (EXR, .hdr, PFM), or the sky for the sun's position
  // (Preetham et al. 1999, baked into a latitude-longitude map).
  void read_environment(const json& jv, const std::string& w, const std::optional<DistantLight>& sun) {
    if (!jv.is_object() || !jv.contains("type")) fail(w, "expected an object with \"type\" (constant, map or sky)");
    const std::string type = string(jv["type"], dot(w, "type"));
    Environment env;
    if (type == "constant") {
      const json& j = object(jv, w, {"type", "color", "scale"});
      env.name = "constant";
      env.constant = color(f_.required(j, w, "color"), dot(w, "color"));
      if (j.contains("scale")) env.scale = float(f_.number_in(j["scale"], dot(w, "scale"), 0, 1e30));
    } else if (type == "map") {
      const json& j = object(jv, w, {"type", "file", "rotation", "scale"});
      if (j.contains("rotation")) env.rotation = float(f_.number_in(j["rotation"], dot(w, "rotation"), -360, 360) * kDegrees);
      if (j.contains("scale")) env.scale = float(f_.number_in(j["scale"], dot(w, "scale"), 0, 1e30));
      fs::path p(string(f_.required(j, w, "file"), dot(w, "file")));
      const fs::path file = p.is_absolute() ? p : path_.parent_path() / p;
      env.name = file.string();
      Image img;
      try {
        img = read_image(file);
      } catch (const UserError& e) {
        throw_user_error("{}: {}: {}", file_, dot(w, "file"), e.what());
      }
      for (const Vec3f& t : img.pixels)
        if (!is_finite(t) || t.x < 0 || t.y < 0 || t.z < 0)
          fail(dot(w, "file"), fmt::format("'{}' has negative or non-finite pixels", p.string()));
      env.width = img.width, env.height = img.height, env.texels = std::move(img.pixels);
    } else if (type == "sky") {
      const json& j = object(jv, w, {"type", "turbidity", "scale", "resolution", "ground_albedo"});
      if (!sun) fail(w, "the sky needs a \"sun\" (its position)");
      SkyModel sky{sun->direction, 3.0f};
      if (j.contains("turbidity")) sky.turbidity = number(j["turbidity"], dot(w, "turbidity"));
      if (const std::string problem = sky_problem(sky); !problem.empty()) fail(w, problem);
      int width = 512;
      if (j.contains("resolution")) width = integer(j["resolution"], dot(w, "resolution"), 16, 2048);
      if (j.contains("scale")) env.scale = float(f_.number_in(j["scale"], dot(w, "scale"), 0, 1e30));
      const float ground = j.contains("ground_albedo") ? float(f_.number_in(j["ground_albedo"], dot(w, "ground_albedo"), 0, 1)) : 0.2f;
      env.name = "sky";
      bake_sky(env, sky, width, ground, sun->irradiance);
      if (daylight_) {
        daylight_->sky = uint32_t(scene_.environments.size());
        daylight_->sky_width = width;
        daylight_->ground_albedo = ground;
      }
    } else {
      fail(dot(w, "type"), fmt::format("unknown environment type '{}' (expected constant, map or sky)", type));
    }
    scene_.environments.push_back(std::move(env));
    scene_.lights.emplace_back(InfiniteLight{uint32_t(scene_.environments.size() - 1)});
  }

  // Windows through which the environment may be sampled: four corners of a planar rectangle each.
  void read_portals(const json& list, const std::string& where) {
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string w = at(where, i);
      const json& j = object(list[i], w, {"corners"});
      const json& c = array(f_.required(j, w, "corners"), dot(w, "corners"));
      if (c.size() != 4) fail(dot(w, "corners"), fmt::format("expected 4 corners, found {}", c.size()));
      Portal p;
      for (size_t k = 0; k < 4; ++k) p.corners[k] = vec3(c[k], at(dot(w, "corners"), k));
      if (const std::string problem = portal_problem(p); !problem.empty()) fail(w, problem);
      scene_.portals.push_back(p);
    }
  }

  Transform read_transform(const json& j, const std::string& where) const {
    object(j, where, {"translate", "rotate", "scale"});
    Transform t;
    if (j.contains("translate")) t = Transform::translate(vec3(j["translate"], dot(where, "translate")));
    if (j.contains("rotate")) {
      const std::string w = dot(where, "rotate");
      const json& r = object(j["rotate"], w, {"axis", "degrees"});
      if (!r.contains("axis") || !r.contains("degrees")) fail(w, "needs \"axis\" and \"degrees\"");
      Vec3f axis = vec3(r["axis"], dot(w, "axis"));
      if (length_squared(axis) == 0) fail(dot(w, "axis"), "must not be zero");
      t = t * Transform::rotate_axis(axis, number(r["degrees"], dot(w, "degrees")));
    }
    if (j.contains("scale")) {
      const std::string w = dot(where, "scale");
      const json& s = j["scale"];
      Vec3f v;
      if (s.is_number()) v = Vec3f(number(s, w));
      else if (s.is_array() && s.size() == 3) v = vec3(s, w);
      else fail(w, "expected a number or 3 numbers, found " + describe(s));
      if (v.x == 0 || v.y == 0 || v.z == 0) fail(w, "must not be zero");
      t = t * Transform::scale(v);
    }
    return t;
  }

  Transform read_matrix(const json& j, const std::string& where) const {
    if (!j.is_array() || j.size() != 16) fail(where, "expected 16 numbers (row-major 4x4), found " + describe(j));
    float m[16];
    for (size_t k = 0; k < 16; ++k) m[k] = number(j[k], where);
    if (m[12] != 0 || m[13] != 0 || m[14] != 0 || m[15] != 1) fail(where, "the last row must be 0 0 0 1 (affine)");
    Transform t;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) t.m[r][c] = m[4 * r + c];
    return t;
  }

  std::vector<Include> read_includes(const json& list, const std::string& where) const {
    std::vector<Include> out;
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string w = at(where, i);
      const json& j = object(list[i], w, {"file", "transform", "matrix", "emitters"});
      if (!j.contains("file")) fail(w, "missing \"file\"");
      Include inc;
      fs::path p(string(j["file"], dot(w, "file")));
      inc.path = p.is_absolute() ? p : path_.parent_path() / p;
      const std::string ext = importers::lower_extension(inc.path);
      if (ext == ".gltf" || ext == ".glb") inc.gltf = true;
      else if (ext != ".obj") fail(dot(w, "file"), fmt::format("'{}': can include .obj, .gltf and .glb files only", p.string()));
      if (j.contains("transform") && j.contains("matrix")) fail(w, "give \"transform\" or \"matrix\", not both");
      if (j.contains("transform")) inc.to_world = read_transform(j["transform"], dot(w, "transform"));
      if (j.contains("matrix")) inc.to_world = read_matrix(j["matrix"], dot(w, "matrix"));
      if (j.contains("emitters")) {
        const std::string e = string(j["emitters"], dot(w, "emitters"));
        if (e == "per-surface") inc.per_surface = true;
        else if (e != "per-primitive") fail(dot(w, "emitters"), fmt::format("unknown value '{}' (expected per-primitive or per-surface)", e));
        if (!inc.gltf && !inc.per_surface) fail(dot(w, "emitters"), "OBJ files always have one light per surface");
      }
      out.push_back(std::move(inc));
    }
    return out;
  }

  // A one-sided emitter of two triangles; the front normal is cross(edge1, edge2).
  void add_quad(const Quad& q, size_t i) {
    Material m;
    m.name = fmt::format("quad light {}", i);
    m.base_color = Vec3f(0.0f);  // a pure emitter: reflects nothing
    m.emission = q.radiance;
    scene_.materials.push_back(m);
    Mesh mesh;
    mesh.name = fmt::format("quad light {}", i);
    mesh.positions = {q.corner, q.corner + q.edge1, q.corner + q.edge1 + q.edge2, q.corner + q.edge2};
    mesh.indices = {0, 1, 2, 0, 2, 3};
    mesh.material = uint32_t(scene_.materials.size() - 1);
    scene_.meshes.push_back(std::move(mesh));
  }
};

}  // namespace

Scene load_json_scene(const fs::path& path) {
  Scene scene;
  scene.source = path.string();
  JsonScene(path, scene).load();
  // One light per connected emissive surface for every mesh, including the primitives of included glTF
  // files (load_gltf makes each primitive one light; see docs/SCENE_FORMAT.md).
  finalize_scene(scene, /*one_light_per_mesh=*/false);
  return scene;
}

}  // namespace candela
