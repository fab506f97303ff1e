#include "scene/scene.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <unordered_map>

#include "core/error.h"
#include "scene/daylight.h"

namespace candela {

size_t Scene::triangle_count() const {
  size_t n = 0;
  for (const Mesh& m : meshes) n += m.triangle_count();
  return n;
}

Bounds3f Scene::bounds() const {
  Bounds3f b;
  for (const Mesh& m : meshes)
    for (const Vec3f& p : m.positions) b.extend(p);
  for (const Light& l : lights) {
    if (auto* p = std::get_if<PointLight>(&l)) b.extend(p->position);
    if (auto* s = std::get_if<SpotLight>(&l)) b.extend(s->position);
  }
  return b;
}

CameraDesc Scene::framing_camera() const {
  Bounds3f b = bounds();
  CameraDesc c;
  c.name = "default";
  c.vfov_degrees = 45.0f;
  if (b.empty()) return c;
  Vec3f center = b.center();
  Vec3f d = b.diagonal();
  float radius = 0.5f * length(d);
  // Far enough back along +z that the bounding sphere fits the vertical field of view.
  float distance = radius / std::sin(0.5f * c.vfov_degrees * kPi / 180.0f);
  c.eye = center + Vec3f(0, 0, std::max(distance, 1e-3f));
  c.target = center;
  c.up = {0, 1, 0};
  return c;
}

size_t Scene::find_camera(const std::string& name) const {
  std::string names;
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (cameras[i].name == name) return i;
    names += (i ? ", " : "") + cameras[i].name;
  }
  throw_user_error("{}: no camera named '{}' (cameras: {})", source, name, names.empty() ? "none" : names);
}

const CameraPath& Scene::find_camera_path(const std::string& name) const {
  std::string names;
  for (size_t i = 0; i < camera_paths.size(); ++i) {
    if (camera_paths[i].name == name) return camera_paths[i];
    names += (i ? ", " : "") + camera_paths[i].name;
  }
  throw_user_error("{}: no camera path named '{}' (paths: {})", source, name, names.empty() ? "none" : names);
}

float CameraPath::start_time() const {
  if (animation) return animation->start;
  return keys.empty() ? 0.0f : keys.front().time;
}

float CameraPath::end_time() const {
  if (animation) return animation->end;
  return keys.empty() ? 0.0f : keys.back().time;
}

int CameraPath::frame_count(double at_fps) const {
  // (clamped: a JSON path may run for 1e30 s, and the int conversion must stay defined)
  const double frames = std::clamp(double(duration()) * at_fps, 0.0, 1e9);
  const double whole = std::round(frames);
  return int(std::abs(frames - whole) < 1e-3 ? whole : std::floor(frames)) + 1;
}

CameraDesc CameraPath::at(float time) const {
  CameraDesc c;
  c.name = fmt::format("{}@{:.3f}s", name, time);
  c.vfov_degrees = vfov_degrees;
  c.up = up;
  if (animation) {
    // The camera node's origin, -Z and +Y (glTF 2.0, 3.10.1), its world transform evaluated in double
    const Transform world = animation->world(double(clamp(time, animation->start, animation->end)));
    c.eye = world.point(Vec3f(0, 0, 0));
    const Vec3f forward = world.vector(Vec3f(0, 0, -1)), up_axis = world.vector(Vec3f(0, 1, 0));
    const float f_len = length(forward), u_len = length(up_axis);
    c.target = c.eye + forward / f_len;
    c.up = up_axis / u_len;
    // The loader checked every frame; a degenerate pose between frames (a scale curve through zero)
    // looks along -Z rather than giving the renderer NaN directions
    if (!(f_len > 0 && u_len > 0 && is_finite(c.target) && is_finite(c.up)) ||
        length_squared(cross(c.target - c.eye, c.up)) < 1e-12f) {
      c.target = c.eye + Vec3f(0, 0, -1);
      c.up = Vec3f(0, 1, 0);
    }
    return c;
  }
  if (keys.empty()) return c;
  const float t = clamp(time, keys.front().time, keys.back().time);
  size_t i = 0;
  while (i + 2 < keys.size() && keys[i + 1].time <= t) ++i;
  if (keys.size() == 1) {
    c.eye = keys[0].eye;
    c.target = keys[0].target;
    return c;
  }
  const CameraKey& a = keys[i];
  const CameraKey& b = keys[i + 1];
  const float u = clamp((t - a.time) / (b.time - a.time), 0.0f, 1.0f);
  c.eye = lerp(u, a.eye, b.eye);
  c.target = lerp(u, a.target, b.target);
  return c;
}

