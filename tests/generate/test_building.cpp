// The procedural building generator (src/generate/building.h), through the files it writes: every preset
// is generated with seed 1, written with write_building and loaded back with load_scene, and the loaded
// scene is checked against what the generator promises (docs/BUILDINGS.md): the same files for the same
// seed, the presets' triangle and light counts, every light and camera inside the building's spaces, walks
// that never pass through geometry, and occlusion like a building's (a room with its door shut sees its own
// lights only). The soda preset (~3.9M triangles) is exercised by two tests only, to keep the suite fast.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <queue>
#include <set>
#include <utility>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include "accel/accel.h"
#include "apps/candela/cli_common.h"
#include "core/error.h"
#include "generate/building.h"
#include "render/renderer.h"
#include "render/visibility.h"
#include "scene/loaders.h"
#include "support/test_support.h"

namespace candela {
namespace {

namespace fs = std::filesystem;
using test::slurp;
using test::temp_dir;

constexpr uint64_t kSeed = 1;  // the CLI's default seed: the presets' promises are made for it

// ---- Helpers ----

// A preset generated, written and loaded back.
struct Generated {
  Building building;
  fs::path json;  // where it was written (removed once loaded)
  Scene scene;    // load_scene(json): finalized
};

Generated generate_and_load(const std::string& preset, uint64_t seed = kSeed) {
  Generated g;
  g.building = generate_building(building_preset(preset), seed);
  g.json = temp_dir("gen-" + preset) / (preset + ".json");
  write_building(g.building, g.json);
  g.scene = load_scene(g.json.string());
  fs::remove_all(g.json.parent_path());  // soda's .glb is ~80 MB; the loaded scene is all the tests need
  return g;
}

// One per preset and process (each test runs in its own process under ctest; the cache helps when the
// executable runs them all).
const Generated& generated(const std::string& preset) {
  static std::map<std::string, std::unique_ptr<Generated>> cache;
  auto& slot = cache[preset];
  if (!slot) slot = std::make_unique<Generated>(generate_and_load(preset));
  return *slot;
}

std::string str(const Vec3f& v) { return fmt::format("({:.3f}, {:.3f}, {:.3f})", v.x, v.y, v.z); }

// Where a light is: point and spot lights their position, area lights the mean of their triangles'
// centroids.
Vec3f light_point(const Scene& s, const Light& l) {
  if (const auto* p = std::get_if<PointLight>(&l)) return p->position;
  if (const auto* sp = std::get_if<SpotLight>(&l)) return sp->position;
  const auto& a = std::get<AreaLight>(l);
  const Mesh& m = s.meshes[a.mesh];
  Vec3f sum(0.0f);
  for (uint32_t k = 0; k < a.count; ++k) {
    const uint32_t tri = s.area_triangles[a.first + k];
    sum += (triangle_vertex(m, tri, 0) + triangle_vertex(m, tri, 1) + triangle_vertex(m, tri, 2)) / 3.0f;
  }
  return a.count ? sum / float(a.count) : Vec3f(kInfinity);
}

std::string describe_light(const Scene& s, size_t i) {
  const Light& l = s.lights[i];
  const char* kind = std::holds_alternative<PointLight>(l) ? "point" : std::holds_alternative<SpotLight>(l) ? "spot" : "area";
  std::string mesh;
  if (const auto* a = std::get_if<AreaLight>(&l)) mesh = fmt::format(" of mesh '{}'", s.meshes[a->mesh].name);
  return fmt::format("light {} ({}{}) at {}", i, kind, mesh, str(light_point(s, l)));
}

std::string space_label(const std::vector<Space>& spaces, int i) {
  if (i < 0) return "no space";
  const Space& s = spaces[size_t(i)];
  return fmt::format("space '{}' ({}, storey {})", s.name, space_kind_name(s.kind), s.storey);
}

size_t count_kind(const std::vector<Space>& spaces, SpaceKind kind) {
  return size_t(std::count_if(spaces.begin(), spaces.end(), [&](const Space& s) { return s.kind == kind; }));
}

// Storeys with at least one space (the stair tower, storey -1, spans them all and is not one).
size_t storey_count(const std::vector<Space>& spaces) {
  std::set<int> storeys;
  for (const Space& s : spaces)
    if (s.storey >= 0) storeys.insert(s.storey);
  return storeys.size();
}

// Spaces within `max_steps` doorways/windows/junctions of `from` (breadth first through open_to).
std::vector<int> graph_distances(const std::vector<Space>& spaces, size_t from) {
  std::vector<int> dist(spaces.size(), -1);
  std::queue<size_t> q;
  dist[from] = 0;
  q.push(from);
  while (!q.empty()) {
    const size_t a = q.front();
    q.pop();
    for (uint32_t b : spaces[a].open_to) {
      if (b >= spaces.size()) continue;  // checked by SpacesAreConsistent
      if (dist[b] < 0) dist[b] = dist[a] + 1, q.push(b);
    }
  }
  return dist;
}

// The lights the point p sees (unoccluded_lights == 1), with the space each lies in.
struct Visible {
  size_t light;
  int space;
};
std::vector<Visible> visible_lights(const Generated& g, const Accel& accel, const Vec3f& p) {
  const std::vector<uint8_t> seen = unoccluded_lights(g.scene, accel, p);
  EXPECT_EQ(seen.size(), g.scene.lights.size());
  std::vector<Visible> out;
  for (size_t i = 0; i < seen.size(); ++i)
    if (seen[i]) out.push_back({i, space_containing(g.building.spaces, light_point(g.scene, g.scene.lights[i]), 0.0f)});
  return out;
}

// From p inside the shut room `room` (door closed, no window): every light seen lies in the room; when
// the room's lights are on, at least one is seen. `what` names p in messages.
void expect_sees_own_lights_only(const Generated& g, const Accel& accel, size_t room, const Vec3f& p,
                                 const std::string& what) {
  const Space& r = g.building.spaces[room];
  ASSERT_TRUE(r.door_closed && !r.window) << what << ": " << r.name << " is not shut";
  ASSERT_TRUE(r.bounds.contains(p)) << what << ": " << str(p) << " is not inside " << r.name;
  size_t own = 0;
  std::string strays;
  for (const Visible& v : visible_lights(g, accel, p)) {
    if (r.bounds.contains(light_point(g.scene, g.scene.lights[v.light]))) {
      ++own;
    } else {
      strays += "\n  " + describe_light(g.scene, v.light) + " in " + space_label(g.building.spaces, v.space);
    }
  }
  EXPECT_TRUE(strays.empty()) << what << " (in the shut room " << r.name << ", eye " << str(p)
                              << ") sees lights outside the room:" << strays;
  if (!r.lights_off) {
    EXPECT_GT(own, 0u) << what << " (in the lit room " << r.name << ") sees none of its own lights";
  }
}

// A point 1.6 m above the centre of a space's floor.
Vec3f eye_point(const Space& s) { return {s.bounds.center().x, s.bounds.lo.y + 1.6f, s.bounds.center().z}; }

// ---- Checks shared by the per-preset tests and the soda test ----

void check_counts(const Generated& g) {
  const Building& b = g.building;
  EXPECT_EQ(g.scene.triangle_count(), b.triangle_count())
      << "triangles of the loaded scene vs Building::triangle_count() (finalize_scene drops degenerate ones)";
  EXPECT_EQ(g.scene.lights.size(), b.light_count()) << "lights of the loaded scene vs Building::light_count()";
  const LightCounts lc = count_lights(g.scene);
  EXPECT_EQ(lc.area, b.panel_lights) << "one area light per lit ceiling panel";
  EXPECT_EQ(lc.point + lc.spot, b.scene.lights.size()) << "point and spot lights survive the .glb";
  // finalize_scene appends the area lights after the point and spot lights.
  size_t first_area = g.scene.lights.size();
  for (size_t i = 0; i < g.scene.lights.size(); ++i)
    if (std::holds_alternative<AreaLight>(g.scene.lights[i])) {
      first_area = std::min(first_area, i);
    } else {
      EXPECT_LT(i, first_area) << describe_light(g.scene, i) << " comes after an area light";
    }
  EXPECT_EQ(g.scene.cameras.size(), b.scene.cameras.size()) << "named cameras survive the .glb";
  EXPECT_EQ(g.scene.camera_paths.size(), b.scene.camera_paths.size()) << "camera paths survive the .json";
}

void check_promises(const Generated& g) {
  const std::string& preset = g.building.params.preset;
  const std::vector<Space>& spaces = g.building.spaces;
  const double tris = double(g.scene.triangle_count()), lights = double(g.scene.lights.size());
  const size_t storeys = storey_count(spaces), rooms = count_kind(spaces, SpaceKind::Room);
  SCOPED_TRACE(fmt::format("preset {}: {} triangles, {} lights, {} storeys, {} rooms", preset, tris, lights, storeys, rooms));
  if (!g.building.params.hall) {
    EXPECT_EQ(storeys, size_t(g.building.params.storeys)) << "storeys in `spaces` vs the parameters";
  }
  if (preset == "small") {
    EXPECT_EQ(storeys, 2u);
    EXPECT_EQ(rooms, 12u);
    EXPECT_GE(lights, 100);
  } else if (preset == "erw10") {
    EXPECT_EQ(storeys, 1u);
    EXPECT_EQ(rooms, 10u);
    EXPECT_NEAR(tris, 80000, 0.15 * 80000) << "about 80k triangles";
    EXPECT_NEAR(lights, 100, 0.10 * 100) << "about 100 lights";
  } else if (preset == "ellipse") {
    EXPECT_NEAR(tris, 19000, 0.15 * 19000) << "about 19k triangles";
    EXPECT_NEAR(lights, 1164, 0.05 * 1164) << "about 1,164 lights";
  } else if (preset == "conference") {
    EXPECT_EQ(count_kind(spaces, SpaceKind::Hall), 1u) << "one hall";
    EXPECT_EQ(lights, 202) << "exactly 202 lights";
  } else if (preset == "soda") {
    EXPECT_EQ(storeys, 7u);
    EXPECT_GE(tris, 2.5e6);
    EXPECT_GE(lights, 23256);
  } else {
    ADD_FAILURE() << "no promises known for preset " << preset;
  }
}

// Space bookkeeping: non-empty bounds, symmetric open_to within range, kinds by preset.
void check_spaces(const Generated& g) {
  const std::vector<Space>& spaces = g.building.spaces;
  ASSERT_FALSE(spaces.empty());
  std::set<std::string> names;
  for (size_t i = 0; i < spaces.size(); ++i) {
    const Space& s = spaces[i];
    EXPECT_TRUE(names.insert(s.name).second) << "two spaces named " << s.name;
    EXPECT_FALSE(s.bounds.empty()) << s.name;
    EXPECT_GE(s.storey, -1) << s.name;
    EXPECT_EQ(s.storey == -1, s.kind == SpaceKind::Stairs) << s.name << ": storey -1 is the stair tower's";
    for (uint32_t j : s.open_to) {
      ASSERT_LT(j, spaces.size()) << s.name;
      EXPECT_NE(j, i) << s.name << " opens to itself";
      const auto& back = spaces[j].open_to;
      EXPECT_NE(std::find(back.begin(), back.end(), uint32_t(i)), back.end())
          << s.name << " opens to " << spaces[j].name << " but not the other way round";
    }
    if (s.kind == SpaceKind::Room) {
      EXPECT_EQ(s.open_to.empty(), s.door_closed && !s.window)
          << s.name << ": a room is joined to its corridor exactly when its door is open or it has a window";
    }
  }
  if (g.building.params.hall) {
    EXPECT_EQ(spaces.size(), 1u);
  } else {
    EXPECT_EQ(count_kind(spaces, SpaceKind::Stairs), g.building.params.storeys > 1 ? 1u : 0u);
    EXPECT_EQ(count_kind(spaces, SpaceKind::Lobby), size_t(g.building.params.storeys));
    EXPECT_EQ(count_kind(spaces, SpaceKind::Corridor), size_t(g.building.params.storeys * g.building.params.wings));
    EXPECT_EQ(count_kind(spaces, SpaceKind::Room),
              size_t(g.building.params.storeys * g.building.params.wings * 2 * g.building.params.rooms_per_side));
  }
}

void check_lights_inside(const Generated& g) {
  std::string outside;
  size_t n_outside = 0;
  for (size_t i = 0; i < g.scene.lights.size(); ++i)
    if (space_containing(g.building.spaces, light_point(g.scene, g.scene.lights[i]), 0.0f) < 0)
      if (++n_outside <= 10) outside += "\n  " + describe_light(g.scene, i);
  EXPECT_EQ(n_outside, 0u) << "lights outside every space (first 10):" << outside;
}

void check_cameras_inside(const Generated& g) {
  ASSERT_FALSE(g.scene.cameras.empty());
  for (const CameraDesc& c : g.scene.cameras) {
    const int s = space_containing(g.building.spaces, c.eye, 0.0f);
    EXPECT_GE(s, 0) << "camera '" << c.name << "' eye " << str(c.eye) << " is in no space";
    if (s >= 0) {
      const SpaceKind k = g.building.spaces[size_t(s)].kind;
      EXPECT_TRUE(k == SpaceKind::Room || k == SpaceKind::Corridor || k == SpaceKind::Lobby || k == SpaceKind::Stairs ||
                  k == SpaceKind::Hall)
          << "camera '" << c.name << "' is in " << space_label(g.building.spaces, s);
    }
  }
}

// Every path: each key's eye inside a space, and the eye's walk, sampled every 0.05 s, never blocked.
void check_paths(const Generated& g, const Accel& accel) {
  ASSERT_FALSE(g.scene.camera_paths.empty());
  for (const CameraPath& path : g.scene.camera_paths) {
    ASSERT_FALSE(path.keys.empty()) << path.name;
    for (size_t k = 0; k < path.keys.size(); ++k)
      EXPECT_GE(space_containing(g.building.spaces, path.keys[k].eye, 0.0f), 0)
          << "path '" << path.name << "' key " << k << " eye " << str(path.keys[k].eye) << " is in no space";
    const float t0 = path.keys.front().time, t1 = path.keys.back().time;
    std::vector<float> times;
    for (int i = 0; t0 + 0.05f * float(i) < t1; ++i) times.push_back(t0 + 0.05f * float(i));
    times.push_back(t1);
    EXPECT_GE(times.size(), 2u) << path.name << " lasts " << path.duration() << " s";
    size_t blocked = 0;
    std::string where;
    for (size_t i = 1; i < times.size(); ++i) {
      const Vec3f a = path.at(times[i - 1]).eye, b = path.at(times[i]).eye;
      if (length_squared(b - a) == 0) continue;
      if (accel.occluded(segment_ray(a, Vec3f(0.0f), b, Vec3f(0.0f))))
        if (++blocked <= 5)
          where += fmt::format("\n  {:.2f} s -> {:.2f} s: {} -> {} ({} -> {})", times[i - 1], times[i], str(a), str(b),
                               space_label(g.building.spaces, space_containing(g.building.spaces, a, 0.05f)),
                               space_label(g.building.spaces, space_containing(g.building.spaces, b, 0.05f)));
    }
    EXPECT_EQ(blocked, 0u) << "path '" << path.name << "' walks through geometry (first 5):" << where;
  }
}

// Mean of the pixels' channel averages and its standard error (pixels are independent).
std::pair<double, double> mean_and_stderr(const Image& img) {
  double s = 0, s2 = 0;
  for (const Vec3f& p : img.pixels) {
    const double v = double(average(p));
    s += v;
    s2 += v * v;
  }
  const double n = double(img.pixels.size()), m = s / n;
  return {m, std::sqrt(std::max(0.0, s2 / n - m * m) / n)};
}

// The preset's first camera (a lit room, check_cameras_inside) rendered as `candela render` renders it
// by default: the CLI's light sampler (the light cache, kCliLightSampler, with its learning pass).
// Every pixel finite and none dropped, most pixels lit, and the image mean agrees with the power
// sampler's (an independent estimator of the same image: independent seeds, paired per-pixel
// differences, two-sided z-test at 4.5 sigma: false-positive rate about 7e-6 per preset, normal
// approximation).
void check_renders(const Scene& scene) {
  RenderOptions o;
  o.width = 48;
  o.height = 36;
  o.spp = 32;
  o.max_depth = 3;
  o.seed = 1;
  o.threads = 2;
  o.light_sampler = kCliLightSampler;
  const RenderResult r = render(scene, o);
  EXPECT_EQ(r.light_sampler, "cache");
  const Image img = r.image();
  ASSERT_EQ(img.width, 48);
  ASSERT_EQ(img.height, 36);
  size_t bad = 0, lit = 0;
  for (const Vec3f& p : img.pixels) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) ++bad;
    else if (average(p) > 1e-4f) ++lit;
  }
  EXPECT_EQ(bad, 0u) << "non-finite pixels from camera '" << r.camera << "'";
  EXPECT_EQ(r.counters.nonfinite, 0u) << "dropped samples from camera '" << r.camera << "'";
  EXPECT_GT(lit, img.pixels.size() / 2) << "camera '" << r.camera << "' should look into a lit room";

