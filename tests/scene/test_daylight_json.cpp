// The JSON scene's daylight keys (docs/SCENE_FORMAT.md): a sun placed by date, time and latitude, the
// sky baked for it with its ground, environment maps with rotation and scale, maps with bad pixels
// refused, a sun below the horizon legal, and portals read as given. Deterministic (no sampling).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>

#include "core/error.h"
#include "film/image.h"
#include "scene/daylight.h"
#include "scene/loaders.h"
#include "scene/scene.h"
#include "scene/sky.h"
#include "support/test_support.h"

namespace candela {
namespace {

namespace fs = std::filesystem;

// A scene file of the Cornell box with the given top-level daylight keys, in a fresh directory.
fs::path scene_file(const std::string& tag, const std::string& keys) {
  const fs::path dir = test::temp_dir("daylight-json-" + tag);
  const fs::path p = dir / "s.json";
  std::ofstream(p) << R"({"include": [{"file": ")" << test::shared_scene("cornell-box/CornellBox-Original.obj").string()
                   << R"("}], )" << keys << "}";
  return p;
}

const DistantLight* sun_of(const Scene& s) {
  for (const Light& l : s.lights)
    if (const auto* d = std::get_if<DistantLight>(&l)) return d;
  return nullptr;
}

TEST(JsonDaylight, SunByDateIsTheSolarPositionWithTheSkysBeam) {
  const Scene s = load_scene(scene_file("date", R"("sun": {"latitude": 37.87, "longitude": -122.26, "date": "2026-06-21",
                                                         "time": "10:30", "utc_offset": -7},
                                                 "environment": {"type": "sky", "turbidity": 4})")
                                 .string());
  const DistantLight* sun = sun_of(s);
  ASSERT_NE(sun, nullptr);
  SunPlace place;
  place.latitude_deg = 37.87, place.longitude_deg = -122.26, place.year = 2026, place.month = 6, place.day = 21;
  place.local_hours = 10.5, place.utc_offset_hours = -7;
  EXPECT_NEAR(length(sun->direction - sun_direction(place)), 0.0f, 1e-6f);
  EXPECT_NEAR(sun->cos_max, std::cos(0.265 * kPiD / 180), 1e-7);
  const Vec3f beam = preetham_sun_irradiance_sky_units(SkyModel{sun->direction, 4.0f});
  EXPECT_NEAR(length(sun->irradiance - beam), 0.0f, 1e-4f * length(beam));
  EXPECT_GT(luminance(beam), 50.0f);  // a morning sun in summer: tens of thousands of lux / 683

  // The sky: 512 x 256, each upper texel Preetham's radiance at its centre, the lower half one ground
  ASSERT_EQ(s.environments.size(), 1u);
  const Environment& env = s.environments[0];
  ASSERT_EQ(env.width, 512);
  ASSERT_EQ(env.height, 256);
  const SkyModel sky{sun->direction, 4.0f};
  double e_sky = 0;
  for (int y = 0; y < 128; ++y) {
    const double s0 = std::sin(kPiD * y / 256), s1 = std::sin(kPiD * (y + 1) / 256);
    for (int x = 0; x < 512; x += 37) {
      const Vec3f w = environment_direction(env, (float(x) + 0.5f) / 512, (float(y) + 0.5f) / 256);
      const Vec3f expected = preetham_sky_radiance(sky, w);
      EXPECT_NEAR(length(env.texels[size_t(y * 512 + x)] - expected), 0.0f, 1e-5f * (1 + length(expected)));
    }
    for (int x = 0; x < 512; ++x)
      e_sky += double(luminance(env.texels[size_t(y * 512 + x)])) * 2 * kPiD / 512 * 0.5 * (s1 * s1 - s0 * s0);
  }
  const double ground = 0.2 / kPiD * (e_sky + double(luminance(sun->irradiance)) * double(sun->direction.y));
  for (int y = 128; y < 256; y += 9)
    EXPECT_NEAR(double(luminance(env.texels[size_t(y * 512 + 100)])), ground, 1e-3 * ground);
}

TEST(JsonDaylight, MapReadsWithRotationAndScale) {
  const fs::path p = scene_file("map", R"("environment": {"type": "map", "file": "sky.exr", "rotation": 90, "scale": 2})");
  Image img(8, 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 8; ++x) img.at(x, y) = Vec3f(float(x), float(y), 1.0f);
  write_image(p.parent_path() / "sky.exr", img);
  const Scene s = load_scene(p.string());
  ASSERT_EQ(s.environments.size(), 1u);
  const Environment& env = s.environments[0];
  EXPECT_EQ(env.width, 8);
  EXPECT_EQ(env.height, 4);
  EXPECT_NEAR(env.rotation, float(kPiD / 2), 1e-6f);
  EXPECT_EQ(env.scale, 2.0f);
  // Column u faces azimuth 2 pi (u - 1/2) + rotation from north towards east: with 90 degrees, the
  // map's centre column (u = 1/2: x = 4) faces east (+X), the horizon row below the zenith's (y = 1 or 2)
  const Vec3f east_above = normalize(Vec3f(1, 0.2f, 0));
  EXPECT_NEAR(length(environment_radiance(env, east_above) - Vec3f(4, 1, 1) * 2.0f), 0.0f, 1e-6f);
  EXPECT_NEAR(length(environment_radiance(env, Vec3f(0, 1, 0)) - Vec3f(float(environment_texel(env, Vec3f(0, 1, 0)) % 8), 0, 1) * 2.0f), 0.0f, 1e-6f);
}

