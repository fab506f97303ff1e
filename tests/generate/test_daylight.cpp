// Daylight in generated buildings (building.h's DaylightParams, docs/BUILDINGS.md "Daylight"): the same
// building as without it except for holes in the outer walls (same rooms, furniture, lights, cameras,
// paths), the same bytes for the same seed, portals that are inward-facing rectangles in the outer
// walls whose centres let rays from their room out of the building, a window for the `office` camera's
// room, and the JSON keys "sun", "environment" and "portals" exactly as the renderer's loader expects.
// The JSON is read with nlohmann-json here: load_scene does not know those three keys yet.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <variant>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "accel/accel.h"
#include "core/error.h"
#include "generate/building.h"
#include "support/test_support.h"

namespace candela {
namespace {

namespace fs = std::filesystem;
using test::slurp;
using test::temp_dir;

constexpr uint64_t kSeed = 1;
constexpr float kWallT = 0.2f;  // the generator's wall thickness (generator.h's kWall)

BuildingParams daylight_params(const std::string& preset) {
  BuildingParams p = building_preset(preset);
  p.daylight.enabled = true;
  return p;
}

std::string str(const Vec3f& v) { return fmt::format("({:.3f}, {:.3f}, {:.3f})", v.x, v.y, v.z); }

// The office block's outline: its storeys' spaces (not the stair tower west of it) grown by the outer
// walls' thickness.
Bounds3f block_bounds(const Building& b) {
  Bounds3f box;
  for (const Space& s : b.spaces)
    if (s.storey >= 0) box.extend(s.bounds);
  box.lo -= Vec3f(kWallT, 0, kWallT);
  box.hi += Vec3f(kWallT, 0, kWallT);
  return box;
}

bool strictly_inside(const Bounds3f& b, const Vec3f& p) {
  return p.x > b.lo.x && p.y > b.lo.y && p.z > b.lo.z && p.x < b.hi.x && p.y < b.hi.y && p.z < b.hi.z;
}

Vec3f portal_center(const BuildingPortal& p) { return (p.corners[0] + p.corners[1] + p.corners[2] + p.corners[3]) * 0.25f; }
Vec3f portal_normal(const BuildingPortal& p) {
  return normalize(cross(p.corners[1] - p.corners[0], p.corners[2] - p.corners[0]));
}

// The outer walls that may hold windows, as slabs of the block's outline: north (z low), south (z high),
// east (x high). Which one holds all three points, or -1.
int outer_wall_slab(const Bounds3f& box, const Vec3f& a, const Vec3f& b, const Vec3f& c) {
  const float e = 1e-4f;
  auto in = [&](int slab, const Vec3f& p) {
    switch (slab) {
      case 0: return p.z <= box.lo.z + kWallT + e;
      case 1: return p.z >= box.hi.z - kWallT - e;
      default: return p.x >= box.hi.x - kWallT - e;
    }
  };
  for (int s = 0; s < 3; ++s)
    if (in(s, a) && in(s, b) && in(s, c)) return s;
  return -1;
}

// A mesh's triangles as nine coordinates each, sorted; those lying in an outer wall's slab apart.
struct Triangles {
  std::vector<std::array<float, 9>> rest, outer;
};
Triangles triangles(const Mesh& m, const Bounds3f& box) {
  Triangles t;
  for (size_t i = 0; i + 2 < m.indices.size(); i += 3) {
    const Vec3f a = m.positions[m.indices[i]], b = m.positions[m.indices[i + 1]], c = m.positions[m.indices[i + 2]];
    const std::array<float, 9> tri{a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z};
    (outer_wall_slab(box, a, b, c) >= 0 ? t.outer : t.rest).push_back(tri);
  }
  std::sort(t.rest.begin(), t.rest.end());
  std::sort(t.outer.begin(), t.outer.end());
  return t;
}

bool same_light(const Light& a, const Light& b) {
  if (a.index() != b.index()) return false;
  if (const auto* p = std::get_if<PointLight>(&a)) {
    const auto& q = std::get<PointLight>(b);
    return p->position == q.position && p->intensity == q.intensity;
  }
  if (const auto* s = std::get_if<SpotLight>(&a)) {
    const auto& q = std::get<SpotLight>(b);
    return s->position == q.position && s->direction == q.direction && s->intensity == q.intensity &&
           s->cos_inner == q.cos_inner && s->cos_outer == q.cos_outer;
  }
  return false;  // the generator makes point and spot lights only (panels are emissive meshes)
}

// ---- The same building, holes in the outer walls apart ----

TEST(GenerateDaylight, OnlyTheOuterWallsChange) {
  const Building off = generate_building(building_preset("small"), kSeed);
  const Building on = generate_building(daylight_params("small"), kSeed);
  EXPECT_TRUE(off.portals.empty());
  EXPECT_FALSE(on.portals.empty());

  // Lights, cameras, paths, materials
  ASSERT_EQ(on.scene.lights.size(), off.scene.lights.size());
  for (size_t i = 0; i < off.scene.lights.size(); ++i) EXPECT_TRUE(same_light(on.scene.lights[i], off.scene.lights[i])) << "light " << i;
  EXPECT_EQ(on.panel_lights, off.panel_lights);
  EXPECT_EQ(on.light_count(), off.light_count());
  ASSERT_EQ(on.scene.cameras.size(), off.scene.cameras.size());
  for (size_t i = 0; i < off.scene.cameras.size(); ++i) {
    const CameraDesc &a = on.scene.cameras[i], &b = off.scene.cameras[i];
    EXPECT_TRUE(a.name == b.name && a.eye == b.eye && a.target == b.target && a.up == b.up && a.vfov_degrees == b.vfov_degrees)
        << "camera " << b.name;
  }
  ASSERT_EQ(on.scene.camera_paths.size(), off.scene.camera_paths.size());
  for (size_t i = 0; i < off.scene.camera_paths.size(); ++i) {
    const CameraPath &a = on.scene.camera_paths[i], &b = off.scene.camera_paths[i];
    ASSERT_EQ(a.keys.size(), b.keys.size()) << b.name;
    for (size_t k = 0; k < b.keys.size(); ++k)
      EXPECT_TRUE(a.keys[k].time == b.keys[k].time && a.keys[k].eye == b.keys[k].eye && a.keys[k].target == b.keys[k].target)
          << b.name << " key " << k;
  }
  ASSERT_EQ(on.scene.materials.size(), off.scene.materials.size());
  for (size_t i = 0; i < off.scene.materials.size(); ++i) {
    EXPECT_EQ(on.scene.materials[i].name, off.scene.materials[i].name);
    EXPECT_EQ(on.scene.materials[i].emission, off.scene.materials[i].emission) << off.scene.materials[i].name;
  }

  // Spaces: the same, plus outer_window on the windowed rooms
  ASSERT_EQ(on.spaces.size(), off.spaces.size());
  size_t windowed = 0;
  for (size_t i = 0; i < off.spaces.size(); ++i) {
    const Space &a = on.spaces[i], &b = off.spaces[i];
    EXPECT_TRUE(a.name == b.name && a.kind == b.kind && a.storey == b.storey && a.bounds.lo == b.bounds.lo &&
                a.bounds.hi == b.bounds.hi && a.door_closed == b.door_closed && a.window == b.window &&
                a.lights_off == b.lights_off && a.open_to == b.open_to)
        << b.name;
    EXPECT_FALSE(b.outer_window) << b.name;
    if (a.outer_window) {
      ++windowed;
      EXPECT_EQ(a.kind, SpaceKind::Room) << a.name;
    }
  }
  // small: 2 storeys x (3 north + 3 south rooms, the east end of both rows): every room is on an outer wall
  EXPECT_EQ(windowed, 12u);

  // Meshes: the same names and materials; the same triangles outside the outer walls' slabs; the slabs
  // themselves differ (the holes), and only in the wall meshes
  const Bounds3f box = block_bounds(off);
  ASSERT_EQ(on.scene.meshes.size(), off.scene.meshes.size());
  size_t changed = 0;
  for (size_t i = 0; i < off.scene.meshes.size(); ++i) {
    const Mesh &a = on.scene.meshes[i], &b = off.scene.meshes[i];
    ASSERT_EQ(a.name, b.name);
    EXPECT_EQ(a.material, b.material) << b.name;
    const Triangles ta = triangles(a, box), tb = triangles(b, box);
    EXPECT_TRUE(ta.rest == tb.rest) << "mesh '" << b.name << "' differs outside the outer walls: " << ta.rest.size()
                                    << " vs " << tb.rest.size() << " triangles there";
    if (ta.outer != tb.outer) {
      ++changed;
      EXPECT_NE(b.name.find(" wall"), std::string::npos) << "mesh '" << b.name << "' changed in the outer walls";
      EXPECT_GT(ta.outer.size(), tb.outer.size()) << "mesh '" << b.name << "': a wall with holes has more boxes";
    }
  }
  EXPECT_EQ(changed, 2u) << "the outer walls of both storeys' wall meshes";
}

TEST(GenerateDaylight, SameSeedSameBytesAndOffWritesNoKeys) {
  const fs::path a = temp_dir("gen-day-a") / "b.json", b = temp_dir("gen-day-b") / "b.json",
                 c = temp_dir("gen-day-c") / "b.json";
  const fs::path glb_a = write_building(generate_building(daylight_params("small"), kSeed), a);
  const fs::path glb_b = write_building(generate_building(daylight_params("small"), kSeed), b);
  const fs::path glb_c = write_building(generate_building(building_preset("small"), kSeed), c);
  ASSERT_GT(slurp(glb_a).size(), 1000u);
  EXPECT_TRUE(slurp(a) == slurp(b)) << "the .json differs between two runs with daylight";
  EXPECT_TRUE(slurp(glb_a) == slurp(glb_b)) << "the .glb differs between two runs with daylight";
  EXPECT_FALSE(slurp(glb_a) == slurp(glb_c)) << "daylight left the .glb as it was (no holes?)";
  const nlohmann::json off = nlohmann::json::parse(slurp(c));
  for (const char* key : {"sun", "environment", "portals"}) EXPECT_FALSE(off.contains(key)) << key << " without daylight";
}

// ---- The JSON keys ----

TEST(GenerateDaylight, JsonHoldsSunSkyAndPortals) {
  BuildingParams p = daylight_params("small");
  p.daylight.latitude = -33.87;
  p.daylight.longitude = 151.21;
  p.daylight.date = "2026-12-21";
  p.daylight.time = "15:30";
  p.daylight.utc_offset = 11;
  p.daylight.turbidity = 2.5;
  const Building b = generate_building(p, kSeed);
  const fs::path json = temp_dir("gen-day-json") / "b.json";
  write_building(b, json);
  const nlohmann::json j = nlohmann::json::parse(slurp(json));
  const nlohmann::json sun = {{"latitude", -33.87}, {"longitude", 151.21}, {"date", "2026-12-21"},
                              {"time", "15:30"},    {"utc_offset", 11},    {"angle", 0.53}};
  EXPECT_EQ(j.at("sun"), sun) << j.at("sun").dump();
  EXPECT_TRUE(j.at("sun").at("utc_offset").is_number_integer()) << "a whole offset reads as an integer";
  EXPECT_EQ(j.at("environment"), nlohmann::json({{"type", "sky"}, {"turbidity", 2.5}}));
  const nlohmann::json& portals = j.at("portals");
  ASSERT_TRUE(portals.is_array());
  ASSERT_EQ(portals.size(), b.portals.size());
  for (size_t i = 0; i < portals.size(); ++i) {
    ASSERT_EQ(portals[i].size(), 1u) << portals[i].dump();
    const nlohmann::json& corners = portals[i].at("corners");
    ASSERT_EQ(corners.size(), 4u);
    for (size_t k = 0; k < 4; ++k) {
      ASSERT_EQ(corners[k].size(), 3u);
      const Vec3f c(corners[k][0].get<float>(), corners[k][1].get<float>(), corners[k][2].get<float>());
      EXPECT_LT(length(c - b.portals[i].corners[k]), 1e-3f) << "portal " << i << " corner " << k;
    }
  }
  // The default values of the CLI, in the brief's form
  const fs::path d = temp_dir("gen-day-default") / "b.json";
  write_building(generate_building(daylight_params("small"), kSeed), d);
  const nlohmann::ordered_json dj = nlohmann::ordered_json::parse(slurp(d));
  EXPECT_EQ(dj.at("sun").dump(),
            R"({"latitude":37.87,"longitude":-122.26,"date":"2026-06-21","time":"10:00","utc_offset":-7,"angle":0.53})");
  EXPECT_EQ(dj.at("environment").dump(), R"({"type":"sky","turbidity":3})");
}

// ---- Portals ----

class DaylightPreset : public ::testing::TestWithParam<std::string> {};

TEST_P(DaylightPreset, PortalsAreInwardRectanglesInTheOuterWalls) {
  const Building b = generate_building(daylight_params(GetParam()), kSeed);
  const Bounds3f box = block_bounds(b);
  ASSERT_FALSE(b.portals.empty());
  for (size_t i = 0; i < b.portals.size(); ++i) {
    const BuildingPortal& p = b.portals[i];
    const auto& c = p.corners;
    SCOPED_TRACE(fmt::format("portal {}: {} {} {} {}", i, str(c[0]), str(c[1]), str(c[2]), str(c[3])));
    // A planar rectangle of positive area
    const Vec3f e1 = c[1] - c[0], e2 = c[3] - c[0];
    EXPECT_LT(length(c[0] + e1 + e2 - c[2]), 1e-4f) << "not a parallelogram";
    EXPECT_LT(std::abs(dot(e1, e2)), 1e-4f * length(e1) * length(e2)) << "corners not at right angles";
    EXPECT_GT(length(cross(e1, e2)), 0.1f) << "area";
    // In an outer wall's outer face, its normal horizontal
    EXPECT_EQ(outer_wall_slab(box, c[0], c[1], c[2]), outer_wall_slab(box, c[0], c[2], c[3]));
    const int slab = outer_wall_slab(box, c[0], c[1], c[2]);
    ASSERT_GE(slab, 0) << "not in the north, south or east wall";
    for (const Vec3f& q : c) {
      const float face = slab == 0 ? q.z - box.lo.z : slab == 1 ? box.hi.z - q.z : box.hi.x - q.x;
      EXPECT_NEAR(face, 0.0f, 1e-4f) << "corner " << str(q) << " is not on the outer face";
    }
    const Vec3f n = portal_normal(p), m = portal_center(p);
    EXPECT_NEAR(n.y, 0.0f, 1e-6f);
    // Counter-clockwise from inside: the normal points in. Just inside is in the block (in the wall),
    // through the wall is the portal's room, just outside is outside.
    EXPECT_TRUE(strictly_inside(box, m + n * 0.05f)) << "n " << str(n) << " does not point into the block";
    EXPECT_FALSE(box.contains(m - n * 0.05f)) << "n " << str(n);
    EXPECT_LT(space_containing(b.spaces, m + n * 0.05f), 0) << "a space reaches into the wall";
    EXPECT_EQ(space_containing(b.spaces, m + n * (kWallT + 0.05f)), int(p.space)) << "the room behind the window";
    ASSERT_LT(p.space, b.spaces.size());
    EXPECT_TRUE(b.spaces[p.space].outer_window) << b.spaces[p.space].name;
  }
}

// From the centre of each windowed room (at the height of the window's centre), the ray through a
// portal's centre leaves the block without hitting anything; aimed 0.25 m below the window's sill, it
// hits the wall (or what stands before it) at the latest in the outer face.
TEST_P(DaylightPreset, RaysThroughPortalCentresEscape) {
  const Building b = generate_building(daylight_params(GetParam()), kSeed);
  Scene scene = b.scene;
  finalize_scene(scene, false);
  const Accel accel(scene);
  const Bounds3f box = block_bounds(b);
  for (size_t i = 0; i < b.portals.size(); ++i) {
    const BuildingPortal& p = b.portals[i];
    const Space& room = b.spaces[p.space];
    const Vec3f m = portal_center(p);
    const Vec3f o(room.bounds.center().x, m.y, room.bounds.center().z);
    SCOPED_TRACE(fmt::format("portal {} of {}: from {} through {}", i, room.name, str(o), str(m)));
    ASSERT_TRUE(room.bounds.contains(o));
    Ray ray;
    ray.o = o;
    ray.d = normalize(m - o);
    const Hit hit = accel.intersect(ray);
    EXPECT_FALSE(hit.valid()) << "hits mesh '" << (hit.valid() ? scene.meshes[hit.mesh].name : "") << "' at "
                              << str(o + ray.d * hit.t);
    // The ray leaves the block through the portal's outer face
    const Vec3f n = portal_normal(p);
    const float t_face = dot(m - o, n) / dot(ray.d, n);
    EXPECT_FALSE(box.contains(o + ray.d * (t_face + 0.01f)));
    // Control: below the sill the wall is solid
    const float sill = std::min({p.corners[0].y, p.corners[1].y, p.corners[2].y, p.corners[3].y});
    Ray low;
    low.o = o;
    low.d = normalize(Vec3f(m.x, sill - 0.25f, m.z) - o);
    const Hit wall = accel.intersect(low);
    EXPECT_TRUE(wall.valid()) << "nothing below the window";
    if (wall.valid()) {
      EXPECT_LE(wall.t, length(Vec3f(m.x, sill - 0.25f, m.z) - o) + 1e-3f) << "the wall below the window has a hole";
    }
  }
}

TEST_P(DaylightPreset, OfficeCameraRoomHasAWindow) {
  const Building b = generate_building(daylight_params(GetParam()), kSeed);
  const CameraDesc& office = b.scene.cameras.at(b.scene.find_camera("office"));
  const int room = space_containing(b.spaces, office.eye);
  ASSERT_GE(room, 0) << str(office.eye);
  EXPECT_TRUE(b.spaces[size_t(room)].outer_window) << b.spaces[size_t(room)].name;
  size_t portals = 0;
  for (const BuildingPortal& p : b.portals)
    if (b.spaces[size_t(room)].bounds.contains(portal_center(p) + portal_normal(p) * (kWallT + 0.05f))) {
      ++portals;
      EXPECT_EQ(p.space, uint32_t(room));
    }
  EXPECT_GE(portals, 1u) << "no portal opens into the office camera's room " << b.spaces[size_t(room)].name;
  // Seen from the office camera, the window is ahead (the camera looks towards the outer wall)
  if (portals > 0) {
    const Vec3f view = normalize(office.target - office.eye);
    bool ahead = false;
    for (const BuildingPortal& p : b.portals)
      if (p.space == uint32_t(room)) ahead |= dot(normalize(portal_center(p) - office.eye), view) > 0.5f;
    EXPECT_TRUE(ahead) << "the office camera looks away from its window";
  }
}

std::string preset_name(const ::testing::TestParamInfo<std::string>& p) { return p.param; }
INSTANTIATE_TEST_SUITE_P(Presets, DaylightPreset, ::testing::Values("small", "erw10", "ellipse"), preset_name);

// ---- Bad parameters ----

TEST(GenerateDaylight, BadParametersAreUserErrors) {
  auto expect_rejected = [](const std::function<void(DaylightParams&)>& change, std::initializer_list<std::string> parts) {
    BuildingParams p = daylight_params("small");
    change(p.daylight);
    test::expect_user_error([&] { generate_building(p, kSeed); }, parts);
  };
  expect_rejected([](DaylightParams& d) { d.date = "2026-02-30"; }, {"2026-02-30", "date"});
  expect_rejected([](DaylightParams& d) { d.date = "2026-6-21"; }, {"2026-6-21"});
  expect_rejected([](DaylightParams& d) { d.time = "25:00"; }, {"25:00", "time"});
  expect_rejected([](DaylightParams& d) { d.latitude = 91; }, {"latitude"});
  expect_rejected([](DaylightParams& d) { d.turbidity = 0.5; }, {"turbidity"});
  BuildingParams hall = daylight_params("conference");
  test::expect_user_error([&] { generate_building(hall, kSeed); }, {"conference", "hall"});
  // Off, the fields are not looked at
  BuildingParams off = building_preset("small");
  off.daylight.date = "never";
  EXPECT_NO_THROW(generate_building(off, kSeed));
}

TEST(GenerateDaylight, DatesAndClockTimes) {
  for (const char* ok : {"2026-06-21", "2024-02-29", "2000-02-29", "1900-01-01", "2100-12-31"}) EXPECT_TRUE(is_date(ok)) << ok;
  for (const char* bad : {"2026-02-30", "2025-02-29", "1900-02-29", "2026-13-01", "2026-00-10", "2026-04-31", "1899-12-31",
                          "2026-06-21 ", "2026/06/21", "26-06-21", "", "2026-06-2x"})
    EXPECT_FALSE(is_date(bad)) << bad;
  for (const char* ok : {"00:00", "10:00", "23:59", "09:05"}) EXPECT_TRUE(is_clock_time(ok)) << ok;
  for (const char* bad : {"25:00", "24:00", "12:60", "9:00", "10:0", "10-00", "", "ab:cd"}) EXPECT_FALSE(is_clock_time(bad)) << bad;
}

}  // namespace
}  // namespace candela
