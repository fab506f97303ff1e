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
#include <thread>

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
BadInput render_section_case(const std::string& name, const std::string& key, const std::string& value) {
  return BadInput{name, "r.json",
                  R"({"include": [{"file": ")" CANDELA_SHARED_DIR R"(/scenes/cornell-box/CornellBox-Original.obj"}], "render": {")" +
                      key + "\": " + value + "}}",
                  "render r.json -o o.png --spp 1 --resolution 8x8", "r.json: render." + key};
}

BadInput gltf_case(const std::string& name, const std::string& light, const std::string& mention) {
  return BadInput{name, "l.gltf", gltf_with_light(light), "render l.gltf -o o.exr --spp 1 --resolution 8x8", mention};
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
        BadInput{"missing_file", "", "", "render nothere.gltf -o o.exr --spp 1", "nothere.gltf"},
        BadInput{"malformed_json", "bad.json", "{ \"cameras\": [ ", "render bad.json -o o.exr --spp 1", "bad.json"},
        BadInput{"malformed_gltf", "bad.gltf", "{ not gltf", "render bad.gltf -o o.exr --spp 1", "bad.gltf"},
        BadInput{"nan_vertex", "nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "render nan.obj -o o.exr --spp 1",
                 "nan.obj"},
        BadInput{"far_vertex", "far.obj", "v 1e20 1.9 0.2\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "render far.obj -o o.exr --spp 1",
                 "beyond 1e+15 m"},
        BadInput{"huge_face_index", "idx.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n",
                 "render idx.obj -o o.exr --spp 1", "idx.obj"},
        BadInput{"no_lights", "dark.obj", kCube, "render dark.obj -o o.exr --spp 1", "dark.obj"},
        BadInput{"degenerate", "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "render flat.obj -o o.exr --spp 1",
                 "flat.obj"},
        gltf_case("gltf_negative_intensity", R"({"type":"point","intensity":-5})", "l.gltf: light 0"),
        gltf_case("gltf_negative_colour", R"({"type":"point","color":[1,-1,1],"intensity":5})", "l.gltf: light 0"),
        gltf_case("gltf_spot_outer_zero", R"({"type":"spot","intensity":5,"spot":{"outerConeAngle":0}})", "outerConeAngle"),
        gltf_case("gltf_spot_outer_wide", R"({"type":"spot","intensity":5,"spot":{"outerConeAngle":2.0}})", "outerConeAngle"),
        gltf_case("gltf_spot_inner_wide",
                  R"({"type":"spot","intensity":5,"spot":{"innerConeAngle":0.7,"outerConeAngle":0.5}})", "innerConeAngle"),
        gltf_case("gltf_power_overflow", R"({"type":"point","intensity":3e38})", "more than the"),
        gltf_case("gltf_unknown_light", R"({"type":"laser","intensity":1})", "laser"),
        BadInput{"unknown_option", "", "", "render builtin:default --frobnicate 3", "--frobnicate"},
        BadInput{"bad_option_value", "", "", "render builtin:default --spp many", "--spp"},
        BadInput{"negative_spp", "", "", "render builtin:default --spp -3 -o o.exr", "--spp"},
        BadInput{"bad_resolution", "", "", "render builtin:default --resolution 12by3 -o o.exr", "--resolution"},
        BadInput{"huge_resolution", "", "", "render builtin:default --spp 1 -o o.png --resolution 99999999999x24", "99999999999x24"},
        BadInput{"zero_resolution", "", "", "render builtin:default --spp 1 -o o.png --resolution 0x10", "--resolution"},
        BadInput{"bad_tile", "", "", "render builtin:default --tile-size 7 -o o.exr", "--tile-size"},
        option_case("nan_exposure", "--exposure nan", "--exposure"),
        option_case("nan_importance_floor", "--light-sampler importance-bvh --importance-floor nan", "--importance-floor"),
        option_case("nan_importance_threshold", "--importance-threshold NaN", "--importance-threshold"),
        option_case("nan_estimate_ppp", "--estimate-ppp nan", "--estimate-ppp"),
        option_case("nan_cache_floor", "--cache-floor nan", "--cache-floor"),
        option_case("infinite_time", "--time inf", "--time"),
        option_case("negative_seed", "--seed -1", "--seed"),
        option_case("negative_threads", "--threads -2", "--threads"),
        option_case("negative_depth", "--max-depth -1", "--max-depth"),
        option_case("bad_packet", "--packet 7", "--packet"),
        option_case("checkpoint_dir_missing", "--checkpoint no/dir/x.ckpt", "no/dir"),
        option_case("resume_missing", "--resume gone.ckpt", "gone.ckpt"),
        BadInput{"resume_garbage", "junk.ckpt", "junk", "render builtin:default --spp 1 -o o.png --resume junk.ckpt", "junk.ckpt"},
        option_case("importance_in_missing", "--light-sampler importance-bvh --importance-in gone.json", "gone.json"),
        BadInput{"importance_in_garbage", "e.json", "{}",
                 "render builtin:default --spp 1 -o o.png --light-sampler importance-bvh --importance-in e.json", "e.json"},
        BadInput{"importance_in_for_cache", "e.json", "{}", "render builtin:default --spp 1 -o o.png --importance-in e.json",
                 "--importance-in"},
        option_case("importance_in_directory", "--light-sampler importance-bvh --importance-in .", "not a regular file"),
        option_case("stats_format", "--stats s.txt", "s.txt"),
        BadInput{"unknown_camera", "", "", "render builtin:default --camera attic -o o.exr --spp 1", "attic"},
        BadInput{"unknown_sampler", "", "", "render builtin:default --light-sampler magic -o o.exr", "magic"},
        BadInput{"unknown_integrator", "", "", "render builtin:default --integrator magic -o o.exr", "magic"},
        BadInput{"bad_output_format", "", "", "render builtin:default -o o.tiff --spp 1", "o.tiff"},
        BadInput{"output_dir_missing", "", "", "render builtin:default -o no/such/dir/o.exr --spp 1", "no/such/dir"},
        BadInput{"unknown_builtin", "", "", "render builtin:castle -o o.exr --spp 1", "castle"},
        BadInput{"generate_nan_share", "", "", "generate building --preset small --lights-off nan -o b.json", "--lights-off"},
        BadInput{"walk_bad_frames", "", "", "walk builtin:default --camera corridor --frames 5:2 -o %02d.png", "--frames"},
        BadInput{"info_missing", "", "", "info gone.obj", "gone.obj"},
        BadInput{"converge_no_reference", "", "", "converge builtin:default --time 1", "--reference"},
        BadInput{"compare_missing", "", "", "compare a.exr b.exr", "a.exr"},
        BadInput{"compare_format", "a.bmp", "BM", "compare a.bmp a.bmp", "a.bmp"},
        BadInput{"compare_garbage", "g.exr", "garbage", "compare g.exr g.exr", "g.exr"},
        BadInput{"output_in_proc", "", "", "render builtin:default --spp 1 --resolution 8x8 -o /proc/o.png", "cannot write"},
        BadInput{"compare_nan_pixels", "n.pfm", std::string("PF\n1 1\n-1\n") + std::string("\x00\x00\xc0\x7f\x00\x00\x80\x3f\x00\x00\x80\x3f", 12),
                 "compare n.pfm n.pfm", "NaN or infinite"},
        estimate_case("estimate_negative_samples", "samples", "-3", "per_light[0].samples"),
        estimate_case("estimate_huge_visibility", "nee_visible", "1e308", "per_light[0]"),
        estimate_case("estimate_visible_above_unoccluded", "nee_visible", "5", "exceeds nee_unoccluded"),
        estimate_case("estimate_negative_sum", "sum", "-1", "per_light[0]"),
        estimate_case("estimate_string", "sum", "\"x\"", "e.json"),
        render_section_case("render_section_integrator", "integrator", "\"magic\""),
        render_section_case("render_section_sampler", "light_sampler", "\"magic\""),
        render_section_case("render_section_depth", "max_depth", "100000"),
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
        BadInput{"gltf_camera_zero_fov", "g.gltf", R"X({"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_lights_punctual"], "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}], "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0}, {"translation": [0.3, 0.3, 1], "extensions": {"KHR_lights_punctual": {"light": 0}}}, {"camera": 0, "translation": [0, 0, 3]}], "scenes": [{"nodes": [0, 1, 2]}], "scene": 0, "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 5}]}}, "cameras": [{"type": "perspective", "perspective": {"yfov": 0, "znear": 0.1}}]})X", R"X(render g.gltf -o o.png --spp 1)X", R"X(g.gltf: camera 'camera0' has field of view 0 deg)X"},
        BadInput{"glb_garbage", "g.glb", R"X(glTFxxxxgarbage)X", R"X(render g.glb -o o.png --spp 1)X", R"X(g.glb: Too short data size for glTF Binary.)X"},
        BadInput{"json_include_missing", "s.json", R"X({"include":[{"file":"none.obj"}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: include[0]: none.obj: no such file)X"},
        BadInput{"json_matrix_15", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj","matrix":[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0]}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: include[0].matrix: expected 16 numbers ()X"},
        BadInput{"json_camera_fov_zero", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],"cameras":[{"eye":[0,1,3],"target":[0,1,0],"fov":0}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: cameras[0].fov: must be in (0, 180) degr)X"},
        BadInput{"json_camera_eye_is_target", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],"cameras":[{"eye":[0,1,0],"target":[0,1,0]}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: cameras[0]: eye and target are the same)X"},
        BadInput{"json_camera_far", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],"cameras":[{"eye":[2e18,1,0],"target":[0,1,0]}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: camera 'camera0' lies beyond 1e+15 m fro)X"},
        BadInput{"json_point_negative", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],"lights":[{"type":"point","position":[0,1,0],"intensity":-2}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: lights[0].intensity: must not be negativ)X"},
        BadInput{"json_point_overflow", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],"lights":[{"type":"point","position":[0,1,0],"intensity":3e38}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: light 0 emits inf W, more than the 1e+30)X"},
        BadInput{"json_quad_zero_edge", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],"lights":[{"type":"quad","corner":[0,1,0],"edge1":[0,0,0],"edge2":[0,0,1],"radiance":1}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: lights[0]: edge1 and edge2 span no area)X"},
        BadInput{"json_unknown_key", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],"camras":[]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: unknown top-level key 'camras' (expected)X"},
        BadInput{"json_include_scale_huge", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj","transform":{"scale":1e30}}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: mesh 'floor': vertex 0 lies beyond 1e+15)X"},
        BadInput{"json_path_keys_decreasing", "s.json", R"X({"include":[{"file":")X" CANDELA_SHARED_DIR R"X(/scenes/cornell-box/CornellBox-Original.obj"}],"camera_paths":[{"name":"p","keys":[{"time":1,"eye":[0,1,3],"target":[0,1,0]},{"time":0,"eye":[0,1,2],"target":[0,1,0]}]}]})X", R"X(render s.json -o o.png --spp 1)X", R"X(s.json: camera_paths[0].keys[1].time: times must)X"},
        BadInput{"walk_unknown_path", "", "", R"X(walk builtin:default --camera-path nope -o %02d.png)X", R"X(builtin:default: no camera path named 'nope' (pa)X"},
        BadInput{"walk_edits_missing", "", "", R"X(walk builtin:default --camera corridor --frames 0:2 --edits none.json -o %02d.png)X", R"X(none.json: cannot read the edits file)X"},
        BadInput{"walk_pattern_without_int", "", "", R"X(walk builtin:default --camera corridor --frames 0:2 -o frame.png)X", R"X(-o: 'frame.png' must hold exactly one integer co)X"},
        BadInput{"converge_reference_missing", "", "", R"X(converge builtin:default --reference none.exr --time 1)X", R"X(none.exr: cannot read image: No such file or dir)X"},
        BadInput{"master_bad_format", "", "", R"X(master builtin:default -o m.png --spp 4 --yes)X", R"X(-o: m.png: unknown output format '.png' (use .ex)X"},
        BadInput{"generate_unknown_preset", "", "", R"X(generate building --preset castle -o b.json)X", R"X(--preset: castle not in {small,erw10,ellipse,con)X"},
        BadInput{"info_unknown_camera", "", "", R"X(info builtin:default --camera attic)X", R"X(builtin:default: no camera named 'attic' (camera)X"},
        BadInput{"render_view_missing", "", "", R"X(render --view none.json -o o.png)X", R"X(none.json: cannot read the view (no such file))X"},
        BadInput{"render_path_time_outside", "", "", R"X(render builtin:default --camera-path tour --path-time 1e9 -o o.png --spp 1)X", R"X(builtin:default: no camera path named 'tour' (pa)X"},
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
        BadInput{"export_dir_missing", "", "", "export pbrt builtin:default -o no/such/s.pbrt", "no/such"},
        BadInput{"export_unknown_format", "", "", "export mitsuba builtin:default -o s.xml", "candela: export: unknown kind 'mitsuba' (kinds: pbrt)"},
        BadInput{"export_no_format", "", "", "export", "candela: export needs one of: pbrt"},
        BadInput{"mistyped_command", "", "", "renderr builtin:default", "unknown command 'renderr'"},
        BadInput{"no_subcommand", "", "", "", "subcommand"}),
    [](const auto& param_info) { return param_info.param.name; });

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
// buffer or an image that is a FIFO would otherwise block forever.
TEST(Cli, FifosAndDirectoriesAreRefusedWithoutWaiting) {
  const fs::path dir = test::temp_dir("cli-fifo");
  std::string g = gltf_with_light(R"({"type":"point","intensity":5})");
  g.replace(g.find("data:application/octet-stream;base64,"), std::string("data:application/octet-stream;base64,").size() + 48,
            "buf.bin");
  std::ofstream(dir / "f.gltf") << g;
  ASSERT_EQ(::mkfifo((dir / "buf.bin").c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo((dir / "i.png").c_str(), 0600), 0);
  fs::create_directories(dir / "d.exr");
  fs::create_directories(dir / "out.png");
  RunResult o = run("render builtin:default --spp 1 --resolution 8x8 -o out.png", dir);
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("out.png: is a directory"), std::string::npos) << o.err;
  for (const std::string args : {"render f.gltf -o o.exr --spp 1", "compare i.png i.png", "compare d.exr d.exr"}) {
    const auto t0 = std::chrono::steady_clock::now();
    RunResult r = test::run_command("timeout 30 '" CANDELA_BINARY "' " + args, dir);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 20.0) << args;
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    EXPECT_EQ(line_count(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find("not a regular file"), std::string::npos) << args << ": " << r.err;
  }
}

// Ctrl-C during a time-limited render: the images are written with what was rendered, exit code 130.
TEST(Cli, InterruptWritesWhatWasRendered) {
  fs::path dir = test::temp_dir("cli-sigint");
  pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (chdir(dir.c_str()) != 0) _exit(99);
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    execl(CANDELA_BINARY, CANDELA_BINARY, "render", "builtin:default", "--time", "120", "--resolution", "64x48", "-o",
          "partial.exr", "--stats", "s.json", static_cast<char*>(nullptr));
    _exit(98);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  kill(pid, SIGINT);
  int status = 0;
  auto t0 = std::chrono::steady_clock::now();
  waitpid(pid, &status, 0);
  double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  EXPECT_LT(waited, 30.0) << "the render did not stop soon after Ctrl-C";
  Image img = read_image(dir / "partial.exr");
  double sum = 0;
  for (const Vec3f& p : img.pixels) sum += double(average(p));
  EXPECT_GT(sum, 0.0);
  nlohmann::json stats = nlohmann::json::parse(slurp(dir / "s.json"));
  EXPECT_EQ(stats["interrupted"], true);
  EXPECT_GT(stats["samples"].get<uint64_t>(), 0u);
}

}  // namespace
}  // namespace candela