  o.light_sampler = LightSamplerKind::Power;
  o.seed = 2;
  o.spp = 96;  // power sampling wastes most shadow rays on lights behind walls: more samples, similar noise
  const Image other = render(scene, o).image();
  Image d = img;
  for (size_t i = 0; i < d.pixels.size(); ++i) d.pixels[i] = img.pixels[i] - other.pixels[i];
  const auto [mean, se] = mean_and_stderr(img);
  const auto [diff, se_diff] = mean_and_stderr(d);
  EXPECT_GT(mean, 0.01) << "camera '" << r.camera << "'";
  EXPECT_NEAR(diff, 0.0, 4.5 * se_diff) << "camera '" << r.camera << "': cache mean " << mean << " +- " << se
                                        << ", power mean " << mean_and_stderr(other).first;
  // The comparison has power: a bias of 15% of the image would fail it.
  EXPECT_LT(4.5 * se_diff, 0.15 * mean) << "camera '" << r.camera << "'";
}

std::string preset_name(const ::testing::TestParamInfo<std::string>& p) { return p.param; }

// ---- Presets and parameters ----

TEST(GenerateBuildingPresets, NamesAndUnknownPreset) {
  EXPECT_EQ(building_presets(), (std::vector<std::string>{"small", "erw10", "ellipse", "conference", "soda"}));
  for (const std::string& name : building_presets()) EXPECT_EQ(building_preset(name).preset, name);
  try {
    building_preset("nope");
    ADD_FAILURE() << "no UserError for an unknown preset";
  } catch (const UserError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("nope"), std::string::npos) << what;
    for (const std::string& name : building_presets()) EXPECT_NE(what.find(name), std::string::npos) << what;
  }
}

