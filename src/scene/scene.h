// The scene as plain data: meshes in world space, materials, textures, lights, cameras and render
// settings. Loaders (OBJ, glTF, Candela JSON, built-in scenes) fill it; the accel layer and the renderer
// read it. Nothing here knows about Embree.
//
// Units (../shared/scenes/README.md): metres; point and spot intensity in W/sr per RGB unit; emission is
// radiance, one-sided (emitted on the side the triangle's front face, counter-clockwise winding, faces).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "core/math.h"
#include "core/sampling.h"
#include "scene/animation.h"
#include "scene/sky.h"

namespace candela {

struct Texture {
  std::string name;
  int width = 0, height = 0;
  std::vector<Vec3f> texels;  // linear RGB, row 0 at the top of the image (texture coordinate v = 1)
};

enum class MaterialType : uint8_t {
  Diffuse,  // Lambertian, two-sided
  Glossy,   // GGX microfacet reflection with Schlick Fresnel, two-sided
  Mirror,   // perfect specular reflection, two-sided
};

struct Material {
  std::string name;
  MaterialType type = MaterialType::Diffuse;
  Vec3f base_color{0.6f};          // diffuse albedo; for Glossy and Mirror the reflectance at normal incidence
  int32_t base_color_texture = -1;  // index into Scene::textures; multiplies base_color
  float roughness = 0.5f;           // Glossy: perceptual roughness, GGX alpha = roughness^2
  Vec3f emission{0.0f};             // emitted radiance of the front face
  bool is_emissive() const { return !is_black(emission); }
};

// One triangle mesh with one material, in world space.
struct Mesh {
  std::string name;
  std::vector<Vec3f> positions;  // capacity is kept one larger than size (Embree reads 16 bytes per vertex)
  std::vector<Vec3f> normals;    // per vertex, optional (empty: geometric normals)
  std::vector<Vec2f> uvs;        // per vertex, optional; OBJ convention: (0, 0) is the image's bottom left
  std::vector<uint32_t> indices;  // three per triangle
  uint32_t material = 0;
  // Emissive meshes: true makes the whole mesh one area light (glTF primitives); false splits it into
  // one light per connected component (OBJ objects).
  bool one_light = false;
  // For emissive meshes: the area light each triangle belongs to (index into Scene::lights). Empty
  // otherwise.
  std::vector<uint32_t> triangle_light;