LightCounts count_lights(const Scene& scene) {
  LightCounts c;
  for (const Light& l : scene.lights) {
    if (std::holds_alternative<PointLight>(l)) ++c.point;
    else if (std::holds_alternative<SpotLight>(l)) ++c.spot;
    else if (std::holds_alternative<DistantLight>(l)) ++c.distant;
    else if (std::holds_alternative<InfiniteLight>(l)) ++c.infinite;
    else ++c.area;
  }
  return c;
}

SceneSphere scene_sphere(const Scene& scene) {
  if (scene.sphere.radius > 0) return scene.sphere;
  Bounds3f b;
  for (const Mesh& m : scene.meshes)
    for (const Vec3f& p : m.positions) b.extend(p);
  for (const Portal& f : scene.portals)  // emission from lights at infinity reaches every portal from the disc
    for (const Vec3f& p : f.corners) b.extend(p);
  if (b.empty()) return {Vec3f(0.0f), 1.0f};
  return {b.center(), std::max(1e-3f, 0.5f * length(b.diagonal()))};
}

uint32_t environment_texel(const Environment& env, const Vec3f& w) {
  const float theta = std::acos(std::clamp(w.y, -1.0f, 1.0f));
  float u = (std::atan2(w.x, -w.z) - env.rotation) * (0.5f * kInvPi) + 0.5f;
  u -= std::floor(u);
  const int x = std::clamp(int(u * float(env.width)), 0, env.width - 1);
  const int y = std::clamp(int(theta * kInvPi * float(env.height)), 0, env.height - 1);
  return uint32_t(y) * uint32_t(env.width) + uint32_t(x);
}

Vec3f environment_direction(const Environment& env, float u, float v) {
  const float theta = kPi * v, phi = 2 * kPi * (u - 0.5f) + env.rotation;
  const float sin_theta = std::sin(theta);
  return {sin_theta * std::sin(phi), std::cos(theta), -sin_theta * std::cos(phi)};
}

Vec3f environment_radiance(const Environment& env, const Vec3f& w) {
  if (env.is_constant()) return env.constant * env.scale;
  return env.texels[environment_texel(env, w)] * env.scale;
}

void portal_frame(Portal& p) {
  p.e1 = p.corners[1] - p.corners[0];
  p.e2 = p.corners[3] - p.corners[0];
  const Vec3f c = cross(p.e1, p.e2);
  p.area = length(c);
  p.n = p.area > 0 ? c / p.area : Vec3f(0.0f);
  p.center = p.corners[0] + (p.e1 + p.e2) * 0.5f;
}

std::string portal_problem(const Portal& p) {
  for (const Vec3f& c : p.corners)
    if (!is_finite(c)) return "a corner is not finite";
  const Vec3f e1 = p.corners[1] - p.corners[0], e2 = p.corners[3] - p.corners[0];
  const float l1 = length(e1), l2 = length(e2);
  if (!(l1 > 1e-6f && l2 > 1e-6f) || !(length(cross(e1, e2)) > 1e-9f)) return "the portal has no area (degenerate corners)";
  const float tol = 1e-3f * std::max(l1, l2);
  if (std::abs(dot(e1, e2)) > tol * std::min(l1, l2)) return "the portal's corners do not form a rectangle (edges not at right angles)";
  if (length(p.corners[2] - (p.corners[0] + e1 + e2)) > tol)
    return "the portal's corners do not form a rectangle (corner 2 is not corner 1 + corner 3 - corner 0)";
  return "";
}