TEST(GenerateBuildingPresets, ParametersOutOfRangeAreUserErrors) {
  auto expect_rejected = [](BuildingParams p, const std::string& what) {
    EXPECT_THROW(generate_building(p, kSeed), UserError) << what;
  };
  BuildingParams p = building_preset("small");
  p.storeys = 0;
  expect_rejected(p, "0 storeys");
  p = building_preset("small");
  p.rooms_per_side = 0;
  expect_rejected(p, "0 rooms per side");
  p = building_preset("small");
  p.room_width = 1.0f;
  expect_rejected(p, "1 m wide rooms");
  p = building_preset("small");
  p.storey_height = 2.0f;
  expect_rejected(p, "2 m storeys");
}

TEST(GenerateBuildingPresets, SpaceContaining) {
  std::vector<Space> spaces(2);
  spaces[0].bounds = {{0, 0, 0}, {1, 1, 1}};
  spaces[1].bounds = {{2, 0, 0}, {3, 1, 1}};
  EXPECT_EQ(space_containing(spaces, {0.5f, 0.5f, 0.5f}), 0);
  EXPECT_EQ(space_containing(spaces, {2.5f, 0.5f, 0.5f}), 1);
  EXPECT_EQ(space_containing(spaces, {1.5f, 0.5f, 0.5f}), -1);
  EXPECT_EQ(space_containing(spaces, {1.05f, 0.5f, 0.5f}, 0.1f), 0);
  EXPECT_EQ(space_containing(spaces, {1.05f, 0.5f, 0.5f}, 0.0f), -1);
}