TEST(JsonDaylight, MapWithANonFinitePixelIsRefused) {
  const fs::path p = scene_file("nan", R"("environment": {"type": "map", "file": "bad.pfm"})");
  // A 2 x 1 colour PFM (little-endian) whose second pixel's red is NaN
  std::ofstream pfm(p.parent_path() / "bad.pfm", std::ios::binary);
  pfm << "PF\n2 1\n-1.0\n";
  const float px[6] = {1, 1, 1, std::numeric_limits<float>::quiet_NaN(), 1, 1};
  pfm.write(reinterpret_cast<const char*>(px), sizeof(px));
  pfm.close();
  test::expect_user_error([&] { load_scene(p.string()); }, {"s.json: environment.file: ", "bad.pfm", "non-finite"});
}

TEST(JsonDaylight, SunBelowTheHorizonIsLegalAndDark) {
  const Scene s = load_scene(scene_file("night", R"("sun": {"latitude": 37.87, "longitude": -122.26, "date": "2026-12-21",
                                                          "time": "23:00", "utc_offset": -8},
                                                  "environment": {"type": "sky"})")
                                 .string());
  const DistantLight* sun = sun_of(s);
  ASSERT_NE(sun, nullptr);
  EXPECT_LT(sun->direction.y, -0.5f);
  EXPECT_TRUE(is_black(sun->irradiance));
  ASSERT_EQ(s.environments.size(), 1u);
  EXPECT_TRUE(is_black(environment_mean(s.environments[0])));  // past civil twilight: no sky, no ground
}

TEST(JsonDaylight, PortalsAreReadAsGiven) {
  const Scene s = load_scene(scene_file("portals", R"("portals": [{"corners": [[0, 0.9, 0], [2, 0.9, 0], [2, 2.1, 0], [0, 2.1, 0]]},
                                                               {"corners": [[3, 1, 1], [3, 1, 2], [3, 2, 2], [3, 2, 1]]}])")
                                 .string());
  ASSERT_EQ(s.portals.size(), 2u);
  EXPECT_NEAR(length(s.portals[0].corners[2] - Vec3f(2, 2.1f, 0)), 0.0f, 1e-6f);
  EXPECT_NEAR(length(s.portals[1].corners[3] - Vec3f(3, 2, 1)), 0.0f, 1e-6f);
}

// The time of day moves the sun and its sky exactly as loading the scene at that time does, and leaves
// a given irradiance as it is; scenes whose sun has a fixed direction have no time of day.
TEST(JsonDaylight, TimeOfDayMovesTheSunAndTheSkyAsLoadingAtThatTime) {
  auto keys = [](const char* time, const char* irradiance) {
    return std::string(R"("sun": {"latitude": 37.87, "longitude": -122.26, "date": "2026-03-20", "time": ")") + time +
           R"(", "utc_offset": -7)" + irradiance + R"(}, "environment": {"type": "sky", "resolution": 64, "ground_albedo": 0.3})";
  };
  auto sun = [](const Scene& sc) -> const DistantLight& { return std::get<DistantLight>(sc.lights[sc.daylight->sun]); };
  for (const char* irradiance : {"", R"(, "irradiance": [5, 4, 3])"}) {
    Scene moved = load_scene(scene_file("tod-10", keys("10:00", irradiance)).string());
    const Scene at16 = load_scene(scene_file("tod-16", keys("16:15", irradiance)).string());
    ASSERT_TRUE(moved.daylight.has_value());
    ASSERT_LT(moved.daylight->sun, moved.lights.size());
    ASSERT_TRUE(std::holds_alternative<DistantLight>(moved.lights[moved.daylight->sun]));
    ASSERT_TRUE(at16.daylight.has_value());
    EXPECT_EQ(moved.daylight->irradiance_from_sky, std::string(irradiance).empty());
    const Vec3f before = sun(moved).direction;
    ASSERT_EQ(set_time_of_day(moved, 16.25), "");
    EXPECT_GT(length(sun(moved).direction - before), 0.5f) << "the sun did not move";
    EXPECT_EQ(sun(moved).direction, sun(at16).direction);
    EXPECT_EQ(sun(moved).irradiance, sun(at16).irradiance);
    const Environment &a = moved.environments[0], &b = at16.environments[0];
    ASSERT_EQ(a.texels.size(), b.texels.size());
    size_t differ = 0;
    for (size_t i = 0; i < a.texels.size(); ++i) differ += a.texels[i] == b.texels[i] ? 0 : 1;
    EXPECT_EQ(differ, 0u) << "the sky is not the one baked at 16:15";
    for (uint32_t i = 0; i < a.texels.size(); i += 97) EXPECT_EQ(a.distribution.pmf(i), b.distribution.pmf(i)) << i;
  }
  Scene fixed = load_scene(scene_file("tod-fixed", R"("sun": {"direction": [1, 2, 0]})").string());
  EXPECT_FALSE(fixed.daylight.has_value());
  EXPECT_NE(set_time_of_day(fixed, 12).find("not placed by date"), std::string::npos);
  Scene dated = load_scene(scene_file("tod-bad", keys("12:00", "")).string());
  EXPECT_NE(set_time_of_day(dated, 25).find("outside [0, 24]"), std::string::npos);
  EXPECT_EQ(clock_text(16.25), "16:15");
  EXPECT_EQ(parse_clock("16:15"), 16.25);
  EXPECT_FALSE(parse_clock("16:75").has_value());
}

}  // namespace
}  // namespace candela