  size_t triangle_count() const { return indices.size() / 3; }
};

struct PointLight {
  Vec3f position;
  Vec3f intensity;  // W/sr per RGB unit
};

// Spot light along `direction` with smooth-step falloff in cos(theta) from cos_inner (full) to cos_outer
// (zero), as pbrt-v4's SpotLight and Cycles' spot blend do for glTF's cones.
struct SpotLight {
  Vec3f position;
  Vec3f direction;  // unit
  Vec3f intensity;  // W/sr per RGB unit on the axis
  float cos_inner = 1.0f;
  float cos_outer = 0.0f;
};

// A connected emissive surface: triangles `first .. first + count` of Scene::area_triangles, all in one
// mesh and one material. Sampled uniformly by area.
struct AreaLight {
  uint32_t mesh = 0;
  uint32_t first = 0;
  uint32_t count = 0;
  float area = 0;
  Vec3f radiance;
};

// The sun, or any light from a direction far away: uniform radiance over a cone of directions of half-angle
// acos(cos_max) around `direction` (towards the light), giving `irradiance` to a surface facing it. cos_max
// = 1 is a delta direction (pbrt-v4's DistantLight; glTF's directional lights); the sun's disc is about
// 0.53 degrees across (cos_max = cos(0.265 degrees)), which softens shadow edges.
struct DistantLight {
  Vec3f direction{0, 1, 0};  // unit, from the scene towards the light
  Vec3f irradiance;          // W/m^2 per RGB unit on a plane facing the light
  float cos_max = 1.0f;      // cosine of the disc's angular radius
  bool delta() const { return cos_max >= 1.0f; }
  // Unit direction wi inside the disc: by its sine (the cross product), which stays accurate for a cone
  // of a quarter degree, where 1 - cos is a few hundred float steps and a dot product misjudges the rim.
  bool in_cone(const Vec3f& wi) const {
    return !delta() && dot(wi, direction) > 0 && length_squared(cross(wi, direction)) <= (1 - cos_max) * (1 + cos_max);
  }
  // Radiance inside the cone: irradiance / (pi sin^2 theta_max) (a uniform disc of half-angle theta_max
  // gives E = L pi sin^2 theta_max at normal incidence).
  Vec3f radiance() const { return irradiance / (kPi * std::max(1e-30f, (1 - cos_max) * (1 + cos_max))); }
};

// Light arriving from every direction at infinity: Scene::environments[environment], a constant colour or
// a map over the sphere of directions.
struct InfiniteLight {
  uint32_t environment = 0;
  float scale = 1.0f;  // on top of the environment's own (0: switched off)
};

using Light = std::variant<PointLight, SpotLight, AreaLight, DistantLight, InfiniteLight>;

// Lights at infinity (distant and environment): nothing in the scene bounds them, shadow rays towards them
// end outside the scene's bounding sphere, and the light BVH keeps them apart.
inline bool is_infinite_light(const Light& l) {
  return std::holds_alternative<DistantLight>(l) || std::holds_alternative<InfiniteLight>(l);
}

// An environment: radiance arriving from direction w (unit, from the scene outwards). Either constant
// (`texels` empty) or an equirectangular (latitude-longitude) map, row 0 at the zenith (+Y), column u
// at azimuth phi = 2 pi (u - 1/2) + rotation, phi measured from north (-Z) towards east (+X): the map's
// centre column faces north. Radiance is the texel times `scale`, linear RGB, W/(m^2 sr) per RGB unit;
// texels are looked up without filtering (what the sampler's density is piecewise constant over).
struct Environment {
  std::string name;      // the map's file, or "constant" / "sky", for messages
  Vec3f constant{0.0f};  // radiance of a constant environment
  int width = 0, height = 0;
  std::vector<Vec3f> texels;  // width x height, row-major from the top row
  float scale = 1.0f;
  float rotation = 0.0f;  // radians about +Y, added to the map's azimuth
  // The texel choice of sample_li: in proportion to luminance x sin(theta) at the texel's row centre
  // (its solid angle), so that the density over directions follows the radiance; built by finalize_scene.
  AliasTable distribution;
  bool is_constant() const { return texels.empty(); }
};

struct CameraDesc {
  std::string name;
  Vec3f eye{0, 0, 0};
  Vec3f target{0, 0, -1};
  Vec3f up{0, 1, 0};
  float vfov_degrees = 45.0f;  // vertical field of view
};

// What is wrong with a camera pose, or "" when nothing is: every source of poses (scene cameras,
// camera-path keys and the poses between them, view files, the viewer) goes through this one check,
// so that no pose reaches the ray tracer that would give it invalid rays. A valid pose has eye, target
// and up finite, eye and target within the distance Candela can trace (1e15 m) and apart, up neither
// zero nor parallel to the viewing direction (the basis the camera builds is then finite and
// orthonormal), and a field of view in (0, 180) degrees. The text completes "<where>: ...".
std::string pose_problem(const CameraDesc& pose);

// A walkthrough: camera poses over time (seconds). Either keys (Candela JSON, generated buildings),
// interpolated linearly in eye and target with a fixed up, or a glTF camera animation: the animated
// world transform of a camera node, the eye at its origin looking along its -Z with its +Y up.
// Frame f of the path is the pose at start_time() + f / fps.
struct CameraKey {
  float time = 0;
  Vec3f eye, target;
};
struct CameraPath {
  std::string name;
  std::vector<CameraKey> keys;  // key paths: at least one, times strictly increasing; empty for animated ones
  std::optional<NodeAnimation> animation;  // glTF camera animations
  float fps = 30.0f;
  float vfov_degrees = 60.0f;
  Vec3f up{0, 1, 0};  // key paths only
  float start_time() const;
  float end_time() const;
  float duration() const { return end_time() - start_time(); }
  // Frames from start to end at fps, both ends included (a duration within 1e-3 frames of a whole
  // number of frames counts as that number, against float rounding in key times).
  int frame_count() const { return frame_count(fps); }
  // The same at another rate (walk --fps).
  int frame_count(double at_fps) const;
  // The pose at `time` (clamped to the path's span), named "<path>@<time>s".
  CameraDesc at(float time) const;
};

// The largest image side Candela renders (--resolution, a scene's or a view's width and height), and
// the deepest path a scene's or a view's max_depth may ask for.
inline constexpr int kMaxImageSide = 16384;
inline constexpr int kMaxDepthSetting = 1000;

// Render settings a scene file may carry; command-line options override them.
struct RenderSettings {
  std::optional<int> width, height, spp, max_depth;
  std::optional<std::string> integrator, light_sampler;
};

// A window through which the environment lights the scene (Bitterli et al. 2015): a planar rectangle,
// corners in order around it, counter-clockwise seen from inside (its normal
// cross(c1 - c0, c3 - c0) points into the building).
struct Portal {
  Vec3f corners[4];
  // Derived by finalize_scene (portal_frame): the edges from corner 0, the unit normal into the room,
  // the centre and the area
  Vec3f e1{0.0f}, e2{0.0f}, n{0.0f}, center{0.0f};
  float area = 0;
};
// Fills a portal's derived fields from its corners.
void portal_frame(Portal& p);
// A bounding sphere (of the scene's geometry: lights at infinity are placed outside it).
struct SceneSphere {
  Vec3f center{0.0f};
  float radius = 0.0f;  // 0: not computed
};

// How a sun placed by date and time (JSON "sun" with latitude, date, time) and the sky baked for it were
// made, so that the time of day can move them (set_time_of_day, scene/daylight.h).
struct Daylight {
  uint32_t sun = 0xffffffffu;  // the DistantLight in Scene::lights
  SunPlace place;
  bool irradiance_from_sky = true;  // the sun's irradiance is the sky model's beam ("irradiance" not given)
  float turbidity = 3.0f;
  uint32_t sky = 0xffffffffu;  // the environment baked from the sky model (0xffffffff: none)
  int sky_width = 512;
  float ground_albedo = 0.2f;
};

struct Scene {
  std::string source;  // file it came from (or "builtin:<name>"), for messages
  std::vector<Mesh> meshes;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<Light> lights;
  std::vector<Environment> environments;  // what InfiniteLights refer to
  std::vector<uint32_t> infinite_lights;  // the lights at infinity, ascending (set by finalize_scene)
  std::vector<Portal> portals;            // windows to the environment, through which it is sampled
  // Triangles of all area lights, as (mesh-local) triangle indices, with the area CDF of each light
  // stored alongside: area_cdf[first + k] is the cumulative area share up to and including triangle k.
  std::vector<uint32_t> area_triangles;
  std::vector<float> area_cdf;
  std::vector<CameraDesc> cameras;
  std::vector<CameraPath> camera_paths;
  RenderSettings settings;
  SceneSphere sphere;  // of the meshes, set by finalize_scene
  std::optional<Daylight> daylight;  // a sun placed by date and time (JSON), else none