// ---- Determinism ----

class GenerateDeterminism : public ::testing::TestWithParam<std::string> {};

TEST_P(GenerateDeterminism, SameSeedSameBytesOtherSeedOtherGlb) {
  const std::string preset = GetParam();
  const fs::path a = temp_dir("gen-det-a") / "b.json", b = temp_dir("gen-det-b") / "b.json",
                 c = temp_dir("gen-det-c") / "b.json";
  const fs::path glb_a = write_building(generate_building(building_preset(preset), kSeed), a);
  const fs::path glb_b = write_building(generate_building(building_preset(preset), kSeed), b);
  const fs::path glb_c = write_building(generate_building(building_preset(preset), kSeed + 1), c);
  EXPECT_EQ(glb_a, a.parent_path() / "b.glb") << "the .glb goes beside the .json with the same stem";
  const std::string ja = slurp(a), ga = slurp(glb_a);
  ASSERT_FALSE(ja.empty());
  ASSERT_GT(ga.size(), 1000u);
  EXPECT_TRUE(ja == slurp(b)) << preset << ": the .json differs between two runs with seed " << kSeed;
  EXPECT_TRUE(ga == slurp(glb_b)) << preset << ": the .glb differs between two runs with seed " << kSeed;
  EXPECT_FALSE(ga == slurp(glb_c)) << preset << ": seeds " << kSeed << " and " << kSeed + 1 << " give the same .glb";
  // The .json refers to the .glb by its file name, so the pair can be moved.
  EXPECT_NE(ja.find("\"b.glb\""), std::string::npos) << ja.substr(0, 300);
  EXPECT_EQ(ja.find(a.parent_path().string()), std::string::npos) << "absolute path in the .json";
}