Vec3f environment_mean(const Environment& env) {
  if (env.is_constant()) return env.constant * env.scale;
  // The mean over the sphere: each row's texels weighted by the solid angle of its band
  double sum[3] = {0, 0, 0}, weight = 0;
  for (int y = 0; y < env.height; ++y) {
    const double w = std::sin(double(kPi) * (double(y) + 0.5) / double(env.height));
    for (int x = 0; x < env.width; ++x)
      for (int c = 0; c < 3; ++c) sum[c] += w * double(env.texels[size_t(y) * size_t(env.width) + size_t(x)][c]);
    weight += w * double(env.width);
  }
  if (!(weight > 0)) return Vec3f(0.0f);
  return Vec3f(float(sum[0] / weight), float(sum[1] / weight), float(sum[2] / weight)) * env.scale;
}

float light_power(const Scene& scene, const Light& light) {
  return std::visit(
      [&](const auto& l) -> float {
        using T = std::decay_t<decltype(l)>;
        if constexpr (std::is_same_v<T, PointLight>) {
          return 4 * kPi * luminance(l.intensity);
        } else if constexpr (std::is_same_v<T, SpotLight>) {
          // Integral of the smooth-step cone over the sphere (pbrt-v4 SpotLight::Phi).
          return luminance(l.intensity) * 2 * kPi * ((1 - l.cos_inner) + (l.cos_inner - l.cos_outer) / 2);
        } else if constexpr (std::is_same_v<T, DistantLight>) {
          const float r = scene_sphere(scene).radius;
          return kPi * r * r * luminance(l.irradiance);
        } else if constexpr (std::is_same_v<T, InfiniteLight>) {
          const float r = scene_sphere(scene).radius;
          if (l.environment >= scene.environments.size()) return 0.0f;
          return 4 * kPi * kPi * r * r * l.scale * luminance(environment_mean(scene.environments[l.environment]));
        } else {
          return kPi * l.area * luminance(l.radiance);
        }
      },
      light);
}

