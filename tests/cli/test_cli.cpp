// End-to-end tests of the candela executable: renders, compare, info, --help, every kind of bad input
// (one line on stderr, exit code 2, no output file), and Ctrl-C writing what was rendered.
#include <gtest/gtest.h>
#include <signal.h>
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

struct BadInput {
  const char* name;
  const char* setup_file;     // file to create in the working directory (name=content), or nullptr
  const char* setup_content;
  const char* args;
  const char* must_mention;   // the message must name this (file or option)
};

class CliBadInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(CliBadInput, OneLineExitTwoNoOutput) {
  const BadInput& c = GetParam();
  fs::path dir = test::temp_dir(std::string("cli-bad-") + c.name);
  if (c.setup_file) std::ofstream(dir / c.setup_file) << c.setup_content;
  auto before = files_in(dir);
  RunResult r = run(c.args, dir);
  EXPECT_EQ(r.code, 2) << c.args << "\nstderr: " << r.err;
  EXPECT_EQ(line_count(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find(c.must_mention), std::string::npos) << r.err;
  EXPECT_EQ(files_in(dir), before) << "output left behind";
}

constexpr const char* kCube =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";

INSTANTIATE_TEST_SUITE_P(
    All, CliBadInput,
    ::testing::Values(
        BadInput{"missing_file", nullptr, nullptr, "render nothere.gltf -o o.exr --spp 1", "nothere.gltf"},
        BadInput{"malformed_json", "bad.json", "{ \"cameras\": [ ", "render bad.json -o o.exr --spp 1", "bad.json"},
        BadInput{"malformed_gltf", "bad.gltf", "{ not gltf", "render bad.gltf -o o.exr --spp 1", "bad.gltf"},
        BadInput{"nan_vertex", "nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "render nan.obj -o o.exr --spp 1",
                 "nan.obj"},
        BadInput{"no_lights", "dark.obj", kCube, "render dark.obj -o o.exr --spp 1", "dark.obj"},
        BadInput{"degenerate", "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "render flat.obj -o o.exr --spp 1",
                 "flat.obj"},
        BadInput{"unknown_option", nullptr, nullptr, "render builtin:default --frobnicate 3", "--frobnicate"},
        BadInput{"bad_option_value", nullptr, nullptr, "render builtin:default --spp many", "--spp"},
        BadInput{"negative_spp", nullptr, nullptr, "render builtin:default --spp -3 -o o.exr", "--spp"},
        BadInput{"bad_resolution", nullptr, nullptr, "render builtin:default --resolution 12by3 -o o.exr", "--resolution"},
        BadInput{"bad_tile", nullptr, nullptr, "render builtin:default --tile-size 7 -o o.exr", "--tile-size"},
        BadInput{"unknown_camera", nullptr, nullptr, "render builtin:default --camera attic -o o.exr --spp 1", "attic"},
        BadInput{"unknown_sampler", nullptr, nullptr, "render builtin:default --light-sampler magic -o o.exr", "magic"},
        BadInput{"unknown_integrator", nullptr, nullptr, "render builtin:default --integrator magic -o o.exr", "magic"},
        BadInput{"bad_output_format", nullptr, nullptr, "render builtin:default -o o.tiff --spp 1", "o.tiff"},
        BadInput{"output_dir_missing", nullptr, nullptr, "render builtin:default -o no/such/dir/o.exr --spp 1", "no/such/dir"},
        BadInput{"unknown_builtin", nullptr, nullptr, "render builtin:castle -o o.exr --spp 1", "castle"},
        BadInput{"compare_missing", nullptr, nullptr, "compare a.exr b.exr", "a.exr"},
        BadInput{"compare_garbage", "g.exr", "garbage", "compare g.exr g.exr", "g.exr"},
        BadInput{"no_subcommand", nullptr, nullptr, "", "subcommand"}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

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
