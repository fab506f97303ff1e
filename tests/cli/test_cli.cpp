// End-to-end tests of the candela executable: renders, compare, info, --help, every kind of bad input
// (one line on stderr, exit code 2, no output file), and Ctrl-C writing what was rendered.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "film/image.h"
#include "support/test_support.h"

namespace candela {
namespace {

namespace fs = std::filesystem;
using test::files_in;

using test::line_count;
using test::RunResult;
using test::slurp;
RunResult run(const std::string& args, const fs::path& dir) { return test::run_candela(args, dir); }

TEST(Cli, RenderWritesImagesStatsAndSummary) {
  fs::path dir = test::temp_dir("cli-render");
  RunResult r = run("render builtin:default --spp 2 --resolution 40x30 -o a.exr -o a.png -o a.pfm --stats s.json", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("rays/s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("lights"), std::string::npos) << r.out;
  Image exr = read_image(dir / "a.exr");
  EXPECT_EQ(exr.width, 40);
  EXPECT_EQ(exr.height, 30);
  double sum = 0;
  for (const Vec3f& p : exr.pixels) sum += double(average(p));
  EXPECT_GT(sum, 0.0);
  EXPECT_TRUE(fs::exists(dir / "a.png"));
  EXPECT_TRUE(fs::exists(dir / "a.pfm"));
  nlohmann::json stats = nlohmann::json::parse(slurp(dir / "s.json"));
  EXPECT_EQ(stats["spp"], 2);
  EXPECT_EQ(stats["samples"], 40 * 30 * 2);
  EXPECT_EQ(stats["rays"]["camera"], 40 * 30 * 2);
  EXPECT_GT(stats["rays"]["shadow"].get<uint64_t>(), 0u);
  EXPECT_GT(stats["rays_per_second"].get<double>(), 0.0);
  EXPECT_EQ(stats["light_selected"].size(), stats["lights"]["total"].get<size_t>());
  uint64_t selected = 0;
  for (const auto& v : stats["light_selected"]) selected += v.get<uint64_t>();
  EXPECT_GT(selected, 0u);
  EXPECT_EQ(stats["nonfinite_samples_dropped"], 0);
  // The default light sampler (the light cache) runs its learning pass: at least 65,536 paths, whole
  // paths per pixel (ceil(65536 / 1200) = 55), reported apart, and its cells.
  EXPECT_EQ(stats["light_sampler"], "cache");
  EXPECT_EQ(stats["estimate"]["paths"], 40 * 30 * 55);
  EXPECT_GT(stats["cache"]["cells"].get<size_t>(), 0u);
  EXPECT_GT(stats["estimate"]["rays"]["shadow"].get<uint64_t>(), 0u);
  EXPECT_GT(stats["estimate"]["active_lights"].get<size_t>(), 0u);
  EXPECT_NE(r.out.find("view importance"), std::string::npos) << r.out;
}

TEST(Cli, HelpOnEveryCommand) {
  fs::path dir = test::temp_dir("cli-help");
  for (const char* cmd : {"--help", "render --help", "compare --help", "info --help"}) {
    RunResult r = run(cmd, dir);
    EXPECT_EQ(r.code, 0) << cmd;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << cmd << ": " << r.out;
  }
  RunResult r = run("render --help", dir);
  for (const char* opt : {"--spp", "--time", "--integrator", "--light-sampler", "--resolution", "--camera", "--seed",
                          "--threads", "--max-depth", "--stats", "--exposure"})
    EXPECT_NE(r.out.find(opt), std::string::npos) << opt;
}

TEST(Cli, CompareAndInfo) {
  fs::path dir = test::temp_dir("cli-compare");
  ASSERT_EQ(run("render builtin:furnace --spp 2 --resolution 16x16 -o a.exr --seed 1", dir).code, 0);
  ASSERT_EQ(run("render builtin:furnace --spp 2 --resolution 16x16 -o b.exr --seed 2", dir).code, 0);
  RunResult same = run("compare a.exr a.exr", dir);
  ASSERT_EQ(same.code, 0) << same.err;
  EXPECT_NE(same.out.find("rmse 0\n"), std::string::npos) << same.out;
  RunResult diff = run("compare a.exr b.exr --error-image err.png", dir);
  ASSERT_EQ(diff.code, 0) << diff.err;
  EXPECT_EQ(diff.out.find("rmse 0\n"), std::string::npos) << diff.out;
  EXPECT_NE(diff.out.find("relmse"), std::string::npos);
  Image err = read_image(dir / "err.png");
  EXPECT_EQ(err.width, 16);

  RunResult info = run("info builtin:default", dir);
  ASSERT_EQ(info.code, 0) << info.err;
  for (const char* key : {"triangles", "lights", "area", "point", "spot", "cameras", "corridor", "bounds"})
    EXPECT_NE(info.out.find(key), std::string::npos) << key << " in " << info.out;
}

// glTF camera animations on the command line (tests/data/blender, made by Blender): `info` lists them
// with their duration, `render --camera-path` renders a pose, frames past the end are refused, and
// `walk` plays them.
TEST(Cli, GltfCameraAnimationsAreCameraPaths) {
  const fs::path dir = test::temp_dir("cli-anim");
  const std::string gltf = CANDELA_TEST_DATA "/blender/animated_room.gltf";
  RunResult info = run("info " + gltf, dir);
  ASSERT_EQ(info.code, 0) << info.err;
  EXPECT_NE(info.out.find("camera paths 1: walkthrough (3.00 s, 73 frames at 24 fps, glTF animation)"), std::string::npos)
      << info.out;
  RunResult r = run("render " + gltf + " --camera-path walkthrough --path-frame 36 --resolution 32x24 --spp 2 -o a.exr", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("camera 'walkthrough@1.542s'"), std::string::npos) << r.out;  // 1/24 + 36/24
  const Image img = read_image(dir / "a.exr");
  double sum = 0;
  for (const Vec3f& p : img.pixels) sum += double(average(p));
  EXPECT_GT(sum, 0.0);
  EXPECT_EQ(run("render " + gltf + " --camera-path walkthrough --path-frame 72 --resolution 8x8 --spp 1 -o b.exr", dir).code, 0);
  RunResult past = run("render " + gltf + " --camera-path walkthrough --path-frame 73 --resolution 8x8 --spp 1 -o c.exr", dir);
  EXPECT_EQ(past.code, 2);
  EXPECT_NE(past.err.find("frame 73 is outside it"), std::string::npos) << past.err;
  RunResult w = run("walk " + gltf + " --camera-path walkthrough --frames 0:3 --resolution 32x24 -o f%02d.png", dir);
  ASSERT_EQ(w.code, 0) << w.err;
  for (const char* f : {"f00.png", "f01.png", "f02.png"}) EXPECT_TRUE(fs::exists(dir / f)) << f;
  EXPECT_FALSE(fs::exists(dir / "f03.png"));
}

// `candela export pbrt` writes the .pbrt and its folder of meshes, and says what it wrote.
TEST(Cli, ExportPbrtWritesTheSceneAndSaysWhat) {
  const fs::path dir = test::temp_dir("cli-export");
  RunResult r = run("export pbrt builtin:default --camera corridor --resolution 64x48 --spp 8 -o s.pbrt", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("15 lights"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("camera 'corridor': 64x48"), std::string::npos) << r.out;
  const std::string pbrt = slurp(dir / "s.pbrt");
  EXPECT_NE(pbrt.find("\"integer pixelsamples\" [ 8 ]"), std::string::npos);
  EXPECT_NE(pbrt.find("\"string filename\" [ \"s.exr\" ]"), std::string::npos);
  EXPECT_FALSE(files_in(dir / "s").empty());
  // A pose of a glTF camera animation
  r = run("export pbrt " CANDELA_TEST_DATA "/blender/animated_room.gltf --camera-path walkthrough --path-time 1.5 -o b.pbrt", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("camera 'walkthrough@1.500s'"), std::string::npos) << r.out;
}

// bench/compare_pbrt.sh without a pbrt on PATH (CI has none): one line saying so, and a non-zero exit.
TEST(Cli, ComparePbrtWithoutPbrtSaysSoInOneLine) {
  const fs::path dir = test::temp_dir("cli-compare-pbrt");
  RunResult r = test::run_command("env PATH=/usr/bin:/bin bash " CANDELA_TEST_DATA "/../../bench/compare_pbrt.sh builtin:default office", dir);
  EXPECT_EQ(r.code, 3) << r.out << r.err;
  EXPECT_EQ(line_count(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("no 'pbrt' (pbrt-v4) executable on PATH"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

struct BadInput {
  std::string name;
  std::string setup_file;     // file to create in the working directory (name=content), or ""
  std::string setup_content;
  std::string args;
  std::string must_mention;   // the message must name this (file, element or option)
};

class CliBadInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(CliBadInput, OneLineExitTwoNoOutput) {
  const BadInput& c = GetParam();
  fs::path dir = test::temp_dir("cli-bad-" + c.name);
  if (!c.setup_file.empty()) std::ofstream(dir / c.setup_file) << c.setup_content;
  auto before = files_in(dir);
  RunResult r = run(c.args, dir);
  EXPECT_EQ(r.code, 2) << c.args << "\nstderr: " << r.err;
  EXPECT_EQ(line_count(r.err), 1u) << r.err;
  EXPECT_LT(r.err.size(), 400u) << "not a short line: " << r.err;
  EXPECT_NE(r.err.find(c.must_mention), std::string::npos) << r.err;
  EXPECT_EQ(files_in(dir), before) << "output left behind";
}


constexpr const char* kCube =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";

// A one-triangle glTF lit by the punctual light `light` (KHR_lights_punctual JSON)
std::string gltf_with_light(const std::string& light) {
  std::string g = R"GLTF({"asset":{"version":"2.0"},"extensionsUsed":["KHR_lights_punctual"],"buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],"bufferViews":[{"buffer":0,"byteLength":36}],"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0},{"translation":[0.3,0.3,1],"extensions":{"KHR_lights_punctual":{"light":0}}}],"scenes":[{"nodes":[0,1]}],"scene":0,"extensions":{"KHR_lights_punctual":{"lights":[LIGHT]}}})GLTF";
  return g.replace(g.find("LIGHT"), 5, light);
}

// A quick render of the built-in scene with one more option
BadInput option_case(const std::string& name, const std::string& option, const std::string& mention) {
  return BadInput{name, "", "", "render builtin:default --spp 1 --resolution 16x16 -o o.png " + option, mention};
}

// The built-in scene's estimate (15 lights) with light 0's `field` set to `value`
std::string estimate_with(const std::string& field, const std::string& value) {
  std::string per;
  for (int i = 0; i < 15; ++i) {
    std::string e = R"({"sum": 1, "sum_sq": 1, "samples": 4, "nee_visible": 0.5, "nee_unoccluded": 1})";
    if (i == 0) {
      const size_t at = e.find("\"" + field + "\": ") + field.size() + 4;
      e.replace(at, e.find_first_of(",}", at) - at, value);
    }
    per += (i ? ", " : "") + e;
  }
  return R"({"format": "candela-light-importance-1", "paths": 100, "per_light": [)" + per + "]}";
}

BadInput estimate_case(const std::string& name, const std::string& field, const std::string& value, const std::string& mention) {
  return BadInput{name, "e.json", estimate_with(field, value),
                  "render builtin:default --spp 1 --resolution 8x8 -o o.png --light-sampler importance-bvh --importance-in e.json",
                  mention};
}

// A JSON scene of the Cornell box whose render section has `key` = `value`
BadInput render_section_case(const std::string& name, const std::string& key, const std::string& value, const std::string& what) {
  return BadInput{name, "r.json",
                  R"({"include": [{"file": ")" CANDELA_SHARED_DIR R"(/scenes/cornell-box/CornellBox-Original.obj"}], "render": {")" +
                      key + "\": " + value + "}}",
                  "render r.json -o o.png --spp 1 --resolution 8x8", "r.json: render." + key + what};
}

BadInput gltf_case(const std::string& name, const std::string& light, const std::string& mention) {
  return BadInput{name, "l.gltf", gltf_with_light(light), "render l.gltf -o o.exr --spp 1 --resolution 8x8", mention};
}

// A view file of builtin:default in format 1 (no scene fingerprint), path-traced, with each JSON pointer
// of `edits` (such as "/pose/up") set to its JSON value. Without edits it renders
// (Cli.ViewOfTheBadInputRowsRenders), so each row fails for its own edit.
std::string view_with(std::initializer_list<std::pair<const char*, const char*>> edits) {
  nlohmann::json v = nlohmann::json::parse(R"({"format": "candela-view-1", "scene": "builtin:default",
      "pose": {"eye": [0, 1.5, 4], "target": [0, 1.5, 0], "up": [0, 1, 0], "vfov": 60}, "resolution": [16, 12],
      "integrator": "path", "light_sampler": "power", "spp": 1, "seed": 0, "max_depth": 2, "exposure": 0,
      "igi": {"vpl_paths": 32, "vpl_pdf": "importance", "interleave": 3, "filter": true, "clamp_distance": 0.1,
              "estimate_fraction": 0, "estimate_paths": 4096, "alpha": 0.1, "estimate_floor": 0.1, "vpl_temper": 0.5,
              "vpl_threshold": 0.001, "vpl_floor": 0.02, "vpl_counts": "dither", "vpl_whole": 0.01, "vpl_hold": 0.25,
              "fast_attack": true, "still_average": true, "reuse": false, "reuse_frames": 8, "clusters": 0, "warmup": 1},
      "lights_off": [], "material_colors": []})");
  for (const auto& [pointer, value] : edits) v[nlohmann::json::json_pointer(pointer)] = nlohmann::json::parse(value);
  return v.dump();
}

BadInput view_case(const std::string& name, std::initializer_list<std::pair<const char*, const char*>> edits,
                   const std::string& mention) {
  return BadInput{name, "v.json", view_with(edits), "render --view v.json -o o.png", mention};
}

// A JSON scene of the Cornell box with one camera path 'p' of two keys (0 s and 1 s, 30 fps) whose eye
// and target swap places: half-way they meet, a pose with no direction between two valid keys.
const std::string kPathScene = R"({"include": [{"file": ")" CANDELA_SHARED_DIR
                               R"(/scenes/cornell-box/CornellBox-Original.obj"}], "camera_paths": [{"name": "p", "keys": [{"time": 0, "eye": [0, 1, 3], "target": [0, 1, 0]}, {"time": 1, "eye": [0, 1, 0], "target": [0, 1, 3]}]}]})";

// The Cornell box with a camera `camera` (JSON object text)
std::string cornell_with_camera(const std::string& camera) {
  return R"({"include": [{"file": ")" CANDELA_SHARED_DIR R"(/scenes/cornell-box/CornellBox-Original.obj"}], "cameras": [)" +
         camera + "]}";
}

// A walk of the built-in scene with an edits file e.json holding `edits`
BadInput edits_case(const std::string& name, const std::string& edits, const std::string& mention) {
  return BadInput{name, "e.json", edits, "walk builtin:default --camera corridor --frames 0:2 --resolution 16x16 --edits e.json --csv f.csv",
                  mention};
}

// A short still walk of the built-in scene with one more option (its base renders: ViewOfTheBadInputRowsRenders)
constexpr const char* kWalkBase = "walk builtin:default --camera corridor --frames 0:2 --resolution 16x16 --csv f.csv ";
BadInput walk_option_case(const std::string& name, const std::string& option, const std::string& mention) {
  return BadInput{name, "", "", kWalkBase + option, mention};
}

std::string base64(const std::string& bytes) {
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const size_t n = std::min<size_t>(3, bytes.size() - i);
    uint32_t v = 0;
    for (size_t k = 0; k < 3; ++k) v = (v << 8) | (k < n ? uint32_t(uint8_t(bytes[i + k])) : 0u);
    for (size_t k = 0; k < 4; ++k) out += k <= n ? digits[(v >> (18 - 6 * k)) & 63] : '=';
  }
  return out;
}

