// `candela generate building` and rendering a generated building's walkthrough through the binary: the
// files it writes (the same bytes as the library with the default seed 1), --camera-path with
// --path-frame / --path-time, `info --camera`, and bad input (exit code 2, one line on stderr naming the
// problem, no output file left behind).
#include <gtest/gtest.h>

#include <algorithm>
#include <regex>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "film/image.h"
#include "generate/building.h"
#include "support/test_support.h"

namespace candela {
namespace {

namespace fs = std::filesystem;
using test::files_in;
using test::line_count;
using test::RunResult;
using test::slurp;
using test::temp_dir;

RunResult run(const std::string& args, const fs::path& dir) { return test::run_candela(args, dir); }

// A directory holding b.json + b.glb of the small preset, written by the binary.
fs::path small_building(const std::string& tag) {
  const fs::path dir = temp_dir(tag);
  const RunResult r = run("generate building --preset small -o b.json", dir);
  EXPECT_EQ(r.code, 0) << r.err;
  return dir;
}

void expect_one_line_error(const RunResult& r, const std::string& args, std::initializer_list<const char*> mentions) {
  EXPECT_EQ(r.code, 2) << args << "\nstderr: " << r.err;
  EXPECT_EQ(line_count(r.err), 1u) << args << "\nstderr: " << r.err;
  for (const char* m : mentions) EXPECT_NE(r.err.find(m), std::string::npos) << "'" << m << "' not in: " << r.err;
}

TEST(GenerateCli, WritesJsonAndGlbLikeTheLibrary) {
  const fs::path dir = temp_dir("gen-cli");
  const RunResult r = run("generate building --preset small -o b.json", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_TRUE(fs::exists(dir / "b.json")) << r.out;
  ASSERT_TRUE(fs::exists(dir / "b.glb")) << r.out;
  EXPECT_GT(fs::file_size(dir / "b.glb"), 1000u);
  EXPECT_NE(r.out.find("12 rooms"), std::string::npos) << r.out;
  // The default seed is 1: the binary's files are the library's, byte for byte.
  const fs::path lib = temp_dir("gen-cli-lib") / "b.json";
  const Building b = generate_building(building_preset("small"), 1);
  write_building(b, lib);
  EXPECT_TRUE(slurp(dir / "b.json") == slurp(lib)) << "b.json differs from write_building(small, seed 1)";
  EXPECT_TRUE(slurp(dir / "b.glb") == slurp(lib.parent_path() / "b.glb")) << "b.glb differs from write_building(small, seed 1)";
  EXPECT_NE(r.out.find(std::to_string(b.light_count()) + " lights"), std::string::npos) << r.out;
  // --seed changes the building
  const RunResult r2 = run("generate building --preset small --seed 2 -o c.json", dir);
  ASSERT_EQ(r2.code, 0) << r2.err;
  EXPECT_FALSE(slurp(dir / "c.glb") == slurp(dir / "b.glb")) << "--seed 2 gives the same .glb as seed 1";
}

// --daylight and its options: the library's files with the same DaylightParams, the summary line, and
// the options reaching the JSON.
TEST(GenerateCli, DaylightWritesTheLibrarysFiles) {
  const fs::path dir = temp_dir("gen-cli-day");
  const RunResult r = run("generate building --preset small --daylight -o d.json", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  BuildingParams p = building_preset("small");
  p.daylight.enabled = true;
  const Building b = generate_building(p, 1);
  const fs::path lib = temp_dir("gen-cli-day-lib") / "d.json";
  write_building(b, lib);
  EXPECT_TRUE(slurp(dir / "d.json") == slurp(lib)) << "d.json differs from write_building(small with daylight, seed 1)";
  EXPECT_TRUE(slurp(dir / "d.glb") == slurp(lib.parent_path() / "d.glb")) << "d.glb differs";
  EXPECT_NE(r.out.find(fmt::format("daylight: {} outer windows (portals) in 12 rooms", b.portals.size())), std::string::npos) << r.out;
  // Every option reaches the JSON
  const RunResult o = run("generate building --preset small --daylight --date 2026-12-21 --time 15:30 --latitude -33.87 "
                          "--longitude 151.21 --utc-offset 11 --turbidity 2.5 -o o.json", dir);
  ASSERT_EQ(o.code, 0) << o.err;
  const nlohmann::ordered_json j = nlohmann::ordered_json::parse(slurp(dir / "o.json"));
  EXPECT_EQ(j.at("sun").dump(), R"({"latitude":-33.87,"longitude":151.21,"date":"2026-12-21","time":"15:30","utc_offset":11,"angle":0.53})");
  EXPECT_EQ(j.at("environment").dump(), R"({"type":"sky","turbidity":2.5})");
  EXPECT_EQ(j.at("portals").size(), b.portals.size()) << "the portals do not depend on where and when the sun is";
  EXPECT_TRUE(slurp(dir / "o.glb") == slurp(dir / "d.glb")) << "the sun's options changed the geometry";
}

TEST(GenerateCli, DaylightBadOptions) {
  for (const auto& [args, mention] : std::vector<std::pair<std::string, std::string>>{
           {"--daylight --date 2026-02-30", "2026-02-30"},
           {"--daylight --date 21.06.2026", "21.06.2026"},
           {"--daylight --time 25:00", "25:00"},
           {"--daylight --time 10:60", "10:60"},
           {"--daylight --latitude 91", "--latitude"},
           {"--daylight --turbidity 0", "--turbidity"},
           {"--daylight --utc-offset nan", "--utc-offset"},
           {"--time 12:00", "--daylight"},
           {"--preset conference --daylight", "conference"}}) {
    const fs::path dir = temp_dir("gen-cli-day-bad");
    const std::string line = "generate building " + args + " -o b.json";
    const RunResult r = run(line, dir);
    expect_one_line_error(r, line, {mention.c_str()});
    EXPECT_TRUE(files_in(dir).empty()) << line << ": output left behind";
  }
}

TEST(GenerateCli, RendersAPathFrame) {
  const fs::path dir = small_building("gen-cli-frame");
  const RunResult r = run("render b.json --camera-path tour --path-frame 30 --spp 1 --resolution 32x24 -o x.png --no-progress", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_TRUE(fs::exists(dir / "x.png"));
  const Image img = read_image(dir / "x.png");
  EXPECT_EQ(img.width, 32);
  EXPECT_EQ(img.height, 24);
  // Frame 30 at the tour's 30 fps is 1 s in.
  EXPECT_NE(r.out.find("tour@1.000s"), std::string::npos) << r.out;
}

TEST(GenerateCli, PathTimeOutsideThePath) {
  const fs::path dir = small_building("gen-cli-time");
  const auto before = files_in(dir);
  const std::string args = "render b.json --camera-path tour --path-time 1e6 --spp 1 --resolution 16x12 -o x.png --no-progress";
  const RunResult r = run(args, dir);
  expect_one_line_error(r, args, {"tour"});
  EXPECT_EQ(files_in(dir), before) << "output left behind";
}

TEST(GenerateCli, UnknownCameraPathListsThePaths) {
  const fs::path dir = small_building("gen-cli-path");
  const auto before = files_in(dir);
  const std::string args = "render b.json --camera-path nope --spp 1 --resolution 16x12 -o x.png --no-progress";
  const RunResult r = run(args, dir);
  expect_one_line_error(r, args, {"nope", "tour", "corridor-walk"});
  EXPECT_EQ(files_in(dir), before) << "output left behind";
}

TEST(GenerateCli, UnknownPreset) {
  const fs::path dir = temp_dir("gen-cli-preset");
  const std::string args = "generate building --preset nope -o b.json";
  const RunResult r = run(args, dir);
  expect_one_line_error(r, args, {"nope"});
  EXPECT_TRUE(files_in(dir).empty()) << "output left behind";
}

TEST(GenerateCli, InfoCountsLightsUnoccludedFromACamera) {
  const fs::path dir = small_building("gen-cli-info");
  const RunResult r = run("info b.json --camera closed-office", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex("lights unoccluded from camera 'closed-office' ([0-9]+) of ([0-9]+)")))
      << r.out;
  const size_t seen = std::stoul(m[1].str()), all = std::stoul(m[2].str());
  EXPECT_EQ(all, generate_building(building_preset("small"), 1).light_count());
  EXPECT_GT(seen, 0u) << r.out;
  EXPECT_LT(seen * 4, all) << "a shut room sees a quarter of the building's lights or more: " << r.out;
  const RunResult bad = run("info b.json --camera attic", dir);
  expect_one_line_error(bad, "info b.json --camera attic", {"attic", "closed-office"});
}

}  // namespace
}  // namespace candela
