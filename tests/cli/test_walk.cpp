// End-to-end tests of `candela walk` (apps/candela/walk.h): a still camera's frame equals
// `render --integrator igi` after as many warm-up frames, the per-frame CSV, bad input (exit code 2,
// one line on stderr naming the option or file, nothing written), and timed scene edits.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "film/image.h"
#include "render/frame_renderer.h"
#include "scene/loaders.h"
#include "support/test_support.h"

namespace candela {
namespace {

namespace fs = std::filesystem;
using test::files_in;
using test::line_count;
using test::RunResult;
using test::slurp;

RunResult run(const std::string& args, const fs::path& dir) { return test::run_candela(args, dir); }

double image_mean(const Image& img) {
  double s = 0;
  for (const Vec3f& p : img.pixels) s += double(average(p));
  return img.pixels.empty() ? 0.0 : s / double(img.pixels.size());
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(s);
  while (std::getline(in, cell, sep)) out.push_back(cell);
  return out;
}

TEST(WalkCli, SamePoseSameFrameAsRender) {
  const fs::path dir = test::temp_dir("walk-same");
  for (const char* cam : {"doorway", "office"}) {
    const std::string c(cam);
    RunResult w = run("walk builtin:default --camera " + c + " --frames 0:4 --resolution 64x48 -o " + c + "_%04d.exr", dir);
    ASSERT_EQ(w.code, 0) << w.err;
    for (int f = 0; f < 4; ++f) EXPECT_TRUE(fs::exists(dir / (c + "_000" + std::to_string(f) + ".exr"))) << f;
    EXPECT_FALSE(fs::exists(dir / (c + "_0004.exr")));
    RunResult r = run("render builtin:default --integrator igi --igi-warmup 3 --spp 1 --camera " + c +
                          " --resolution 64x48 -o " + c + "_r.exr",
                      dir);
    ASSERT_EQ(r.code, 0) << r.err;
    const Image a = read_image(dir / (c + "_0003.exr")), b = read_image(dir / (c + "_r.exr"));
    ASSERT_EQ(a.width, 64);
    ASSERT_EQ(a.height, 48);
    ASSERT_EQ(b.pixels.size(), a.pixels.size());
    size_t differing = 0;
    for (size_t i = 0; i < a.pixels.size(); ++i) differing += a.pixels[i] == b.pixels[i] ? 0 : 1;
    EXPECT_EQ(differing, 0u) << cam << ": walk frame 3 and render after 3 warm-up frames differ";
    EXPECT_GT(image_mean(a), 0.0);
    // And the test can fail: frame 0 (the initial PDF, before any estimate) is another image, which
    // render shows with no warm-up
    const Image f0 = read_image(dir / (c + "_0000.exr"));
    size_t d0 = 0;
    for (size_t i = 0; i < a.pixels.size(); ++i) d0 += a.pixels[i] == f0.pixels[i] ? 0 : 1;
    EXPECT_GT(d0, a.pixels.size() / 4) << cam << ": frames 0 and 3 are alike, the comparison proves little";
    RunResult r0 = run("render builtin:default --integrator igi --igi-warmup 0 --spp 1 --camera " + c +
                           " --resolution 64x48 -o " + c + "_r0.exr",
                       dir);
    ASSERT_EQ(r0.code, 0) << r0.err;
    const Image b0 = read_image(dir / (c + "_r0.exr"));
    ASSERT_EQ(b0.pixels.size(), f0.pixels.size());
    differing = 0;
    for (size_t i = 0; i < f0.pixels.size(); ++i) differing += f0.pixels[i] == b0.pixels[i] ? 0 : 1;
    EXPECT_EQ(differing, 0u) << cam << ": walk frame 0 and render with no warm-up differ";
  }
}

TEST(WalkCli, CsvHasOneRowPerFrame) {
  const fs::path dir = test::temp_dir("walk-csv");
  RunResult w = run("walk builtin:default --camera corridor --frames 2:7 --resolution 32x24 --vpl-paths 20 --csv f.csv", dir);
  ASSERT_EQ(w.code, 0) << w.err;
  EXPECT_NE(w.out.find("f.csv"), std::string::npos) << w.out;
  const std::vector<std::string> lines = split(slurp(dir / "f.csv"), '\n');
  ASSERT_EQ(lines.size(), 6u) << "a header and 5 frames";
  const std::vector<std::string> header = split(lines[0], ',');
  std::map<std::string, size_t> col;
  for (size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  for (const char* name : {"frame", "ms_total", "vpls", "vpl_paths", "active_lights", "accumulated"})
    ASSERT_TRUE(col.count(name)) << "no column " << name << " in " << lines[0];
  for (size_t r = 1; r < lines.size(); ++r) {
    const std::vector<std::string> cells = split(lines[r], ',');
    ASSERT_EQ(cells.size(), header.size()) << lines[r];
    EXPECT_EQ(std::stoi(cells[col["frame"]]), int(r) + 1) << lines[r];
    EXPECT_GT(std::stod(cells[col["ms_total"]]), 0.0) << lines[r];
    // The counts are dithered per light with no sum fixing (docs/IGI.md): the budget in expectation,
    // within a few paths (lights of one path or more keep last frame's count while within one of ideal)
    EXPECT_NEAR(std::stoi(cells[col["vpl_paths"]]), 20, 4) << lines[r];
    EXPECT_GT(std::stoi(cells[col["vpls"]]), 20) << lines[r];
    EXPECT_GT(std::stoi(cells[col["active_lights"]]), 0) << lines[r];
    EXPECT_EQ(std::stoi(cells[col["accumulated"]]), 1) << lines[r];
  }
  // Only the CSV was written (no -o: no frames)
  std::vector<std::string> files = files_in(dir);
  EXPECT_EQ(files, std::vector<std::string>{"f.csv"});
}

struct WalkBad {
  const char* name;
  const char* setup_file;  // file to create in the working directory, or nullptr
  const char* setup_content;
  const char* args;
  const char* must_mention;
};

class WalkBadInput : public ::testing::TestWithParam<WalkBad> {};

TEST_P(WalkBadInput, OneLineExitTwoNoOutput) {
  const WalkBad& c = GetParam();
  const fs::path dir = test::temp_dir(std::string("walk-bad-") + c.name);
  if (c.setup_file) std::ofstream(dir / c.setup_file) << c.setup_content;
  const auto before = files_in(dir);
  RunResult r = run(c.args, dir);
  EXPECT_EQ(r.code, 2) << c.args << "\nstderr: " << r.err;
  EXPECT_EQ(line_count(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find(c.must_mention), std::string::npos) << r.err;
  EXPECT_EQ(files_in(dir), before) << "output left behind: " << c.args;
}

#define WALK "walk builtin:default --resolution 32x24 "
INSTANTIATE_TEST_SUITE_P(
    WalkCli, WalkBadInput,
    ::testing::Values(
        WalkBad{"frames_reversed", nullptr, nullptr, WALK "--camera office --frames 5:2 -o %04d.exr", "--frames"},
        WalkBad{"frames_garbage", nullptr, nullptr, WALK "--camera office --frames 3 -o %04d.exr", "--frames"},
        WalkBad{"output_no_conversion", nullptr, nullptr, WALK "--frames 0:2 --camera office -o frame.exr", "-o"},
        WalkBad{"output_two_conversions", nullptr, nullptr, WALK "--frames 0:2 --camera office -o %d_%04d.exr", "-o"},
        WalkBad{"output_bad_format", nullptr, nullptr, WALK "--frames 0:2 --camera office -o %04d.tiff", "-o"},
        WalkBad{"camera_and_path", nullptr, nullptr, WALK "--frames 0:2 --camera office --camera-path tour -o %04d.exr", "--camera"},
        WalkBad{"no_camera", nullptr, nullptr, WALK "--frames 0:2 -o %04d.exr", "--camera"},
        WalkBad{"unknown_camera", nullptr, nullptr, WALK "--frames 0:2 --camera attic -o %04d.exr", "attic"},
        WalkBad{"interleave", nullptr, nullptr, WALK "--frames 0:2 --camera office --interleave 4 -o %04d.exr", "--interleave"},
        WalkBad{"vpl_pdf", nullptr, nullptr, WALK "--frames 0:2 --camera office --vpl-pdf foo -o %04d.exr", "--vpl-pdf"},
        WalkBad{"alpha", nullptr, nullptr, WALK "--frames 0:2 --camera office --alpha 0 -o %04d.exr", "--alpha"},
        WalkBad{"vpl_paths", nullptr, nullptr, WALK "--frames 0:2 --camera office --vpl-paths 0 -o %04d.exr", "--vpl-paths"},
        WalkBad{"edits_missing", nullptr, nullptr, WALK "--frames 0:2 --camera office --edits nothere.json -o %04d.exr", "nothere.json"},
        WalkBad{"edits_bad_light", "e.json", R"([{"frame": 1, "light": 99, "on": false}])",
                WALK "--frames 0:2 --camera office --edits e.json -o %04d.exr", "e.json"},
        WalkBad{"edits_bad_material", "e.json", R"([{"frame": 1, "material": "marble", "color": [1, 0, 0]}])",
                WALK "--frames 0:2 --camera office --edits e.json -o %04d.exr", "marble"},
        WalkBad{"edits_malformed", "e.json", R"([{"frame": 1, "light": )", WALK "--frames 0:2 --camera office --edits e.json -o %04d.exr",
                "e.json"}),
    [](const auto& param_info) { return std::string(param_info.param.name); });
#undef WALK

// The light that matters most to the view (most VPL paths at frame 1 with walk's defaults) switched
// off at frame 2: frame 3 is darker than frame 1.
TEST(WalkCli, EditsSwitchLightOff) {
  const fs::path dir = test::temp_dir("walk-edits");
  uint32_t light = 0;
  {
    Scene scene = load_scene("builtin:default");
    RenderOptions o;
    o.width = 64;
    o.height = 48;
    FrameRenderer fr(scene, o);
    const CameraDesc pose = scene.cameras[scene.find_camera("office")];
    fr.render_frame(pose);
    fr.render_frame(pose);
    const std::vector<uint32_t> paths = fr.last_vpls().light_paths;
    light = uint32_t(std::max_element(paths.begin(), paths.end()) - paths.begin());
  }
  std::ofstream(dir / "edits.json") << "[{\"frame\": 2, \"light\": " << light << ", \"on\": false}]";
  RunResult w = run("walk builtin:default --camera office --frames 0:4 --resolution 64x48 --edits edits.json -o %04d.exr", dir);
  ASSERT_EQ(w.code, 0) << w.err;
  const double m1 = image_mean(read_image(dir / "0001.exr")), m3 = image_mean(read_image(dir / "0003.exr"));
  EXPECT_GT(m1, 0.0);
  EXPECT_LT(m3, 0.5 * m1) << "light " << light << " switched off at frame 2";

  // Without the edit frame 3 is about as bright as frame 1
  RunResult plain = run("walk builtin:default --camera office --frames 0:4 --resolution 64x48 -o p%04d.exr", dir);
  ASSERT_EQ(plain.code, 0) << plain.err;
  const double p3 = image_mean(read_image(dir / "p0003.exr"));
  EXPECT_GT(p3, 0.8 * m1);
  EXPECT_EQ(image_mean(read_image(dir / "p0001.exr")), m1) << "frames before the edit are the same";
}

}  // namespace
}  // namespace candela