// The one-triangle glTF with a point light and a camera node (node 2) that animation "shot" moves: one
// channel on the camera's `path`, a sampler of `interpolation` with key `times` and float `values` in
// an accessor of `type`.
std::string animated_gltf(const std::string& interpolation, const std::vector<float>& times, const std::vector<float>& values,
                          const std::string& path = "translation", const std::string& type = "VEC3") {
  const std::vector<float> triangle = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  std::string bin;
  for (const auto* v : {&triangle, &times, &values}) bin.append(reinterpret_cast<const char*>(v->data()), v->size() * 4);
  const size_t width = type == "VEC4" ? 4 : 3;
  nlohmann::json g = {
      {"asset", {{"version", "2.0"}}},
      {"extensionsUsed", {"KHR_lights_punctual"}},
      {"buffers", {{{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + base64(bin)}}}},
      {"bufferViews", {{{"buffer", 0}, {"byteLength", 36}},
                       {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", times.size() * 4}},
                       {{"buffer", 0}, {"byteOffset", 36 + times.size() * 4}, {"byteLength", values.size() * 4}}}},
      {"accessors", {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}, {"min", {0, 0, 0}}, {"max", {1, 1, 0}}},
                     {{"bufferView", 1}, {"componentType", 5126}, {"count", times.size()}, {"type", "SCALAR"}},
                     {{"bufferView", 2}, {"componentType", 5126}, {"count", values.size() / width}, {"type", type}}}},
      {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}}}}}}},
      {"cameras", {{{"type", "perspective"}, {"perspective", {{"yfov", 0.8}, {"znear", 0.1}}}}}},
      {"nodes", {{{"mesh", 0}},
                 {{"translation", {0.3, 0.3, 1}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}},
                 {{"name", "cam"}, {"camera", 0}, {"translation", {0.3, 0.3, 3}}}}},
      {"animations", {{{"name", "shot"},
                       {"channels", {{{"sampler", 0}, {"target", {{"node", 2}, {"path", path}}}}}},
                       {"samplers", {{{"input", 1}, {"output", 2}, {"interpolation", interpolation}}}}}}},
      {"scenes", {{{"nodes", {0, 1, 2}}}}},
      {"scene", 0},
      {"extensions", {{"KHR_lights_punctual", {{"lights", {{{"type", "point"}, {"intensity", 5}}}}}}}}};
  return g.dump();
}

BadInput animation_case(const std::string& name, const std::string& gltf, const std::string& mention) {
  return BadInput{name, "a.gltf", gltf, "render a.gltf --camera-path shot -o o.png --spp 1 --resolution 8x8", mention};
}

