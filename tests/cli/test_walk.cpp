// End-to-end tests of `candela walk` (apps/candela/walk.h): a still camera's frame equals
// `render --integrator igi` after as many warm-up frames, the per-frame CSV, bad input (exit code 2,
// one line on stderr naming the option or file, nothing written), and timed scene edits.
#include <gtest/gtest.h>
#include <signal.h>

#include <fmt/format.h>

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
    // walk's default is the temporal reuse, render's is not: --reuse 1 makes them the same settings
    RunResult r = run("render builtin:default --integrator igi --igi-warmup 3 --spp 1 --reuse 1 --camera " + c +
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
    RunResult r0 = run("render builtin:default --integrator igi --igi-warmup 0 --spp 1 --reuse 1 --camera " + c +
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

// The CSV reports what the frame loop did, frame by frame: its counts equal those of the same frames
// rendered here by FrameRenderer (the walk of a still camera from frame 2 is the renderer's frames 0..4).
// At a still pose with the importance PDF most paths are kept from frame to frame (the counts'
// hysteresis, per-light seeds); with --reseed-vpls none is, so vpls_kept can tell them apart.
TEST(WalkCli, CsvHasOneRowPerFrameWithTheFrameLoopsCounts) {
  const fs::path dir = test::temp_dir("walk-csv");
  RunResult w = run("walk builtin:default --camera corridor --frames 2:7 --resolution 32x24 --vpl-paths 20 --csv f.csv", dir);
  ASSERT_EQ(w.code, 0) << w.err;
  EXPECT_NE(w.out.find("f.csv"), std::string::npos) << w.out;
  const std::vector<std::string> lines = split(slurp(dir / "f.csv"), '\n');
  ASSERT_EQ(lines.size(), 6u) << "a header and 5 frames";
  const std::vector<std::string> header = split(lines[0], ',');
  std::map<std::string, size_t> col;
  for (size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  for (const char* name : {"frame", "ms_total", "vpls", "vpl_paths", "active_lights", "pdf_change", "vpls_kept", "rays",
                           "shadow_rays", "estimate_rays", "accumulated"})
    ASSERT_TRUE(col.count(name)) << "no column " << name << " in " << lines[0];

  Scene scene = load_scene("builtin:default");
  RenderOptions o;
  o.width = 32;
  o.height = 24;
  o.igi.vpl_paths = 20;
  o.igi.reuse = true;  // walk's default
  FrameRenderer fr(scene, o);
  const CameraDesc pose = scene.cameras[scene.find_camera("corridor")];
  double kept_after_first = 1;
  for (size_t r = 1; r < lines.size(); ++r) {
    const std::vector<std::string> cells = split(lines[r], ',');
    ASSERT_EQ(cells.size(), header.size()) << lines[r];
    fr.render_frame(pose);
    const FrameStats& st = fr.stats();
    EXPECT_EQ(cells[col["frame"]], std::to_string(r + 1)) << lines[r];
    EXPECT_GT(std::stod(cells[col["ms_total"]]), 0.0) << lines[r];
    EXPECT_EQ(cells[col["vpl_paths"]], std::to_string(st.vpl_paths)) << lines[r];
    // The counts are dithered per light with no sum fixing (docs/IGI.md): the budget in expectation,
    // within a few paths (lights of one path or more keep last frame's count while within one of ideal)
    EXPECT_NEAR(std::stoi(cells[col["vpl_paths"]]), 20, 4) << lines[r];
    EXPECT_EQ(cells[col["vpls"]], std::to_string(st.vpls)) << lines[r];
    EXPECT_EQ(cells[col["active_lights"]], std::to_string(st.active_lights)) << lines[r];
    EXPECT_EQ(cells[col["pdf_change"]], fmt::format("{:.6g}", st.pdf_change)) << lines[r];
    EXPECT_EQ(cells[col["vpls_kept"]], fmt::format("{:.4f}", st.vpls_kept)) << lines[r];
    EXPECT_EQ(cells[col["rays"]], std::to_string(st.rays.total_rays())) << lines[r];
    EXPECT_EQ(cells[col["shadow_rays"]], std::to_string(st.rays.shadow_rays)) << lines[r];
    EXPECT_EQ(cells[col["estimate_rays"]], std::to_string(st.estimate_rays.total_rays())) << lines[r];
    EXPECT_EQ(cells[col["accumulated"]], "1") << lines[r];
    EXPECT_GT(st.pdf_change, 0.0) << "the estimate moves the PDF at every frame";
    if (r == 1) {
      EXPECT_EQ(st.vpls_kept, 0.0) << "the first frame has no previous one";
    } else {
      kept_after_first = std::min(kept_after_first, st.vpls_kept);
    }
  }
  EXPECT_GE(kept_after_first, 0.5) << "a still camera should keep most of its VPL paths";

  RunResult reseed = run("walk builtin:default --camera corridor --frames 2:7 --resolution 32x24 --vpl-paths 20 --reseed-vpls --csv g.csv", dir);
  ASSERT_EQ(reseed.code, 0) << reseed.err;
  const std::vector<std::string> rl = split(slurp(dir / "g.csv"), '\n');
  ASSERT_EQ(rl.size(), 6u);
  for (size_t r = 1; r < rl.size(); ++r) EXPECT_EQ(split(rl[r], ',')[col["vpls_kept"]], "0.0000") << rl[r];
  // Only the CSVs were written (no -o: no frames)
  EXPECT_EQ(files_in(dir), (std::vector<std::string>{"f.csv", "g.csv"}));
}

// A walk interrupted by Ctrl-C (SIGINT to its process group, as a terminal sends it, ffmpeg included)
// or by SIGTERM, with and without --video, once some frames are written (the event waited for): the
// frames, their CSV and the video of those frames are kept, one line says so, and the exit code is
// 128 + the signal.
TEST(WalkCli, InterruptedWalkKeepsItsFramesCsvAndVideo) {
  for (const bool with_video : {false, true})
    for (const int sig : {SIGINT, SIGTERM}) {
      SCOPED_TRACE(std::string(sig == SIGINT ? "SIGINT" : "SIGTERM") + (with_video ? " with --video" : ""));
      const fs::path dir = test::temp_dir("walk-interrupt");
      std::vector<std::string> args = {"walk", "builtin:default", "--camera", "corridor", "--frames", "0:100000",
                                       "--resolution", "32x24", "-o", "fr/%05d.png"};
      if (with_video) args.insert(args.end(), {"--video", "v.mp4"});
      const pid_t pid = test::spawn_candela("walk", args, dir);
      ASSERT_GT(pid, 0);
      ASSERT_TRUE(test::wait_until([&] { return fs::exists(dir / "fr" / "00003.png"); }, 120, pid)) << slurp(dir / "walk.err");
      kill(-pid, sig);
      EXPECT_EQ(test::wait_exit(pid, 60), 128 + sig);
      const std::string err = slurp(dir / "walk.err");
      EXPECT_EQ(line_count(err), 1u) << err;
      EXPECT_NE(err.find(std::string("candela: interrupted by ") + (sig == SIGINT ? "SIGINT" : "SIGTERM") + ": kept the "),
                std::string::npos)
          << err;
      // The CSV: one row per frame written, in order
      const std::vector<std::string> lines = split(slurp(dir / "fr" / "frames.csv"), '\n');
      ASSERT_GE(lines.size(), 5u) << "a header and at least the 4 frames waited for";
      const size_t frames = lines.size() - 1;
      for (size_t r = 1; r < lines.size(); ++r) EXPECT_EQ(split(lines[r], ',')[0], std::to_string(r - 1));
      std::vector<std::string> expected;
      for (size_t f = 0; f < frames; ++f) expected.push_back(fmt::format("{:05d}.png", f));
      expected.push_back("frames.csv");
      EXPECT_EQ(files_in(dir / "fr"), expected);
      if (with_video) {
        ASSERT_TRUE(fs::exists(dir / "v.mp4")) << err;
        const RunResult probe = test::run_command(
            "ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 v.mp4", dir);
        ASSERT_EQ(probe.code, 0) << probe.err;
        EXPECT_EQ(std::stoul(probe.out), frames) << "the video holds the frames written";
      }
    }
}

// A frame that cannot be written (its name is taken by a folder) stops the walk with one line naming
// it; the frames before it and their CSV are kept.
TEST(WalkCli, AFrameThatCannotBeWrittenKeepsTheFramesBeforeItAndTheCsv) {
  const fs::path dir = test::temp_dir("walk-write-fails");
  fs::create_directories(dir / "fr" / "0003.png");
  RunResult w = run("walk builtin:default --camera corridor --frames 0:6 --resolution 32x24 -o fr/%04d.png", dir);
  EXPECT_EQ(w.code, 2) << w.err;
  EXPECT_EQ(line_count(w.err), 1u) << w.err;
  EXPECT_NE(w.err.find("fr/0003.png"), std::string::npos) << w.err;
  const std::vector<std::string> lines = split(slurp(dir / "fr" / "frames.csv"), '\n');
  ASSERT_EQ(lines.size(), 4u) << "a header and frames 0, 1, 2";
  EXPECT_EQ(files_in(dir / "fr"), (std::vector<std::string>{"0000.png", "0001.png", "0002.png", "0003.png", "frames.csv"}));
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
                "e.json"},
        WalkBad{"edits_time_without_dated_sun", "e.json", R"([{"frame": 1, "time": "16:00"}])",
                WALK "--frames 0:2 --camera office --edits e.json -o %04d.exr", "not placed by date"},
        WalkBad{"edits_bad_time", "e.json", R"([{"frame": 1, "time": "25:00"}])",
                WALK "--frames 0:2 --camera office --edits e.json -o %04d.exr", "25:00"}),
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

// The sun moved by a timed edit: the Cornell box open to the south, lit through its front by the noon
// sun; at 19:30 the sun is low in the west-northwest and its sky dimmer, so the frames after the edit
// are darker, those before it unchanged.
TEST(WalkCli, EditsMoveTheSun) {
  const fs::path dir = test::temp_dir("walk-time");
  std::ofstream(dir / "day.json") << R"({"include": [{"file": ")"
                                  << test::shared_scene("cornell-box/CornellBox-Original.obj").string() << R"("}],
    "cameras": [{"name": "front", "eye": [0, 1, 3.6], "target": [0, 1, 0], "fov": 45}],
    "sun": {"latitude": 37.87, "longitude": -122.26, "date": "2026-06-21", "time": "12:00", "utc_offset": -7},
    "environment": {"type": "sky", "resolution": 64}})";
  std::ofstream(dir / "edits.json") << R"([{"frame": 2, "time": "19:30"}])";
  const char* walk = "walk day.json --camera front --frames 0:4 --resolution 48x36 --vpl-paths 128";
  RunResult w = run(std::string(walk) + " --edits edits.json -o %04d.exr", dir);
  ASSERT_EQ(w.code, 0) << w.err;
  RunResult plain = run(std::string(walk) + " -o p%04d.exr", dir);
  ASSERT_EQ(plain.code, 0) << plain.err;
  const double m1 = image_mean(read_image(dir / "0001.exr")), m3 = image_mean(read_image(dir / "0003.exr"));
  EXPECT_EQ(image_mean(read_image(dir / "p0001.exr")), m1) << "frames before the edit are the same";
  EXPECT_GT(m1, 0.0);
  EXPECT_LT(m3, 0.7 * m1) << "the evening sun";
  EXPECT_GT(image_mean(read_image(dir / "p0003.exr")), 0.8 * m1) << "without the edit the noon sun stays";
}

}  // namespace
}  // namespace candela