namespace {

// Union-find over the triangles of one mesh, joined where they share a vertex position.
struct UnionFind {
  std::vector<uint32_t> parent;
  explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  uint32_t find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void join(uint32_t a, uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

struct PositionHash {
  size_t operator()(const Vec3f& p) const {
    uint32_t b[3];
    std::memcpy(b, &p, sizeof(b));
    return (size_t(b[0]) * 73856093u) ^ (size_t(b[1]) * 19349663u) ^ (size_t(b[2]) * 83492791u);
  }
};

}  // namespace

void build_area_lights(Scene& scene, bool one_light_per_mesh) {
  for (uint32_t mi = 0; mi < scene.meshes.size(); ++mi) {
    Mesh& mesh = scene.meshes[mi];
    const Material& mat = scene.materials.at(mesh.material);
    if (!mat.is_emissive() || mesh.triangle_count() == 0) continue;
    const size_t nt = mesh.triangle_count();

    // Components: triangles sharing a vertex position belong to one light.
    std::vector<uint32_t> component(nt, 0);
    if (!one_light_per_mesh && !mesh.one_light) {
      UnionFind uf(nt);
      std::unordered_map<Vec3f, uint32_t, PositionHash> first_triangle_at;
      for (uint32_t t = 0; t < nt; ++t)
        for (int k = 0; k < 3; ++k) {
          auto [it, inserted] = first_triangle_at.try_emplace(triangle_vertex(mesh, t, k), t);
          if (!inserted) uf.join(t, it->second);
        }
      for (uint32_t t = 0; t < nt; ++t) component[t] = uf.find(t);
    }

    // One AreaLight per component, in order of each component's first triangle.
    mesh.triangle_light.assign(nt, 0);
    std::unordered_map<uint32_t, std::vector<uint32_t>> members;
    std::vector<uint32_t> order;
    for (uint32_t t = 0; t < nt; ++t) {
      auto& v = members[component[t]];
      if (v.empty()) order.push_back(component[t]);
      v.push_back(t);
    }
    for (uint32_t c : order) {
      const auto& tris = members[c];
      AreaLight light;
      light.mesh = mi;
      light.first = uint32_t(scene.area_triangles.size());
      light.count = uint32_t(tris.size());
      light.radiance = mat.emission;
      double area = 0;
      for (uint32_t t : tris) area += double(triangle_area(mesh, t));
      light.area = float(area);
      double acc = 0;
      uint32_t light_index = uint32_t(scene.lights.size());
      for (uint32_t t : tris) {
        acc += double(triangle_area(mesh, t));
        scene.area_triangles.push_back(t);
        scene.area_cdf.push_back(area > 0 ? float(acc / area) : 1.0f);
        mesh.triangle_light[t] = light_index;
      }
      scene.area_cdf.back() = 1.0f;
      scene.lights.emplace_back(light);
    }
  }
}

namespace {

bool finite3(const Vec3f& v) { return is_finite(v); }

// The farthest a point may lie from the origin: the ray tracer works in float, and Embree's BVH stops
// with an error on coordinates near 1e18; 1e15 m keeps a margin and is far beyond any scene.
constexpr float kMaxCoordinate = 1e15f;
bool within_limit(const Vec3f& v) {
  return std::abs(v.x) <= kMaxCoordinate && std::abs(v.y) <= kMaxCoordinate && std::abs(v.z) <= kMaxCoordinate;
}
// The most power one light may emit (W): sums of many lights' powers must stay finite in float
constexpr float kMaxLightPower = 1e30f;

// Removes zero-area triangles (real game levels have a few); returns how many were removed.
size_t drop_degenerate_triangles(Mesh& m) {
  size_t kept = 0, nt = m.triangle_count();
  for (size_t t = 0; t < nt; ++t) {
    if (!(triangle_area(m, t) > 0)) continue;
    for (int k = 0; k < 3; ++k) m.indices[3 * kept + k] = m.indices[3 * t + k];
    ++kept;
  }
  m.indices.resize(3 * kept);
  return nt - kept;
}

}  // namespace

std::string pose_problem(const CameraDesc& c) {
  if (!finite3(c.eye) || !finite3(c.target) || !finite3(c.up)) return "eye, target or up is not finite";
  if (!within_limit(c.eye) || !within_limit(c.target))
    return fmt::format("eye or target lies beyond {:g} m from the origin, the most Candela can trace", kMaxCoordinate);
  // The basis as Camera builds it (camera/camera.h), in float: it must come out finite and orthonormal
  const Vec3f d = c.target - c.eye;
  if (length_squared(d) == 0) return "eye and target are the same point";
  const Vec3f forward = normalize(d);
  if (!finite3(forward) || std::abs(length(forward) - 1) > 1e-3f) return "eye and target are too close to give a direction";
  if (length_squared(c.up) == 0) return "up is zero";
  const Vec3f right = cross(forward, c.up);
  const Vec3f unit_right = normalize(right);
  // Nearly parallel (sin of the angle below 1e-4) leaves the roll to rounding
  if (!(length(right) > 1e-4f * length(c.up)) || !finite3(unit_right) || std::abs(length(unit_right) - 1) > 1e-3f)
    return "up is parallel to the viewing direction";
  if (!(c.vfov_degrees > 0 && c.vfov_degrees < 180))
    return fmt::format("field of view {:g} degrees is not in (0, 180)", double(c.vfov_degrees));
  return "";
}

// finalize_scene's part for lights at infinity: environments' data checked, their sampling tables
// built, every environment light's index checked, and the list of lights at infinity.
static void check_environments(Scene& scene) {
  const std::string& src = scene.source;
  scene.infinite_lights.clear();
  for (uint32_t i = 0; i < scene.lights.size(); ++i)
    if (is_infinite_light(scene.lights[i])) scene.infinite_lights.push_back(i);
  for (size_t i = 0; i < scene.portals.size(); ++i) {
    if (const std::string problem = portal_problem(scene.portals[i]); !problem.empty())
      throw_user_error("{}: portal {}: {}", src, i, problem);
    portal_frame(scene.portals[i]);
  }
  for (const Environment& env : scene.environments) {
    if (!env.is_constant() && (env.width <= 0 || env.height <= 0 || env.texels.size() != size_t(env.width) * size_t(env.height)))
      throw_user_error("{}: environment '{}' has {} texels for {} x {}", src, env.name, env.texels.size(), env.width, env.height);
    if (!finite3(env.constant) || !std::isfinite(env.scale) || !std::isfinite(env.rotation))
      throw_user_error("{}: environment '{}' has a non-finite colour, scale or rotation", src, env.name);
    if (env.scale < 0 || env.constant.x < 0 || env.constant.y < 0 || env.constant.z < 0)
      throw_user_error("{}: environment '{}' has a negative colour or scale", src, env.name);
    for (size_t i = 0; i < env.texels.size(); ++i) {
      const Vec3f& t = env.texels[i];
      if (!finite3(t) || t.x < 0 || t.y < 0 || t.z < 0)
        throw_user_error("{}: environment '{}': pixel ({}, {}) is negative or not finite", src, env.name,
                         i % size_t(env.width), i / size_t(env.width));
    }
  }
  for (Environment& env : scene.environments) build_environment_distribution(env);
  for (const Light& l : scene.lights)
    if (const auto* il = std::get_if<InfiniteLight>(&l); il && il->environment >= scene.environments.size())
      throw_user_error("{}: an environment light refers to environment {} of {}", src, il->environment, scene.environments.size());
}

void finalize_scene(Scene& scene, bool one_light_per_mesh) {
  const std::string& src = scene.source;
  if (scene.materials.empty()) scene.materials.push_back(Material{});
  size_t total_triangles = 0, dropped = 0, degenerate_meshes = 0;
  for (size_t mi = 0; mi < scene.meshes.size(); ++mi) {
    Mesh& m = scene.meshes[mi];
    const std::string label = m.name.empty() ? fmt::format("mesh {}", mi) : fmt::format("mesh '{}'", m.name);
    if (m.indices.size() % 3 != 0) throw_user_error("{}: {}: index count {} is not a multiple of 3", src, label, m.indices.size());
    for (size_t i = 0; i < m.positions.size(); ++i)
      if (!finite3(m.positions[i])) throw_user_error("{}: {}: vertex {} has a non-finite position", src, label, i);
      else if (!within_limit(m.positions[i]))
        throw_user_error("{}: {}: vertex {} lies beyond {:g} m from the origin, the most Candela can trace", src, label, i,
                         kMaxCoordinate);
    for (size_t i = 0; i < m.normals.size(); ++i)
      if (!finite3(m.normals[i])) throw_user_error("{}: {}: vertex {} has a non-finite normal", src, label, i);
    for (size_t i = 0; i < m.uvs.size(); ++i)
      if (!std::isfinite(m.uvs[i].x) || !std::isfinite(m.uvs[i].y))
        throw_user_error("{}: {}: vertex {} has a non-finite texture coordinate", src, label, i);
    if (!m.normals.empty() && m.normals.size() != m.positions.size())
      throw_user_error("{}: {}: {} normals for {} vertices", src, label, m.normals.size(), m.positions.size());
    if (!m.uvs.empty() && m.uvs.size() != m.positions.size())
      throw_user_error("{}: {}: {} texture coordinates for {} vertices", src, label, m.uvs.size(), m.positions.size());
    for (size_t i = 0; i < m.indices.size(); ++i)
      if (m.indices[i] >= m.positions.size())
        throw_user_error("{}: {}: triangle {} refers to vertex {} of {}", src, label, i / 3, m.indices[i], m.positions.size());
    if (m.material >= scene.materials.size())
      throw_user_error("{}: {}: material {} does not exist", src, label, m.material);
    size_t before = m.triangle_count();
    size_t d = drop_degenerate_triangles(m);
    if (before > 0 && d == before) ++degenerate_meshes;
    dropped += d;
    total_triangles += m.triangle_count();
    // Embree reads vertices with 16-byte loads: keep one spare element behind the last one.
    m.positions.reserve(m.positions.size() + 1);
  }
  if (total_triangles == 0 && dropped > 0)
    throw_user_error("{}: all {} triangles are degenerate (zero area)", src, dropped);
  if (degenerate_meshes > 0 && total_triangles == 0)
    throw_user_error("{}: every mesh consists of degenerate triangles", src);
  if (dropped > 0)
    std::fprintf(stderr, "candela: warning: %s: skipped %zu degenerate (zero-area) triangles\n", src.c_str(), dropped);
  if (total_triangles == 0) throw_user_error("{}: the scene has no triangles", src);

  for (size_t i = 0; i < scene.materials.size(); ++i) {
    const Material& mat = scene.materials[i];
    if (!finite3(mat.base_color) || !finite3(mat.emission) || !std::isfinite(mat.roughness))
      throw_user_error("{}: material '{}' has a non-finite value", src, mat.name);
    if (mat.emission.x < 0 || mat.emission.y < 0 || mat.emission.z < 0)
      throw_user_error("{}: material '{}' has negative emission", src, mat.name);
    if (mat.base_color_texture >= int(scene.textures.size()))
      throw_user_error("{}: material '{}' refers to a missing texture", src, mat.name);
  }

  check_environments(scene);
  scene.sphere = SceneSphere{};
  scene.sphere = scene_sphere(scene);

  // Emissive meshes become area lights only now, after degenerate triangles are gone.
  build_area_lights(scene, one_light_per_mesh);
  size_t emitting = 0;
  for (const Light& l : scene.lights) {
    bool ok = std::visit(
        [](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, AreaLight>) return x.area > 0 && is_finite(x.radiance);
          else if constexpr (std::is_same_v<T, DistantLight>)
            return is_finite(x.direction) && is_finite(x.irradiance) && std::isfinite(x.cos_max);
          else if constexpr (std::is_same_v<T, InfiniteLight>) return std::isfinite(x.scale) && x.scale >= 0;
          else if constexpr (std::is_same_v<T, SpotLight>)
            return is_finite(x.position) && is_finite(x.intensity) && is_finite(x.direction) &&
                   std::isfinite(x.cos_outer) && std::isfinite(x.cos_inner);
          else return is_finite(x.position) && is_finite(x.intensity);
        },
        l);
    const size_t li = size_t(&l - scene.lights.data());
    if (!ok) throw_user_error("{}: light {} has a non-finite or empty definition", src, li);
    const std::string problem = std::visit(
        [](const auto& x) -> std::string {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, AreaLight>) {
            if (x.radiance.x < 0 || x.radiance.y < 0 || x.radiance.z < 0) return "has negative radiance";
          } else if constexpr (std::is_same_v<T, DistantLight>) {
            if (x.irradiance.x < 0 || x.irradiance.y < 0 || x.irradiance.z < 0) return "(distant) has a negative irradiance";
            if (std::abs(length(x.direction) - 1) > 1e-3f) return "(distant) has a direction that is not a unit vector";
            if (!(x.cos_max > 0.9f && x.cos_max <= 1)) return "(distant) has an angular radius outside [0, 25] degrees";
          } else if constexpr (std::is_same_v<T, InfiniteLight>) {
            (void)x;
          } else {
            if (x.intensity.x < 0 || x.intensity.y < 0 || x.intensity.z < 0) return "has a negative intensity or colour";
            if (!within_limit(x.position)) return fmt::format("lies beyond {:g} m from the origin", kMaxCoordinate);
            if constexpr (std::is_same_v<T, SpotLight>) {
              if (!(x.cos_outer < 1)) return "has an outer cone angle of 0";
              if (x.cos_inner < x.cos_outer) return "has an inner cone angle wider than its outer one";
            }
          }
          return "";
        },
        l);
    if (!problem.empty()) throw_user_error("{}: light {} {}", src, li, problem);
    const float power = light_power(scene, l);
    if (!(power <= kMaxLightPower))
      throw_user_error("{}: light {} emits {:g} W, more than the {:g} W Candela can represent", src, li, power, kMaxLightPower);
    if (power > 0) ++emitting;
  }
  if (scene.lights.empty()) throw_user_error("{}: the scene has no lights (no emissive material, point, spot or distant light, nor environment)", src);
  if (emitting == 0) throw_user_error("{}: all {} lights have zero power", src, scene.lights.size());

  for (const CameraDesc& c : scene.cameras)
    if (const std::string problem = pose_problem(c); !problem.empty())
      throw_user_error("{}: camera '{}': {}", src, c.name, problem);
  for (const CameraPath& p : scene.camera_paths)
    for (size_t k = 0; k < p.keys.size(); ++k) {
      const CameraDesc pose{p.name, p.keys[k].eye, p.keys[k].target, p.up, p.vfov_degrees};
      if (const std::string problem = pose_problem(pose); !problem.empty())
        throw_user_error("{}: camera path '{}': key {}: {}", src, p.name, k, problem);
    }
  if (scene.cameras.empty()) scene.cameras.push_back(scene.framing_camera());
}

}  // namespace candela