INSTANTIATE_TEST_SUITE_P(Presets, GenerateDeterminism, ::testing::Values("small", "erw10", "ellipse", "conference"),
                         preset_name);

// ---- Per preset (soda: GenerateSoda below) ----

class GeneratedPreset : public ::testing::TestWithParam<std::string> {};

TEST_P(GeneratedPreset, CountsMatchAndPromisesHold) {
  const Generated& g = generated(GetParam());
  check_counts(g);
  check_promises(g);
  check_spaces(g);
}

TEST_P(GeneratedPreset, LightsAndCamerasInsideWalksUnblocked) {
  const Generated& g = generated(GetParam());
  check_lights_inside(g);
  check_cameras_inside(g);
  const Accel accel(g.scene);
  check_paths(g, accel);
}

TEST_P(GeneratedPreset, Renders) { check_renders(generated(GetParam()).scene); }

INSTANTIATE_TEST_SUITE_P(Presets, GeneratedPreset, ::testing::Values("small", "erw10", "ellipse", "conference"),
                         preset_name);

// ---- Occlusion: the small preset ----

TEST(GenerateOcclusion, ClosedOfficeCameraSeesOnlyItsRoom) {
  const Generated& g = generated("small");
  const Accel accel(g.scene);
  const CameraDesc& cam = g.scene.cameras.at(g.scene.find_camera("closed-office"));
  const int room = space_containing(g.building.spaces, cam.eye, 0.0f);
  ASSERT_GE(room, 0) << "closed-office eye " << str(cam.eye);
  ASSERT_EQ(g.building.spaces[size_t(room)].kind, SpaceKind::Room) << space_label(g.building.spaces, room);
  EXPECT_FALSE(g.building.spaces[size_t(room)].lights_off) << "the closed-office room is lit";
  expect_sees_own_lights_only(g, accel, size_t(room), cam.eye, "camera 'closed-office'");
}