  size_t triangle_count() const;
  Bounds3f bounds() const;
  // A camera framing the scene's bounds from the +z side (used when the scene has none).
  CameraDesc framing_camera() const;
  // Index of the camera named `name`; throws UserError listing the names when it does not exist.
  size_t find_camera(const std::string& name) const;
  // The camera path named `name`; throws UserError listing the names when it does not exist.
  const CameraPath& find_camera_path(const std::string& name) const;
};

// What is wrong with a portal ("" when nothing is): a non-finite corner, no area, not a rectangle.
std::string portal_problem(const Portal& p);

// The radiance of environment `env` arriving from unit direction w (scale included), and the texel
// (index into texels) it comes from; the map's conventions are Environment's.
Vec3f environment_radiance(const Environment& env, const Vec3f& w);
uint32_t environment_texel(const Environment& env, const Vec3f& w);
// The unit direction at the map's continuous coordinates (u, v) in [0, 1]^2 (v = 0 at the zenith).
Vec3f environment_direction(const Environment& env, float u, float v);

// Counts of lights by kind, for `info` and the render summary.
struct LightCounts {
  size_t point = 0, spot = 0, area = 0, distant = 0, infinite = 0;
  size_t total() const { return point + spot + area + distant + infinite; }
};
LightCounts count_lights(const Scene& scene);

// Emitted power of a light (luminance of RGB power, in W per RGB unit): the weight of the power sampler.
// Lights at infinity count what crosses the scene's bounding sphere of radius r: pi r^2 E (distant, as
// pbrt-v4's DistantLight::Phi) and 4 pi^2 r^2 times the mean radiance over the sphere (environments).
float light_power(const Scene& scene, const Light& light);

// The bounding sphere of the scene's geometry (what lights at infinity are placed outside of): the one
// finalize_scene stored, else computed from the meshes. Radius at least 1e-3 m.
SceneSphere scene_sphere(const Scene& scene);
// An environment's mean radiance over the sphere of directions (scale included).
Vec3f environment_mean(const Environment& env);

// Position of vertex `k` (0..2) of triangle `tri` of mesh `m`.
inline Vec3f triangle_vertex(const Mesh& m, size_t tri, int k) { return m.positions[m.indices[3 * tri + k]]; }
inline float triangle_area(const Mesh& m, size_t tri) {
  Vec3f p0 = triangle_vertex(m, tri, 0), p1 = triangle_vertex(m, tri, 1), p2 = triangle_vertex(m, tri, 2);
  return 0.5f * length(cross(p1 - p0, p2 - p0));
}

// ---- Building scenes (used by every loader) ----

// Turns every emissive mesh into area lights, one per connected component of triangles sharing
// vertices (positions compared exactly) unless `one_light_per_mesh` or the mesh's `one_light` is set
// (glTF: each primitive is one light).
// Fills Mesh::triangle_light, Scene::area_triangles and area_cdf. Called by finalize_scene.
void build_area_lights(Scene& scene, bool one_light_per_mesh);

// Every loader ends with this. Checks what the renderer relies on and throws UserError naming
// scene.source for: no geometry, NaN or Inf vertex data, indices out of range, a scene whose triangles
// are all degenerate, no lights, bad camera or material values. Removes isolated zero-area triangles
// (real levels have a few) with one warning line, builds the area lights, pads vertex buffers for
// Embree, and adds a framing camera when there is none.
void finalize_scene(Scene& scene, bool one_light_per_mesh);

}  // namespace candela