INSTANTIATE_TEST_SUITE_P(
    All, CliBadInput,
    ::testing::Values(
        BadInput{"missing_file", "", "", "render nothere.gltf -o o.exr --spp 1", "nothere.gltf: no such file"},
        BadInput{"malformed_json", "bad.json", "{ \"cameras\": [ ", "render bad.json -o o.exr --spp 1", "bad.json: [json.exception.parse_error.101] parse error at line 1,"},
        BadInput{"malformed_gltf", "bad.gltf", "{ not gltf", "render bad.gltf -o o.exr --spp 1", "bad.gltf: [json.exception.parse_error.101] parse error at line 1,"},
        BadInput{"nan_vertex", "nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "render nan.obj -o o.exr --spp 1",
                 "nan.obj:1: 'nan' in a 'v' statement is not a finite number"},
        BadInput{"far_vertex", "far.obj", "v 1e20 1.9 0.2\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "render far.obj -o o.exr --spp 1",
                 "far.obj: mesh 'far': vertex 0 lies beyond 1e+15 m from the origin,"},
        BadInput{"huge_face_index", "idx.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n",
                 "render idx.obj -o o.exr --spp 1", "idx.obj:4: face index '99999999999999999999' is out of range"},
        BadInput{"no_lights", "dark.obj", kCube, "render dark.obj -o o.exr --spp 1", "dark.obj: the scene has no lights"},
        BadInput{"degenerate", "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "render flat.obj -o o.exr --spp 1",
                 "flat.obj: all 1 triangles are degenerate (zero area)"},
        gltf_case("gltf_negative_intensity", R"({"type":"point","intensity":-5})", "l.gltf: light 0: negative or non-finite intensity or colour"),
        gltf_case("gltf_negative_colour", R"({"type":"point","color":[1,-1,1],"intensity":5})", "l.gltf: light 0: negative or non-finite intensity or colour"),
        gltf_case("gltf_spot_outer_zero", R"({"type":"spot","intensity":5,"spot":{"outerConeAngle":0}})", "l.gltf: light 0: spot outerConeAngle 0 is outside (0, pi/2]"),
        gltf_case("gltf_spot_outer_wide", R"({"type":"spot","intensity":5,"spot":{"outerConeAngle":2.0}})", "l.gltf: light 0: spot outerConeAngle 2 is outside (0, pi/2]"),
        gltf_case("gltf_spot_inner_wide",
                  R"({"type":"spot","intensity":5,"spot":{"innerConeAngle":0.7,"outerConeAngle":0.5}})", "l.gltf: light 0: spot innerConeAngle 0.7 is not between 0 and"),
        gltf_case("gltf_power_overflow", R"({"type":"point","intensity":3e38})", "l.gltf: light 0 emits inf W, more than the 1e+30 W Candela can"),
        gltf_case("gltf_unknown_light", R"({"type":"laser","intensity":1})", "l.gltf: light 0 has unknown type 'laser'"),
        BadInput{"unknown_option", "", "", "render builtin:default --frobnicate 3", "The following arguments were not expected: 3 --frobnicate (see"},
        BadInput{"bad_option_value", "", "", "render builtin:default --spp many", "Could not convert: --spp = many (see candela --help)"},
        BadInput{"negative_spp", "", "", "render builtin:default --spp -3 -o o.exr", "--spp: -3 is negative"},
        BadInput{"bad_resolution", "", "", "render builtin:default --resolution 12by3 -o o.exr", "--resolution: '12by3' is not WIDTHxHEIGHT with sides from 1 to 16384"},
        BadInput{"huge_resolution", "", "", "render builtin:default --spp 1 -o o.png --resolution 99999999999x24", "--resolution: '99999999999x24' is not WIDTHxHEIGHT with sides from 1"},
        BadInput{"zero_resolution", "", "", "render builtin:default --spp 1 -o o.png --resolution 0x10", "--resolution: '0x10' is not WIDTHxHEIGHT with sides from 1 to 16384"},
        BadInput{"bad_tile", "", "", "render builtin:default --tile-size 7 -o o.exr", "--tile-size: 7 must be a multiple of 4 between 4 and 1024"},
        option_case("nan_exposure", "--exposure nan", "--exposure: 'nan' is not a finite number"),
        option_case("nan_importance_floor", "--light-sampler importance-bvh --importance-floor nan", "--importance-floor: 'nan' is not a finite number"),
        option_case("nan_importance_threshold", "--importance-threshold NaN", "--importance-threshold: 'NaN' is not a finite number"),
        option_case("nan_estimate_ppp", "--estimate-ppp nan", "--estimate-ppp: 'nan' is not a finite number"),
        option_case("nan_cache_floor", "--cache-floor nan", "--cache-floor: 'nan' is not a finite number"),
        option_case("infinite_time", "--time inf", "--time: 'inf' is not a finite number"),
        option_case("negative_seed", "--seed -1", "--seed: '-1' must not be negative"),
        option_case("negative_threads", "--threads -2", "--threads: -2 is negative"),
        option_case("negative_depth", "--max-depth -1", "--max-depth: -1 is negative"),
        option_case("bad_packet", "--packet 7", "--packet: 7 must be 8 or 16"),
        option_case("checkpoint_dir_missing", "--checkpoint no/dir/x.ckpt", "--checkpoint: no/dir/x.ckpt: directory 'no/dir' does not exist"),
        option_case("checkpoint_unwritable", "--checkpoint /proc/x.ckpt", "--checkpoint: /proc/x.ckpt: cannot write in directory '/proc'"),
        option_case("checkpoint_every_alone", "--checkpoint-every 5", "--checkpoint-every: needs --checkpoint FILE"),
        option_case("resume_missing", "--resume gone.ckpt", "gone.ckpt: cannot read the --resume checkpoint: no such file"),
        option_case("resume_directory", "--resume .", ".: cannot read the --resume checkpoint: not a regular file"),
        BadInput{"resume_garbage", "junk.ckpt", "junk", "render builtin:default --spp 1 -o o.png --resume junk.ckpt",
                 "junk.ckpt: --resume: not a Candela checkpoint"},
        option_case("importance_in_missing", "--light-sampler importance-bvh --importance-in gone.json", "gone.json: cannot read the importance estimate: no such file"),
        BadInput{"importance_in_garbage", "e.json", "{}",
                 "render builtin:default --spp 1 -o o.png --light-sampler importance-bvh --importance-in e.json", "e.json: not a Candela importance estimate (format"},
        BadInput{"importance_in_for_cache", "e.json", "{}", "render builtin:default --spp 1 -o o.png --importance-in e.json",
                 "--importance-in: the light sampler 'cache' learns its cells in its"},
        option_case("importance_in_directory", "--light-sampler importance-bvh --importance-in .", ".: cannot read the importance estimate: not a regular file"),
        option_case("stats_format", "--stats s.txt", "--stats: s.txt: unknown output format '.txt' (use .json)"),
        BadInput{"unknown_camera", "", "", "render builtin:default --camera attic -o o.exr --spp 1", "builtin:default: no camera named 'attic' (cameras: corridor, office,"},
        BadInput{"unknown_sampler", "", "", "render builtin:default --light-sampler magic -o o.exr", "unknown light sampler 'magic' (choose one of: uniform, power, bvh,"},
        BadInput{"unknown_integrator", "", "", "render builtin:default --integrator magic -o o.exr", "unknown integrator 'magic' (choose one of: path, bdpt, igi)"},
        BadInput{"bad_output_format", "", "", "render builtin:default -o o.tiff --spp 1", "-o: o.tiff: unknown output format '.tiff' (use .exr, .pfm, .png)"},
        BadInput{"output_dir_missing", "", "", "render builtin:default -o no/such/dir/o.exr --spp 1", "-o: no/such/dir/o.exr: directory 'no/such/dir' does not exist"},
        BadInput{"unknown_builtin", "", "", "render builtin:castle -o o.exr --spp 1", "builtin:castle: no such built-in scene (choose default or furnace)"},
        BadInput{"generate_nan_share", "", "", "generate building --preset small --lights-off nan -o b.json", "--lights-off: 'nan' is not a finite number"},
        BadInput{"walk_bad_frames", "", "", "walk builtin:default --camera corridor --frames 5:2 -o %02d.png", "--frames: '5:2' is not A:B with integers 0 <= A < B"},
        BadInput{"info_missing", "", "", "info gone.obj", "gone.obj: no such file"},
        BadInput{"converge_no_reference", "", "", "converge builtin:default --time 1", "--reference is required (see candela --help)"},
        BadInput{"compare_missing", "", "", "compare a.exr b.exr", "a.exr: cannot read image: No such file or directory"},
        BadInput{"compare_format", "a.bmp", "BM", "compare a.bmp a.bmp", "a.bmp: unknown image format '.bmp' (use .exr, .pfm, .hdr, .png or .jpg)"},
        BadInput{"compare_garbage", "g.exr", "garbage", "compare g.exr g.exr", "g.exr: cannot read image: Cannot read image file \"g.exr\". unexpected"},
        BadInput{"output_in_proc", "", "", "render builtin:default --spp 1 --resolution 8x8 -o /proc/o.png", "-o: /proc/o.png: cannot write in directory '/proc': No such file or"},
        BadInput{"compare_nan_pixels", "n.pfm", std::string("PF\n1 1\n-1\n") + std::string("\x00\x00\xc0\x7f\x00\x00\x80\x3f\x00\x00\x80\x3f", 12),
                 "compare n.pfm n.pfm", "n.pfm: 1 of 1 pixels are NaN or infinite"},
        estimate_case("estimate_negative_samples", "samples", "-3", "e.json: per_light[0].samples must be a non-negative integer"),
        estimate_case("estimate_huge_visibility", "nee_visible", "1e308", "e.json: per_light[0] has a negative, non-finite or too large value"),
        estimate_case("estimate_visible_above_unoccluded", "nee_visible", "5", "e.json: per_light[0]: nee_visible 5 exceeds nee_unoccluded 1"),
        estimate_case("estimate_negative_sum", "sum", "-1", "e.json: per_light[0] has a negative, non-finite or too large value"),
        estimate_case("estimate_string", "sum", "\"x\"", "e.json: malformed importance estimate:"),
        render_section_case("render_section_integrator", "integrator", "\"magic\"", " 'magic' is not one of path, bdpt, igi"),
        render_section_case("render_section_sampler", "light_sampler", "\"magic\"", " 'magic' is not one of uniform"),
        render_section_case("render_section_depth", "max_depth", "100000", ": 100000 is not an integer from 0 to 1000"),
        // Every reader and command (each row's phrase is the start of its message)
        BadInput{"obj_two_vertex_face", "t.obj", R"X(v 0 0 0
v 1 0 0
v 0 1 0
f 1 2
)X", R"X(render t.obj -o o.png --spp 1)X", R"X(t.obj: the scene has no triangles)X"},
        BadInput{"obj_two_coord_vertex", "t.obj", R"X(v 1 2
v 1 0 0
v 0 1 0
f 1 2 3
)X", R"X(render t.obj -o o.png --spp 1)X", R"X(t.obj:1: 'v' statement with 2 numbers (needs at)X"},
        BadInput{"obj_index_zero", "t.obj", R"X(v 0 0 0
v 1 0 0
v 0 1 0
f 0 1 2
)X", R"X(render t.obj -o o.png --spp 1)X", R"X(t.obj: Failed parse `f' line(e.g. zero value for)X"},
        BadInput{"obj_negative_index", "t.obj", R"X(v 0 0 0
v 1 0 0
v 0 1 0
f -5 1 2
)X", R"X(render t.obj -o o.png --spp 1)X", R"X(t.obj: shape '': a face refers to vertex -1 of 3)X"},
        BadInput{"obj_nan_normal", "t.obj", R"X(v 0 0 0
v 1 0 0
v 0 1 0
vn nan 0 1
f 1//1 2//1 3//1
)X", R"X(render t.obj -o o.png --spp 1)X", R"X(t.obj:4: 'nan' in a 'vn' statement is not a fini)X"},
        BadInput{"obj_inf_uv", "t.obj", R"X(v 0 0 0
v 1 0 0
v 0 1 0
vt inf 0
f 1/1 2/1 3/1
)X", R"X(render t.obj -o o.png --spp 1)X", R"X(t.obj:4: 'inf' in a 'vt' statement is not a fini)X"},
        BadInput{"obj_empty", "t.obj", "", R"X(render t.obj -o o.png --spp 1)X", R"X(t.obj: the scene has no triangles)X"},
        BadInput{"obj_mtl_is_dir", "t.obj", R"X(mtllib .
v 0 0 0
v 1 0 0
v 0 1 0
f 1 2 3
)X", R"X(render t.obj -o o.png --spp 1)X", R"X(t.obj: material library not found: .)X"},
        BadInput{"gltf_empty_object", "g.gltf", R"X({})X", R"X(render g.gltf -o o.png --spp 1)X", R"X(g.gltf: JSON string too short.)X"},
        BadInput{"gltf_accessor_missing", "g.gltf", R"X({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_lights_punctual"], "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}], "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}], "meshes": [{"primitives": [{"attributes": {"POSITION": 7}}]}], "nodes": [{"mesh": 0}, {"translation": [0.3, 0.3, 1], "extensions": {"KHR_lights_punctual": {"light": 0}}}], "scenes": [{"nodes": [0, 1]}], "scene": 0, "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 5}]}}})X", R"X(render g.gltf -o o.png --spp 1)X", R"X(g.gltf: mesh 'node0' POSITION: accessor 7 does n)X"},
        BadInput{"gltf_view_past_buffer", "g.gltf", R"X({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_lights_punctual"], "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}], "bufferViews": [{"buffer": 0, "byteLength": 360}], "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0}, {"translation": [0.3, 0.3, 1], "extensions": {"KHR_lights_punctual": {"light": 0}}}], "scenes": [{"nodes": [0, 1]}], "scene": 0, "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 5}]}}})X", R"X(render g.gltf -o o.png --spp 1)X", R"X(g.gltf: mesh 'node0' POSITION: accessor 0 reache)X"},
        BadInput{"gltf_bad_component", "g.gltf", R"X({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_lights_punctual"], "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}], "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [{"bufferView": 0, "componentType": 5130, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0}, {"translation": [0.3, 0.3, 1], "extensions": {"KHR_lights_punctual": {"light": 0}}}], "scenes": [{"nodes": [0, 1]}], "scene": 0, "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 5}]}}})X", R"X(render g.gltf -o o.png --spp 1)X", R"X(g.gltf: mesh 'node0' POSITION: accessor 0 has an)X"},
        BadInput{"gltf_lines_only", "g.gltf", R"X({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_lights_punctual"], "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}], "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "mode": 1}]}], "nodes": [{"mesh": 0}, {"translation": [0.3, 0.3, 1], "extensions": {"KHR_lights_punctual": {"light": 0}}}], "scenes": [{"nodes": [0, 1]}], "scene": 0, "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 5}]}}})X", R"X(render g.gltf -o o.png --spp 1)X", R"X(g.gltf: the scene has no triangles)X"},
        BadInput{"gltf_huge_scale", "g.gltf", R"X({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_lights_punctual"], "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}], "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0, "scale": [1e+30, 1e+30, 1e+30]}, {"translation": [0.3, 0.3, 1], "extensions": {"KHR_lights_punctual": {"light": 0}}}], "scenes": [{"nodes": [0, 1]}], "scene": 0, "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 5}]}}})X", R"X(render g.gltf -o o.png --spp 1)X", R"X(g.gltf: mesh 'node0': vertex 1 lies beyond 1e+15)X"},
        BadInput{"gltf_buffer_missing", "g.gltf", R"X({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_lights_punctual"], "buffers": [{"byteLength": 36, "uri": "none.bin"}], "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0}, {"translation": [0.3, 0.3, 1], "extensions": {"KHR_lights_punctual": {"light": 0}}}], "scenes": [{"nodes": [0, 1]}], "scene": 0, "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 5}]}}})X", R"X(render g.gltf -o o.png --spp 1)X", R"X(g.gltf: File not found : none.bin)X"},
        BadInput{"gltf_bad_base64", "g.gltf", R"X({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_lights_punctual"], "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,!!!!"}], "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0}, {"translation": [0.3, 0.3, 1], "extensions": {"KHR_lights_punctual": {"light": 0}}}], "scenes": [{"nodes": [0, 1]}], "scene": 0, "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 5}]}}})X", R"X(render g.gltf -o o.png --spp 1)X", R"X(g.gltf: Failed to decode 'uri' : data:applicatio)X"},
        BadInput{"gltf_required_extension", "g.gltf", R"X({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_lights_punctual"], "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}], "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0}, {"translation": [0.3, 0.3, 1], "extensions": {"KHR_lights_punctual": {"light": 0}}}], "scenes": [{"nodes": [0, 1]}], "scene": 0, "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 5}]}}, "extensionsRequired": ["KHR_draco_mesh_compression"]})X", R"X(render g.gltf -o o.png --spp 1)X", R"X(g.gltf: requires the glTF extension KHR_draco_me)X"},
        BadInput{"gltf_light_index", "g.gltf", R"X({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_lights_punctual"], "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}], "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0}, {"translation": [0.3, 0.3, 1], "extensions": {"KHR_lights_punctual": {"light": 4}}}], "scenes": [{"nodes": [0, 1]}], "scene": 0, "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 5}]}}})X", R"X(render g.gltf -o o.png --spp 1)X", R"X(g.gltf: node 1: light 4 does not exist)X"},
        BadInput{"gltf_matrix_not_numbers", "g.gltf", R"X({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_lights_punctual"], "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}], "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0, "matrix": [1, 0, 0, 0, 0, 1, 0, 0, "x", 0, 1, 0, 0, 0, 0, 1]}, {"translation": [0.3, 0.3, 1], "extensions": {"KHR_lights_punctual": {"light": 0}}}], "scenes": [{"nodes": [0, 1]}], "scene": 0, "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 5}]}}})X", R"X(render g.gltf -o o.png --spp 1)X", R"X(g.gltf: node 0: 'matrix' must be 16 numbers (found 8 usable))X"},
        BadInput{"gltf_matrix_projective", "g.gltf", R"X({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_lights_punctual"], "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}], "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0, "matrix": [1, 0, 0, 0.5, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]}, {"translation": [0.3, 0.3, 1], "extensions": {"KHR_lights_punctual": {"light": 0}}}], "scenes": [{"nodes": [0, 1]}], "scene": 0, "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 5}]}}})X", R"X(render g.gltf -o o.png --spp 1)X", R"X(g.gltf: node 0: 'matrix' is not affine)X"},
        BadInput{"gltf_rotation_short", "g.gltf", R"X({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_lights_punctual"], "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}], "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0, "rotation": [0, 0, 1]}, {"translation": [0.3, 0.3, 1], "extensions": {"KHR_lights_punctual": {"light": 0}}}], "scenes": [{"nodes": [0, 1]}], "scene": 0, "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 5}]}}})X", R"X(render g.gltf -o o.png --spp 1)X", R"X(g.gltf: node 0: 'rotation' must be 4 numbers)X"},
        BadInput{"gltf_camera_zero_fov", "g.gltf", R"X({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_lights_punctual"], "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}], "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0}, {"translation": [0.3, 0.3, 1], "extensions": {"KHR_lights_punctual": {"light": 0}}}, {"camera": 0, "translation": [0, 0, 3]}], "scenes": [{"nodes": [0, 1, 2]}], "scene": 0, "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 5}]}}, "cameras": [{"type": "perspective", "perspective": {"yfov": 0, "znear": 0.1}}]})X", R"X(render g.gltf -o o.png --spp 1)X", R"X(g.gltf: camera 'camera0': field of view 0 degrees is not in (0, 180))X"},
        BadInput{"glb_garbage", "g.glb", R"X(glTFxxxxgarbage)X", R"X(render g.glb -o o.png --spp 1)X", R"X(g.glb: Too short data size for glTF Binary.)X"},
        BadInput{"json_env_map_missing", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],)X" R"X("environment":{"type":"map","file":"none.exr"}})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: environment.file: )X"},
        BadInput{"json_env_unknown_type", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],)X" R"X("environment":{"type":"cube"}})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: environment.type: unknown environment type 'cube')X"},
        BadInput{"json_env_map_bad_rotation", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],)X" R"X("environment":{"type":"map","file":"x.exr","rotation":500}})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: environment.rotation: )X"},
        BadInput{"json_sky_without_sun", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],)X" R"X("environment":{"type":"sky"}})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: environment: the sky needs a "sun")X"},
        BadInput{"json_sky_turbidity", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],)X" R"X("sun":{"direction":[0,1,1]},"environment":{"type":"sky","turbidity":12}})X", R"X(render s.json -o o.png --spp 1)X", R"X(turbidity 12 outside [1.7, 10])X"},
        BadInput{"json_sun_bad_date", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],)X" R"X("sun":{"latitude":37.87,"date":"2026-02-30","time":"10:00"}})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: sun: bad date 2026-02-30)X"},
        BadInput{"json_sun_bad_time", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],)X" R"X("sun":{"latitude":37.87,"date":"2026-06-21","time":"25:00"}})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: sun.time: '25:00' is not a time of day)X"},
        BadInput{"json_sun_latitude", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],)X" R"X("sun":{"latitude":95,"date":"2026-06-21","time":"10:00"}})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: sun: latitude 95 outside [-90, 90])X"},
        BadInput{"json_sun_zero_direction", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],)X" R"X("sun":{"direction":[0,0,0]}})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: sun.direction: must not be zero)X"},
        BadInput{"json_sun_direction_and_date", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],)X" R"X("sun":{"direction":[0,1,0],"latitude":37.87,"date":"2026-06-21","time":"10:00"}})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: sun: give either)X"},
        // A quoted string of the file's own with a line break (the JSON fuzzer's find): still one line
        BadInput{"json_light_type_with_a_newline", "s.json", R"X({"lights":[{"type":"poi\nt","position":[0,1,0],"intensity":[1,1,1]}]})X",
                 R"X(render s.json -o o.png --spp 1)X", R"X(s.json: lights[0].type: unknown light type 'poi; t')X"},
        BadInput{"json_sun_angle", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],)X" R"X("sun":{"direction":[0,1,0],"angle":45}})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: sun.angle: must be in [0, 10] degrees)X"},
        BadInput{"json_portal_degenerate", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],)X" R"X("portals":[{"corners":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: portals[0]: the portal has no area)X"},
        BadInput{"json_portal_skew", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],)X" R"X("portals":[{"corners":[[0,0,0],[1,0,0],[1.5,1,0],[0.5,1,0]]}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: portals[0]: the portal's corners do not form a rectangle)X"},
        BadInput{"json_portal_three", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],)X" R"X("portals":[{"corners":[[0,0,0],[1,0,0],[1,1,0]]}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: portals[0].corners: expected 4 corners, found 3)X"},
        BadInput{"json_include_missing", "s.json", R"X({"include":[{"file":"none.obj"}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: include[0]: none.obj: no such file)X"},
        BadInput{"json_matrix_15", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj","matrix":[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0]}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: include[0].matrix: expected 16 numbers ()X"},
        BadInput{"json_camera_fov_zero", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],"cameras":[{"eye":[0,1,3],"target":[0,1,0],"fov":0}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: cameras[0].fov: must be in (0, 180) degr)X"},
        BadInput{"json_camera_eye_is_target", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],"cameras":[{"eye":[0,1,0],"target":[0,1,0]}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: cameras[0]: eye and target are the same)X"},
        BadInput{"json_camera_far", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],"cameras":[{"eye":[2e18,1,0],"target":[0,1,0]}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: cameras[0]: eye or target lies beyond 1e+15 m from the origin)X"},
        BadInput{"json_point_negative", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],"lights":[{"type":"point","position":[0,1,0],"intensity":-2}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: lights[0].intensity: must not be negativ)X"},
        BadInput{"json_point_overflow", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],"lights":[{"type":"point","position":[0,1,0],"intensity":3e38}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: light 0 emits inf W, more than the 1e+30)X"},
        BadInput{"json_quad_zero_edge", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],"lights":[{"type":"quad","corner":[0,1,0],"edge1":[0,0,0],"edge2":[0,0,1],"radiance":1}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: lights[0]: edge1 and edge2 span no area)X"},
        BadInput{"json_unknown_key", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],"camras":[]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: unknown top-level key 'camras' (expected)X"},
        BadInput{"json_include_scale_huge", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj","transform":{"scale":1e30}}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: mesh 'floor': vertex 0 lies beyond 1e+15)X"},
        BadInput{"json_path_keys_decreasing", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],"camera_paths":[{"name":"p","keys":[{"time":1,"eye":[0,1,3],"target":[0,1,0]},{"time":0,"eye":[0,1,2],"target":[0,1,0]}]}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: camera_paths[0].keys[1].time: times must)X"},
        BadInput{"walk_unknown_path", "", "", R"X(walk builtin:default --camera-path nope -o %02d.png)X", R"X(builtin:default: no camera path named 'nope' (pa)X"},
        BadInput{"walk_edits_missing", "", "", R"X(walk builtin:default --camera corridor --frames 0:2 --edits none.json -o %02d.png)X", R"X(none.json: cannot read the edits: no such file)X"},
        BadInput{"walk_pattern_without_int", "", "", R"X(walk builtin:default --camera corridor --frames 0:2 -o frame.png)X", R"X(-o: 'frame.png' must hold exactly one integer co)X"},
        BadInput{"converge_reference_missing", "", "", R"X(converge builtin:default --reference none.exr --time 1)X", R"X(none.exr: cannot read image: No such file or dir)X"},
        BadInput{"master_bad_format", "", "", R"X(master builtin:default -o m.png --spp 4 --yes)X", R"X(-o: m.png: unknown output format '.png' (use .ex)X"},
        BadInput{"generate_unknown_preset", "", "", R"X(generate building --preset castle -o b.json)X", R"X(--preset: castle not in {small,erw10,ellipse,con)X"},
        BadInput{"generate_daylight_bad_date", "", "", "generate building --daylight --date 2026-02-30 -o b.json",
                 "--date: '2026-02-30' is not a date YYYY-MM-DD (years 1900 to 2100)"},
        BadInput{"generate_daylight_bad_time", "", "", "generate building --daylight --time 25:00 -o b.json",
                 "--time: '25:00' is not a clock time HH:MM (00:00 to 23:59)"},
        BadInput{"generate_daylight_latitude", "", "", "generate building --daylight --latitude 91 -o b.json", "--latitude: Value 91 not in range"},
        BadInput{"generate_date_without_daylight", "", "", "generate building --date 2026-06-21 -o b.json", "--date requires --daylight"},
        BadInput{"generate_daylight_hall", "", "", "generate building --preset conference --daylight -o b.json",
                 "--daylight does not apply to the 'conference' preset"},
        BadInput{"info_unknown_camera", "", "", R"X(info builtin:default --camera attic)X", R"X(builtin:default: no camera named 'attic' (camera)X"},
        BadInput{"render_view_missing", "", "", R"X(render --view none.json -o o.png)X", R"X(none.json: cannot read the view: no such file)X"},
        BadInput{"render_path_time_outside", "s.json", kPathScene, "render s.json --camera-path p --path-time 1e9 -o o.png --spp 1",
                 "s.json: camera path 'p' runs from 0 s to 1 s (31 frames at 30 fps); 1e+09 s is outside it"},
        BadInput{"render_unknown_path", "", "", R"X(render builtin:default --camera-path tour --path-time 1 -o o.png --spp 1)X",
                 "builtin:default: no camera path named 'tour' (paths: none)"},
        BadInput{"render_path_time_without_path", "", "", R"X(render builtin:default --path-time 1 -o o.png --spp 1)X", R"X(--path-time and --path-frame need --camera-path)X"},
        BadInput{"render_path_time_nan", "", "", R"X(render builtin:default --camera-path tour --path-time nan -o o.png --spp 1)X", R"X(--path-time: 'nan' is not a finite number)X"},
        BadInput{"render_spp_zero_no_time", "", "", R"X(render builtin:default --spp 0 -o o.png)X", R"X(--spp 0 needs a --time limit)X"},
        BadInput{"render_scene_no_extension", "t", R"X(v 0 0 0
)X", R"X(render t -o o.png --spp 1)X", R"X(t: no file extension (expected .obj, .gltf, .glb)X"},
        BadInput{"render_scene_unknown_ext", "t.ply", R"X(ply
)X", R"X(render t.ply -o o.png --spp 1)X", R"X(t.ply: unknown scene format '.ply' (expected .ob)X"},
        BadInput{"render_igi_checkpoint", "", "", R"X(render builtin:default --integrator igi --checkpoint c.ckpt -o o.png --spp 1)X", R"X(--checkpoint / --resume: only for the path trace)X"},
        BadInput{"render_mpi_timeout_nan", "", "", R"X(render builtin:default --mpi-timeout nan -o o.png --spp 1)X", R"X(--mpi-timeout: 'nan' is not a finite number)X"},
        BadInput{"view_bad_window", "", "", R"X(view builtin:default --window 10x10)X", R"X(--window: 10x10 must be between 64x64 and 8192x8)X"},
        BadInput{"walk_vpl_paths_negative", "", "", R"X(walk builtin:default --camera corridor --frames 0:1 --vpl-paths -3 -o %02d.png)X", R"X(Could not convert: --vpl-paths = -3 (see candela)X"},
        BadInput{"walk_interleave_bad", "", "", R"X(walk builtin:default --camera corridor --frames 0:1 --interleave 4 -o %02d.png)X", R"X(--interleave: 4 must be 1, 3 or 5)X"},
        // Poses: one check (pose_problem) for cameras, camera paths and view files
        BadInput{"json_camera_up_zero", "s.json", cornell_with_camera(R"({"eye": [0, 1, 3], "target": [0, 1, 0], "up": [0, 0, 0]})"),
                 "render s.json -o o.png --spp 1", "s.json: cameras[0]: up is zero"},
        BadInput{"json_camera_up_parallel", "s.json", cornell_with_camera(R"({"eye": [0, 1, 3], "target": [0, 1, 0], "up": [0, 0, 5]})"),
                 "render s.json -o o.png --spp 1", "s.json: cameras[0]: up is parallel to the viewing direction"},
        BadInput{"json_path_key_eye_is_target", "s.json", R"({"include": [{"file": ")" CANDELA_SHARED_DIR
                 R"(/scenes/cornell-box/CornellBox-Original.obj"}], "camera_paths": [{"name": "p", "keys": [{"time": 0, "eye": [0, 1, 3], "target": [0, 1, 3]}]}]})",
                 "render s.json -o o.png --spp 1", "s.json: camera_paths[0].keys[0]: eye and target are the same point"},
        BadInput{"render_path_pose_between_keys", "s.json", kPathScene, "render s.json --camera-path p --path-time 0.5 -o o.png --spp 1",
                 "s.json: camera path 'p' at 0.5 s: eye and target are the same point"},
        BadInput{"walk_path_pose_between_keys", "s.json", kPathScene, "walk s.json --camera-path p --resolution 16x16 --csv f.csv",
                 "s.json: camera path 'p' at frame 15: eye and target are the same point"},
        view_case("view_eye_is_target", {{"/pose/target", "[0, 1.5, 4]"}}, "v.json: pose: eye and target are the same point"),
        view_case("view_up_zero", {{"/pose/up", "[0, 0, 0]"}}, "v.json: pose: up is zero"),
        view_case("view_up_parallel", {{"/pose/up", "[0, 0, -1]"}}, "v.json: pose: up is parallel to the viewing direction"),
        view_case("view_eye_far", {{"/pose/eye", "[1e30, 1.5, 4]"}}, "v.json: pose: eye or target lies beyond 1e+15 m"),
        view_case("view_vfov_zero", {{"/pose/vfov", "0"}}, "v.json: pose: field of view 0 degrees is not in (0, 180)"),
        // Numbers that would wrap or be truncated: one integer reader (parse_integer, JsonFields::integer)
        edits_case("edits_frame_2_pow_32", R"([{"frame": 4294967296, "light": 0, "on": false}])",
                   "e.json: [0].frame: 4294967296 is not an integer from 0 to 2147483647"),
        edits_case("edits_frame_2_pow_31", R"([{"frame": 2147483648, "light": 0, "on": false}])",
                   "e.json: [0].frame: 2147483648 is not an integer from 0 to 2147483647"),
        edits_case("edits_light_2_pow_64_minus_1", R"([{"frame": 1, "light": 18446744073709551615, "on": false}])",
                   "e.json: [0].light: light 18446744073709551615 does not exist (the scene has 15)"),
        edits_case("edits_frame_fraction", R"([{"frame": 1.7, "light": 0, "on": false}])", "e.json: [0].frame: 1.7 is not an integer"),
        edits_case("edits_light_fraction", R"([{"frame": 1, "light": 2.9, "on": false}])", "e.json: [0].light: 2.9 is not an integer"),
        edits_case("edits_material_fraction", R"([{"frame": 1, "material": 0.5, "color": [1, 0, 0]}])",
                   "e.json: [0].material: 0.5 is not an integer"),
        edits_case("edits_colour_above_one", R"([{"frame": 1, "material": 0, "color": [1.5, 0, 0]}])", "e.json: [0].color: must be at most 1"),
        edits_case("edits_unknown_key", R"([{"frame": 1, "light": 0, "on": false, "colour": 1}])",
                   "e.json: [0].colour: unknown key (expected frame, light, on)"),
        edits_case("edits_on_not_bool", R"([{"frame": 1, "light": 0, "on": 0}])", "e.json: [0].on: expected true or false, found 0"),
        edits_case("edits_not_array", R"({"frame": 1})", "e.json: edits must be a JSON array of objects, found an object"),
        BadInput{"walk_edits_directory", "", "", "walk builtin:default --camera corridor --frames 0:2 --edits . --csv f.csv",
                 ".: cannot read the edits: not a regular file"},
        view_case("view_resolution_fraction", {{"/resolution", "[32.7, 24]"}}, "v.json: resolution[0]: 32.7 is not an integer from 1 to 16384"),
        view_case("view_resolution_huge", {{"/resolution", "[99999, 24]"}}, "v.json: resolution[0]: 99999 is not an integer from 1 to 16384"),
        view_case("view_seed_negative", {{"/seed", "-1"}}, "v.json: seed: -1 is not an integer from 0 to 18446744073709551615"),
        view_case("view_light_2_pow_32", {{"/lights_off", "[4294967296]"}}, "v.json: lights_off[0]: light 4294967296 does not exist (the scene has 15)"),
        BadInput{"walk_frames_empty", "", "", "walk builtin:default --camera corridor --frames '' --csv f.csv", "--frames: '' is not A:B with integers 0 <= A < B"},
        BadInput{"walk_frames_overflow", "", "", "walk builtin:default --camera corridor --frames 0:99999999999 --csv f.csv",
                 "--frames: '0:99999999999' is not A:B"},
        BadInput{"walk_frames_fraction", "", "", "walk builtin:default --camera corridor --frames 0:2.5 --csv f.csv", "--frames: '0:2.5' is not A:B with integers 0 <= A < B"},
        render_section_case("render_section_width_fraction", "width", "32.7", ": 32.7 is not an integer from 1 to 16384"),
        render_section_case("render_section_width_huge", "width", "99999", ": 99999 is not an integer from 1 to 16384"),
        // View files: the scene JSON's strictness, errors naming the file and the key
        view_case("view_unknown_key", {{"/exposur", "1"}}, "v.json: exposur: unknown key (expected format, scene"),
        view_case("view_igi_unknown_key", {{"/igi/filtre", "false"}}, "v.json: igi.filtre: unknown key (expected vpl_paths"),
        view_case("view_colour_negative", {{"/material_colors", R"([{"material": 0, "color": [0.5, -0.1, 0.5]}])"}},
                  "v.json: material_colors[0].color: must not be negative"),
        view_case("view_colour_above_one", {{"/material_colors", R"([{"material": 0, "color": [2, 0.5, 0.5]}])"}},
                  "v.json: material_colors[0].color: must be at most 1"),
        view_case("view_material_missing", {{"/material_colors", R"([{"material": 999, "color": [1, 1, 1]}])"}},
                  "v.json: material_colors[0].material: material 999 does not exist"),
        view_case("view_exposure_huge", {{"/exposure", "1e39"}}, "v.json: exposure: 1e+39 is not in [-64, 64]"),
        view_case("view_interleave", {{"/integrator", "\"igi\""}, {"/igi/interleave", "4"}}, "v.json: igi.interleave: 4 must be 1, 3 or 5"),
        view_case("view_alpha", {{"/igi/alpha", "0"}}, "v.json: igi.alpha: 0 must be in (0, 1]"),
        view_case("view_vpl_paths_negative", {{"/igi/vpl_paths", "-3"}}, "v.json: igi.vpl_paths: -3 is not an integer from 0 to 4294967295"),
        view_case("view_integrator", {{"/integrator", "\"magic\""}}, "v.json: integrator: 'magic' is not one of path, bdpt, igi"),
        view_case("view_spp_zero", {{"/spp", "0"}}, "v.json: spp: 0 is not an integer from 1 to 2147483647"),
        view_case("view_format", {{"/format", "\"candela-view-9\""}}, "v.json: format: not a Candela view"),
        view_case("view_other_scene", {{"/format", "\"candela-view-2\""}, {"/scene_fingerprint", "\"0123:1:1\""}},
                  "v.json: scene_fingerprint: the view was made on another scene (recorded as 'builtin:default'), not on builtin:default"),
        BadInput{"view_directory", "", "", "render --view . -o o.png", ".: cannot read the view: not a regular file"},
        // Output patterns and options
        BadInput{"walk_number_in_folder", "", "", "walk builtin:default --camera corridor --frames 0:2 --resolution 16x16 -o 'o%d/f.png'",
                 "-o: 'o%d/f.png': the frame number must be in the file name, not in a folder"},
        BadInput{"walk_number_too_wide", "", "", "walk builtin:default --camera corridor --frames 0:2 --resolution 16x16 -o 'f/%05000d.png'",
                 "-o: the field width in 'f/%05000d.png' is more than 20 digits"},
        BadInput{"walk_refused_leaves_no_folder", "", "", "walk builtin:default --camera attic --frames 0:2 -o 'fr/%04d.png'",
                 "builtin:default: no camera named 'attic'"},
        option_case("exposure_huge", "--exposure 1e39", "--exposure: Value 1e39 not in range -64"),
        // glTF camera animations and export (main)
        animation_case("gltf_anim_times_not_increasing", animated_gltf("LINEAR", {0, 1, 1}, std::vector<float>(9, 0)),
                       "a.gltf: animation 'shot' channel 0 (translation of node 2): key times are not strictly increasing (time 2 is 1 s, after 1 s)"),
        animation_case("gltf_anim_nan", animated_gltf("LINEAR", {0, 1}, {0, 0, 0, 1, std::nanf(""), 0}),
                       "a.gltf: animation 'shot' channel 0 (translation of node 2): output value 1 is not finite"),
        animation_case("gltf_anim_count", animated_gltf("LINEAR", {0, 1, 2}, std::vector<float>(6, 0)),
                       "a.gltf: animation 'shot' channel 0 (translation of node 2): output accessor 2 has 2 values for 3 key times (needs 3)"),
        animation_case("gltf_anim_cubic_count", animated_gltf("CUBICSPLINE", {0, 1}, std::vector<float>(6, 0)),
                       "output accessor 2 has 2 values for 2 key times (needs 6: CUBICSPLINE keeps in-tangent, value, out-tangent)"),
        animation_case("gltf_anim_rotation_type", animated_gltf("LINEAR", {0, 1}, std::vector<float>(6, 0), "rotation", "VEC3"),
                       "a.gltf: animation 'shot' channel 0 (rotation of node 2): output accessor 2 must be VEC4 float or normalised integers"),
        animation_case("gltf_anim_zero_quaternion", animated_gltf("STEP", {0, 1}, {0, 0, 0, 1, 0, 0, 0, 0}, "rotation", "VEC4"),
                       "a.gltf: animation 'shot' channel 0 (rotation of node 2): rotation 1 is a zero quaternion"),
        animation_case("gltf_anim_interpolation", animated_gltf("SMOOTH", {0, 1}, std::vector<float>(6, 0)),
                       "a.gltf: animation 'shot' channel 0 (translation of node 2): interpolation 'SMOOTH' is not LINEAR, STEP or CUBICSPLINE"),
        BadInput{"gltf_anim_path_frame_outside", "a.gltf", animated_gltf("LINEAR", {0, 1}, std::vector<float>(6, 0)),
                 "render a.gltf --camera-path shot --path-frame 31 -o o.png --spp 1 --resolution 8x8",
                 "a.gltf: camera path 'shot' runs from 0 s to 1 s (31 frames at 30 fps); frame 31 is outside it"},
        BadInput{"export_bad_extension", "", "", "export pbrt builtin:default -o scene.txt", "-o: scene.txt: unknown output format '.txt'"},
        BadInput{"export_unknown_camera", "", "", "export pbrt builtin:default --camera attic -o s.pbrt", "builtin:default: no camera named 'attic'"},
        BadInput{"export_dir_missing", "", "", "export pbrt builtin:default -o no/such/s.pbrt", "-o: no/such/s.pbrt: directory 'no/such' does not exist"},
        BadInput{"export_unknown_format", "", "", "export mitsuba builtin:default -o s.xml", "candela: export: unknown kind 'mitsuba' (kinds: pbrt)"},
        BadInput{"export_no_format", "", "", "export", "candela: export needs one of: pbrt"},
        // The surfaces main added since 53e0b2d: glTF camera paths in walk and export, walk --fps and
        // --image-every, the frame loop's options, the light cache's cut floor
        BadInput{"walk_gltf_frames_past_end", "a.gltf", animated_gltf("LINEAR", {0, 1}, std::vector<float>(6, 0)),
                 "walk a.gltf --camera-path shot --frames 0:99 --resolution 8x8 --csv f.csv",
                 "--frames: camera path 'shot' has 31 frames (1 s at 30 fps); 0:99 is past its end"},
        BadInput{"walk_gltf_fps_frames_past_end", "a.gltf", animated_gltf("LINEAR", {0, 1}, std::vector<float>(6, 0)),
                 "walk a.gltf --camera-path shot --fps 10 --frames 0:12 --resolution 8x8 --csv f.csv",
                 "--frames: camera path 'shot' has 11 frames (1 s at 10 fps); 0:12 is past its end"},
        BadInput{"walk_gltf_unknown_path", "a.gltf", animated_gltf("LINEAR", {0, 1}, std::vector<float>(6, 0)),
                 "walk a.gltf --camera-path nope --resolution 8x8 --csv f.csv", "a.gltf: no camera path named 'nope' (paths: shot)"},
        walk_option_case("walk_fps_negative", "--fps -1", "--fps: Value -1 not in range 0"),
        walk_option_case("walk_fps_huge", "--fps 1e9", "--fps: Value 1e9 not in range 0"),
        walk_option_case("walk_fps_nan", "--fps nan", "--fps: 'nan' is not a finite number"),
        walk_option_case("walk_image_every_zero", "--image-every 0", "--image-every: Value 0 not in range 1"),
        walk_option_case("walk_image_every_fraction", "--image-every 2.5", "--image-every: Value 2.5 not in range 1 to 1000000"),
        walk_option_case("walk_reuse_not_bool", "--reuse maybe", "Could not convert: --reuse = maybe"),
        walk_option_case("walk_reuse_frames_zero", "--reuse-frames 0", "--reuse-frames: 0 must be between 1 and 255"),
        walk_option_case("walk_reuse_frames_huge", "--reuse-frames 256", "--reuse-frames: 256 must be between 1 and 255"),
        walk_option_case("walk_vpl_whole_zero", "--vpl-whole 0", "--vpl-whole: 0 must be in (0, 1]"),
        walk_option_case("walk_vpl_whole_above_one", "--vpl-whole 1.5", "--vpl-whole: 1.5 must be in (0, 1]"),
        walk_option_case("walk_vpl_whole_nan", "--vpl-whole nan", "--vpl-whole: 'nan' is not a finite number"),
        walk_option_case("walk_vpl_hold_one", "--vpl-hold 1", "--vpl-hold: 1 must be in [0, 1)"),
        walk_option_case("walk_vpl_hold_negative", "--vpl-hold -0.5", "--vpl-hold: -0.5 must be in [0, 1)"),
        walk_option_case("walk_vpl_direct_huge", "--vpl-direct 2000000", "--vpl-direct: 2000000 must be between 0 and 1048576"),
        walk_option_case("walk_vpl_direct_negative", "--vpl-direct -1", "Could not convert: --vpl-direct = -1"),
        option_case("cache_cut_zero", "--cache-cut 0", "--cache-cut: Value 0 not in range 1"),
        option_case("cache_cut_huge", "--cache-cut 5000", "--cache-cut: Value 5000 not in range 1"),
        option_case("cache_cut_negative", "--cache-cut -1", "--cache-cut: Value -1 not in range 1 to 4096"),
        option_case("cache_floor_global_above_one", "--cache-floor-global 1.5", "--cache-floor-global: Value 1.5 not in range 0"),
        option_case("cache_floor_global_nan", "--cache-floor-global nan", "--cache-floor-global: 'nan' is not a finite number"),
        view_case("view_vpl_whole_zero", {{"/igi/vpl_whole", "0"}}, "v.json: igi.vpl_whole: 0 must be in (0, 1]"),
        view_case("view_vpl_hold_one", {{"/igi/vpl_hold", "1"}}, "v.json: igi.vpl_hold: 1 must be in [0, 1)"),
        view_case("view_vpl_direct_huge", {{"/igi/vpl_direct", "2000000"}}, "v.json: igi.vpl_direct: 2000000 must be between 0 and 1048576"),
        view_case("view_vpl_direct_fraction", {{"/igi/vpl_direct", "2.5"}}, "v.json: igi.vpl_direct: 2.5 is not an integer"),
        view_case("view_reuse_not_bool", {{"/igi/reuse", "1"}}, "v.json: igi.reuse: expected true or false, found 1"),
        view_case("view_reuse_frames_zero", {{"/igi/reuse_frames", "0"}}, "v.json: igi.reuse_frames: 0 must be between 1 and 255"),
        view_case("view_reuse_frames_fraction", {{"/igi/reuse_frames", "2.5"}}, "v.json: igi.reuse_frames: 2.5 is not an integer"),
        BadInput{"export_path_pose_between_keys", "s.json", kPathScene, "export pbrt s.json --camera-path p --path-time 0.5 -o s.pbrt",
                 "s.json: camera path 'p' at 0.5 s: eye and target are the same point"},
        BadInput{"export_gltf_path_frame_outside", "a.gltf", animated_gltf("LINEAR", {0, 1}, std::vector<float>(6, 0)),
                 "export pbrt a.gltf --camera-path shot --path-frame 31 -o s.pbrt",
                 "a.gltf: camera path 'shot' runs from 0 s to 1 s (31 frames at 30 fps); frame 31 is outside it"},
        BadInput{"export_unknown_path", "", "", "export pbrt builtin:default --camera-path nope -o s.pbrt",
                 "builtin:default: no camera path named 'nope'"},
        BadInput{"export_camera_and_path", "", "", "export pbrt builtin:default --camera c --camera-path p -o s.pbrt",
                 "--camera and --camera-path: give one of them"},
        BadInput{"export_path_time_alone", "", "", "export pbrt builtin:default --path-time 1 -o s.pbrt",
                 "--path-time and --path-frame need --camera-path"},
        BadInput{"export_image_quote", "", "", "export pbrt builtin:default -o s.pbrt --image 'a\"b.exr'",
                 "--image: 'a\"b.exr' holds a quote, a backslash or a control character, which a pbrt string cannot"},
        BadInput{"export_resolution_zero", "", "", "export pbrt builtin:default -o s.pbrt --resolution 0x8",
                 "--resolution: '0x8'"},
        BadInput{"mistyped_command", "", "", "renderr builtin:default", "unknown command 'renderr' (commands: render, compare, info, converge,"},
        BadInput{"no_subcommand", "", "", "", "A subcommand is required"}),
    [](const auto& param_info) { return param_info.param.name; });

// The base of the view rows above renders: each row fails for its own edit
TEST(Cli, ViewOfTheBadInputRowsRenders) {
  const fs::path dir = test::temp_dir("cli-view-base");
  std::ofstream(dir / "v.json") << view_with({});
  RunResult r = run("render --view v.json -o o.png", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "o.png"));
  std::ofstream(dir / "e.json") << R"([{"frame": 1, "light": 0, "on": false}, {"frame": 1, "material": 0, "color": [1, 0, 0]}])";
  r = run("walk builtin:default --camera corridor --frames 0:2 --resolution 16x16 --edits e.json --csv f.csv", dir);
  EXPECT_EQ(r.code, 0) << r.err;
  r = run(kWalkBase, dir);
  EXPECT_EQ(r.code, 0) << r.err;
  // The glTF and camera-path rows' bases: a walk at another rate, exports on a path's valid poses
  std::ofstream(dir / "a.gltf") << animated_gltf("LINEAR", {0, 1}, std::vector<float>(6, 0));
  r = run("walk a.gltf --camera-path shot --fps 10 --frames 0:11 --resolution 8x8 --csv f.csv", dir);
  EXPECT_EQ(r.code, 0) << r.err;
  r = run("export pbrt a.gltf --camera-path shot --path-frame 30 -o s.pbrt", dir);
  EXPECT_EQ(r.code, 0) << r.err;
  std::ofstream(dir / "s.json") << kPathScene;
  r = run("export pbrt s.json --camera-path p --path-time 0.25 -o s.pbrt", dir);
  EXPECT_EQ(r.code, 0) << r.err;
}

// The JSON scene's render section applies where the command line is silent, and the command line
// overrides it (docs/SCENE_FORMAT.md)
TEST(Cli, JsonRenderSectionAppliesUnlessTheCommandLineSaysOtherwise) {
  const fs::path dir = test::temp_dir("cli-render-section");
  std::ofstream(dir / "r.json") << R"({"include": [{"file": ")" CANDELA_SHARED_DIR
                                   R"(/scenes/cornell-box/CornellBox-Original.obj"}], "render": {"width": 12, "height": 8, "spp": 2, "max_depth": 1, "integrator": "bdpt", "light_sampler": "power"}})";
  RunResult r = run("render r.json -o a.png --stats a.json", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  nlohmann::json a = nlohmann::json::parse(slurp(dir / "a.json"));
  EXPECT_EQ(a["integrator"], "bdpt");
  EXPECT_EQ(a["light_sampler"], "power");
  EXPECT_EQ(a["max_depth"], 1);
  EXPECT_EQ(a["spp"], 2);
  EXPECT_EQ(a["resolution"][0], 12);
  r = run("render r.json -o b.png --stats b.json --integrator path --light-sampler uniform --max-depth 3", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  nlohmann::json b = nlohmann::json::parse(slurp(dir / "b.json"));
  EXPECT_EQ(b["integrator"], "path");
  EXPECT_EQ(b["light_sampler"], "uniform");
  EXPECT_EQ(b["max_depth"], 3);
}

// A load that fails says only why: the warnings it gathered first (a missing material library) are
// dropped with it, so the error stays the one line
TEST(Cli, WarningsOfAFailedLoadDoNotHideTheError) {
  const fs::path dir = test::temp_dir("cli-warn-then-fail");
  // tinyobjloader warns about the unknown material; then the scene has no lights
  std::ofstream(dir / "w.obj") << "usemtl gone\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  RunResult r = run("render w.obj -o o.png --spp 1", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(line_count(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("w.obj: the scene has no lights"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
}

// Names that are not regular files (a FIFO, a directory) are refused at once, naming them: a glTF
// buffer, an image, walk edits, a view or a checkpoint that is a FIFO would otherwise block forever.
TEST(Cli, FifosAndDirectoriesAreRefusedWithoutWaiting) {
  const fs::path dir = test::temp_dir("cli-fifo");
  std::string g = gltf_with_light(R"({"type":"point","intensity":5})");
  g.replace(g.find("data:application/octet-stream;base64,"), std::string("data:application/octet-stream;base64,").size() + 48,
            "buf.bin");
  std::ofstream(dir / "f.gltf") << g;
  ASSERT_EQ(::mkfifo((dir / "buf.bin").c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo((dir / "i.png").c_str(), 0600), 0);
  for (const char* fifo : {"e.json", "v.json", "c.ckpt"}) ASSERT_EQ(::mkfifo((dir / fifo).c_str(), 0600), 0);
  fs::create_directories(dir / "d.exr");
  fs::create_directories(dir / "out.png");
  RunResult o = run("render builtin:default --spp 1 --resolution 8x8 -o out.png", dir);
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("out.png: is a directory"), std::string::npos) << o.err;
  for (const std::string args : {"render f.gltf -o o.exr --spp 1", "compare i.png i.png", "compare d.exr d.exr",
                                  "walk builtin:default --camera corridor --frames 0:1 --edits e.json --csv f.csv",
                                  "render --view v.json -o o.png", "render builtin:default --spp 1 -o o.png --resume c.ckpt"}) {
    const auto t0 = std::chrono::steady_clock::now();
    RunResult r = test::run_command("timeout 30 '" CANDELA_BINARY "' " + args, dir);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 20.0) << args;
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    EXPECT_EQ(line_count(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find("not a regular file"), std::string::npos) << args << ": " << r.err;
  }
}

// Ctrl-C (SIGINT) or SIGTERM during a time-limited render, once a pass is done (its checkpoint is the
// event waited for): the images are written with what was rendered, one line on stderr says so, and
// the exit code is 128 + the signal.
TEST(Cli, InterruptWritesWhatWasRendered) {
  for (const int sig : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(sig == SIGINT ? "SIGINT" : "SIGTERM");
    const fs::path dir = test::temp_dir("cli-interrupt");
    const pid_t pid = test::spawn_candela("render", {"render", "builtin:default", "--time", "120", "--resolution", "64x48",
                                                     "-o", "partial.exr", "--stats", "s.json", "--no-progress", "--checkpoint",
                                                     "ck.bin", "--checkpoint-every", "0"},
                                          dir);
    ASSERT_GT(pid, 0);
    ASSERT_TRUE(test::wait_until([&] { return fs::exists(dir / "ck.bin"); }, 120, pid)) << slurp(dir / "render.err");
    const auto t0 = std::chrono::steady_clock::now();
    kill(pid, sig);
    const int code = test::wait_exit(pid, 60);
    const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(code, 128 + sig);
    EXPECT_LT(waited, 30.0) << "the render did not stop soon after the signal";
    const std::string err = slurp(dir / "render.err");
    EXPECT_EQ(line_count(err), 1u) << err;
    EXPECT_NE(err.find(sig == SIGINT ? "candela: interrupted by SIGINT: wrote the" : "candela: interrupted by SIGTERM: wrote the"),
              std::string::npos)
        << err;
    Image img = read_image(dir / "partial.exr");
    double sum = 0;
    for (const Vec3f& p : img.pixels) sum += double(average(p));
    EXPECT_GT(sum, 0.0);
    nlohmann::json stats = nlohmann::json::parse(slurp(dir / "s.json"));
    EXPECT_EQ(stats["interrupted"], true);
    // At least the pass whose checkpoint we waited for: every pixel has a sample
    EXPECT_GE(stats["spp"].get<uint64_t>(), 1u);
    EXPECT_GE(stats["samples"].get<uint64_t>(), 64u * 48u);
  }
}

}  // namespace
}  // namespace candela