TEST(GenerateOcclusion, ShutGroundFloorRoomsSeeOnlyTheirLights) {
  const Generated& g = generated("small");
  const Accel accel(g.scene);
  size_t shut = 0;
  for (size_t i = 0; i < g.building.spaces.size(); ++i) {
    const Space& s = g.building.spaces[i];
    if (s.kind != SpaceKind::Room || s.storey != 0 || !s.door_closed || s.window) continue;
    ++shut;
    expect_sees_own_lights_only(g, accel, i, eye_point(s), "the point 1.6 m above the floor centre of " + s.name);
  }
  EXPECT_GE(shut, 1u) << "the small preset has no shut room on storey 0 (closed-office should be one)";
}

TEST(GenerateOcclusion, OpenGroundFloorRoomsSeeOnlyNearbyLights) {
  const Generated& g = generated("small");
  const std::vector<Space>& spaces = g.building.spaces;
  const Accel accel(g.scene);
  size_t open = 0;
  for (size_t i = 0; i < spaces.size(); ++i) {
    const Space& s = spaces[i];
    if (s.kind != SpaceKind::Room || s.storey != 0 || (s.door_closed && !s.window)) continue;
    ++open;
    const Vec3f p = eye_point(s);
    const std::vector<int> dist = graph_distances(spaces, i);
    std::string far, other_storey;
    size_t seen = 0;
    for (const Visible& v : visible_lights(g, accel, p)) {
      ++seen;
      const std::string what = "\n  " + describe_light(g.scene, v.light) + " in " + space_label(spaces, v.space);
      if (v.space < 0 || dist[size_t(v.space)] < 0 || dist[size_t(v.space)] > 3)
        far += what + (v.space >= 0 ? fmt::format(" (graph distance {})", dist[size_t(v.space)]) : "");
      if (v.space < 0 || (spaces[size_t(v.space)].storey != s.storey && spaces[size_t(v.space)].storey != -1))
        other_storey += what;
    }
    EXPECT_GT(seen, 0u) << s.name << " (open) sees no light at all from " << str(p);
    EXPECT_TRUE(far.empty()) << "from " << str(p) << " in the open room " << s.name
                             << ", lights more than 3 openings away (or in no space) are visible:" << far;
    EXPECT_TRUE(other_storey.empty()) << "from " << str(p) << " in " << s.name
                                      << ", lights on another storey (not the stair tower) are visible:" << other_storey;
  }
  EXPECT_GE(open, 1u) << "the small preset has no open room on storey 0 (office should be one)";
}

// ---- Soda: ~3.9M triangles, 24k lights; the only two tests that build it ----

TEST(GenerateSoda, CountsPromisesInsideWalksAndRenders) {
  const Generated& g = generated("soda");
  check_counts(g);
  check_promises(g);
  check_spaces(g);
  check_lights_inside(g);
  check_cameras_inside(g);
  {
    const Accel accel(g.scene);
    check_paths(g, accel);
  }
  check_renders(g.scene);
}

TEST(GenerateSoda, OfficeSeesFewLightsClosedOfficeOnlyItsOwn) {
  const Generated& g = generated("soda");
  const Accel accel(g.scene);
  const CameraDesc& office = g.scene.cameras.at(g.scene.find_camera("office"));
  const size_t seen = visible_lights(g, accel, office.eye).size(), all = g.scene.lights.size();
  EXPECT_GT(seen, 0u) << "the office camera sees no light";
  EXPECT_LT(double(seen), 0.01 * double(all)) << "the office camera sees " << seen << " of " << all << " lights";

  const CameraDesc& closed = g.scene.cameras.at(g.scene.find_camera("closed-office"));
  const int room = space_containing(g.building.spaces, closed.eye, 0.0f);
  ASSERT_GE(room, 0) << "closed-office eye " << str(closed.eye);
  expect_sees_own_lights_only(g, accel, size_t(room), closed.eye, "camera 'closed-office'");
}

}  // namespace
}  // namespace candela
