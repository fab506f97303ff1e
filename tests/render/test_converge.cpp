// Error over time against a master image: the log-log interpolation and equal-time ratios on synthetic
// curves, measure_convergence on the furnace against a reference rendered here, the plot renderer, and
// `candela converge` / `candela master` end to end through the binary (outputs, bad input: exit 2).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "apps/candela/converge.h"
#include "core/error.h"
#include "film/image.h"
#include "plot/plot.h"
#include "render/renderer.h"
#include "scene/loaders.h"
#include "support/test_support.h"

namespace candela::converge_test {

namespace fs = std::filesystem;

// Cumulative spp after each pass of the renderer's schedule 1, 1, 2, 4, 8, 16, 16, ...
uint32_t spp_after_pass(size_t pass) {
  uint32_t done = 0, size = 1;
  for (size_t p = 0; p <= pass; ++p) {
    done += size;
    if (p >= 1 && size < 16) size *= 2;
  }
  return done;
}

ConvergeCurve power_law(const std::string& name, double c, std::vector<double> times) {
  ConvergeCurve curve{name, "path", {}};
  uint32_t spp = 0;
  for (double t : times) curve.points.push_back({t, ++spp, c / std::sqrt(t), 0.0});
  return curve;
}

// Interpolation and ratios

TEST(Converge, InterpolationIsExactForPowerLaws) {
  const std::vector<double> xs{0.1, 0.4, 1.6, 6.4};
  std::vector<double> ys;
  for (double x : xs) ys.push_back(3.0 / std::sqrt(x));
  for (double x : {0.1, 0.2, 0.4, 1.0, 1.6, 5.0, 6.4}) {
    auto y = interpolate_log_log(xs, ys, x);
    ASSERT_TRUE(y) << x;
    EXPECT_NEAR(*y, 3.0 / std::sqrt(x), 1e-12 * 3.0 / std::sqrt(x)) << x;
  }
  // A curve that is not a power law is interpolated along the straight log-log segment, not linearly.
  auto mid = interpolate_log_log({1.0, 100.0}, {1.0, 100.0}, 10.0);
  ASSERT_TRUE(mid);
  EXPECT_NEAR(*mid, 10.0, 1e-12);
  // No extrapolation, nothing from nothing.
  EXPECT_FALSE(interpolate_log_log(xs, ys, 0.05));
  EXPECT_FALSE(interpolate_log_log(xs, ys, 6.5));
  EXPECT_FALSE(interpolate_log_log({}, {}, 1.0));
  EXPECT_FALSE(interpolate_log_log({1.0, 2.0}, {1.0}, 1.0));
  // Repeated times: the last point at that time; a zero error falls back to linear interpolation.
  EXPECT_EQ(*interpolate_log_log({1.0, 1.0, 2.0}, {5.0, 4.0, 2.0}, 1.0), 4.0);
  EXPECT_NEAR(*interpolate_log_log({1.0, 2.0}, {0.0, 2.0}, 1.5), 1.0, 1e-12);
  EXPECT_TRUE(std::isnan(*interpolate_log_log({1.0, 2.0}, {NAN, 2.0}, 1.5)));
}

TEST(Converge, EqualTimeRatiosAtTheSmallestFinalTime) {
  // Sampled at different times, ending at different times: compared at 1.1 s, the first curve to end.
  std::vector<ConvergeCurve> curves{power_law("a", 2.0, {0.1, 0.3, 1.1}), power_law("b", 1.0, {0.2, 0.5, 1.0, 1.5}),
                                    power_law("c", 4.0, {0.05, 2.0})};
  auto t = common_time(curves);
  ASSERT_TRUE(t);
  EXPECT_DOUBLE_EQ(*t, 1.1);
  EXPECT_NEAR(*rmse_at(curves[1], 1.1), 1.0 / std::sqrt(1.1), 1e-12);
  std::vector<EqualTimeRatio> r = equal_time_ratios(curves);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].numerator, "a");
  EXPECT_EQ(r[0].denominator, "b");
  EXPECT_NEAR(r[0].ratio, 2.0, 1e-9);
  EXPECT_EQ(r[1].denominator, "c");
  EXPECT_NEAR(r[1].ratio, 0.5, 1e-9);
  EXPECT_EQ(r[2].numerator, "b");
  EXPECT_NEAR(r[2].ratio, 0.25, 1e-9);
  EXPECT_DOUBLE_EQ(r[2].seconds, 1.1);

  const std::string summary = convergence_summary(curves);
  EXPECT_NE(summary.find("a/b 2 "), std::string::npos) << summary;
  EXPECT_NE(summary.find("a/c 0.5 "), std::string::npos) << summary;
  EXPECT_NE(summary.find("b/c 0.25 "), std::string::npos) << summary;
  EXPECT_NE(summary.find("time x4"), std::string::npos) << summary;  // 2^2

  // Curves that do not overlap in time have no equal-time comparison.
  std::vector<ConvergeCurve> apart{power_law("early", 1.0, {0.1, 0.2}), power_law("late", 1.0, {0.5, 1.0})};
  EXPECT_FALSE(common_time(apart));
  EXPECT_TRUE(equal_time_ratios(apart).empty());
  EXPECT_NE(convergence_summary(apart).find("do not overlap"), std::string::npos);
  EXPECT_FALSE(common_time({}));
}

TEST(Converge, FormatDuration) {
  EXPECT_EQ(format_duration(0.42), "0.4 s");
  EXPECT_EQ(format_duration(42.2), "42 s");
  EXPECT_EQ(format_duration(750), "12 min 30 s");
  EXPECT_EQ(format_duration(2 * 3600 + 5 * 60 + 10), "2 h 05 min");
}

// Measuring on the furnace

Image furnace_reference(int size, uint32_t spp) {
  Scene scene = load_scene("builtin:furnace");
  RenderOptions o;
  o.width = o.height = size;
  o.spp = int(spp);
  o.seed = 12345;
  return render(scene, o).image();
}

TEST(Converge, ErrorFallsOverTimeOnTheFurnace) {
  const Image reference = furnace_reference(16, 1024);
  Scene scene = load_scene("builtin:furnace");
  fs::path dir = test::temp_dir("converge-measure");
  ConvergeSettings s;
  s.render.width = s.render.height = 16;
  s.render.seed = 1;
  s.light_samplers = {"uniform", "power"};
  s.seconds = 0.15;
  s.images_dir = dir;
  size_t reported = 0;
  s.on_point = [&](const std::string&, const ConvergePoint&) { ++reported; };
  ConvergeResult r = measure_convergence(scene, reference, s);
  EXPECT_FALSE(r.interrupted);
  ASSERT_EQ(r.curves.size(), 2u);
  size_t points = 0;
  for (const ConvergeCurve& c : r.curves) {
    SCOPED_TRACE(c.light_sampler);
    EXPECT_EQ(c.integrator, "path");
    ASSERT_GE(c.points.size(), 2u);
    points += c.points.size();
    for (size_t i = 0; i < c.points.size(); ++i) {
      EXPECT_EQ(c.points[i].spp, spp_after_pass(i)) << i;
      EXPECT_GT(c.points[i].rmse, 0.0);
      EXPECT_GT(c.points[i].relmse, 0.0);
      if (i > 0) {
        EXPECT_GE(c.points[i].seconds, c.points[i - 1].seconds);
      }
    }
    EXPECT_GE(c.points.back().seconds, s.seconds);
    EXPECT_LT(c.points.back().rmse, c.points.front().rmse);
    EXPECT_LT(c.points.back().rmse, 0.5 * c.points.front().rmse);  // many times the samples
    // Only the last pass reaches the time: whole passes, stopped at the first one past it.
    for (size_t i = 0; i + 1 < c.points.size(); ++i) EXPECT_LT(c.points[i].seconds, s.seconds);
    Image final_image = read_image(dir / (c.light_sampler + ".exr"));
    EXPECT_EQ(final_image.width, 16);
    EXPECT_TRUE(fs::exists(dir / (c.light_sampler + ".png")));
  }
  EXPECT_EQ(reported, points);
  std::vector<EqualTimeRatio> ratios = equal_time_ratios(r.curves);
  ASSERT_EQ(ratios.size(), 1u);
  EXPECT_TRUE(std::isfinite(ratios[0].ratio) && ratios[0].ratio > 0) << ratios[0].ratio;

  // The CSV: the header, then one row per pass.
  write_convergence_csv(dir / "c.csv", r.curves);
  std::ifstream in(dir / "c.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "light_sampler,integrator,seconds,spp,rmse,relmse,rmse_raw");
  size_t rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, points);
}

TEST(Converge, BadInputThrowsBeforeRendering) {
  Scene scene = load_scene("builtin:furnace");
  ConvergeSettings s;
  s.render.width = s.render.height = 8;
  s.light_samplers = {"uniform", "bogus"};
  s.seconds = 0.1;
  Image reference(8, 8, Vec3f(2.0f));
  try {
    measure_convergence(scene, reference, s);
    FAIL() << "no error for an unknown light sampler";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("'bogus'"), std::string::npos) << e.what();
  }
  s.light_samplers = {"power", "power"};
  EXPECT_THROW(measure_convergence(scene, reference, s), UserError);
  s.light_samplers = {};
  EXPECT_THROW(measure_convergence(scene, reference, s), UserError);
  s.light_samplers = {"power"};
  s.seconds = 0;
  EXPECT_THROW(measure_convergence(scene, reference, s), UserError);
  s.seconds = 0.1;
  EXPECT_THROW(measure_convergence(scene, Image(8, 9, Vec3f(2.0f)), s), UserError);
  s.render.integrator = "nope";
  EXPECT_THROW(measure_convergence(scene, reference, s), UserError);
}

TEST(Converge, TrialEstimatesTheRenderTime) {
  Scene scene = load_scene("builtin:furnace");
  RenderOptions o;
  o.width = o.height = 16;
  RenderTimeEstimate e = estimate_render_time(scene, o, 4);
  EXPECT_FALSE(e.interrupted);
  EXPECT_EQ(e.trial_spp, 4u);
  EXPECT_GT(e.seconds_per_spp, 0.0);
  EXPECT_GE(e.setup_seconds, 0.0);
  EXPECT_NEAR(e.seconds(1000) - e.seconds(0), 1000 * e.seconds_per_spp, 1e-9);
}

// The plot

size_t count_colour(const Image& img, Vec3f c, float tolerance = 0.0f) {
  size_t n = 0;
  for (const Vec3f& p : img.pixels)
    n += std::abs(p.x - c.x) <= tolerance && std::abs(p.y - c.y) <= tolerance && std::abs(p.z - c.z) <= tolerance;
  return n;
}

// Columns in which colour c appears.
std::pair<int, int> column_span(const Image& img, Vec3f c) {
  int lo = img.width, hi = -1;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (img.at(x, y) == c) {
        lo = std::min(lo, x);
        hi = std::max(hi, x);
      }
  return {lo, hi};
}

TEST(Plot, DrawsSeriesInTheirColours) {
  std::vector<PlotSeries> series(2);
  series[0].name = "uniform";
  series[1].name = "power";
  for (double t = 0.01; t < 100; t *= 1.5) {
    series[0].x.push_back(t);
    series[0].y.push_back(0.5 / std::sqrt(t));
    series[1].x.push_back(t * 1.1);
    series[1].y.push_back(0.1 / std::sqrt(t));
  }
  PlotOptions o;
  o.width = 480;
  o.height = 320;
  o.title = "RMSE over time";
  Image img = plot_lines(series, o);
  ASSERT_EQ(img.width, 480);
  ASSERT_EQ(img.height, 320);
  const size_t white = count_colour(img, Vec3f(1.0f)), black = count_colour(img, Vec3f(0.0f));
  EXPECT_LT(white, img.pixels.size() * 99 / 100) << "blank plot";
  EXPECT_GT(black, 500u) << "axes, ticks and text are black";
  for (size_t i = 0; i < 2; ++i) {
    SCOPED_TRACE(i);
    const Vec3f c = plot_series_colour(i);
    EXPECT_GT(count_colour(img, c), 400u);
    // The curve crosses most of the width (four decades of data over the whole x range).
    auto [lo, hi] = column_span(img, c);
    EXPECT_LT(lo, img.width / 4);
    EXPECT_GT(hi, img.width * 3 / 4);
  }
  EXPECT_NE(plot_series_colour(0), plot_series_colour(1));
  // The second curve is below the first (less error): compare the rows where each crosses the middle.
  const int mid = img.width / 2;
  int row0 = -1, row1 = -1;
  for (int y = 0; y < img.height; ++y) {
    if (row0 < 0 && img.at(mid, y) == plot_series_colour(0)) row0 = y;
    if (row1 < 0 && img.at(mid, y) == plot_series_colour(1)) row1 = y;
  }
  ASSERT_GE(row0, 0);
  ASSERT_GE(row1, 0);
  EXPECT_LT(row0, row1);  // rows grow downwards

  // Through a PNG file the 8-bit sRGB palette colours survive.
  fs::path dir = test::temp_dir("plot");
  write_image(dir / "plot.png", img);
  Image back = read_image(dir / "plot.png");
  EXPECT_EQ(back.width, 480);
  EXPECT_GT(count_colour(back, plot_series_colour(1), 1e-3f), 400u);
}

TEST(Plot, LinearAxesAndDegenerateData) {
  std::vector<PlotSeries> series(3);
  series[0] = {"line", {-1, 0, 1, 2}, {-5, 0, 5, 10}};
  series[1] = {"one point", {0.5}, {2.5}};
  series[2] = {"gaps", {0, 1, NAN, 2}, {1, INFINITY, 2, 3}};
  PlotOptions o;
  o.width = 200;
  o.height = 150;
  o.x = {"x", false};
  o.y = {"y", false};
  Image img = plot_lines(series, o);
  EXPECT_EQ(img.width, 200);
  for (size_t i = 0; i < 3; ++i) EXPECT_GT(count_colour(img, plot_series_colour(i)), 4u) << i;

  // Log axes drop what they cannot show; an empty plot still draws its frame.
  PlotOptions l;
  Image empty = plot_lines({{"none", {}, {}}, {"negative", {-1, 0}, {1, 2}}}, l);
  EXPECT_EQ(empty.width, 800);
  EXPECT_GT(count_colour(empty, Vec3f(0.0f)), 100u);
  // A flat series over less than a decade still gets a range and labels.
  Image flat = plot_lines({{"flat", {1, 2, 3}, {0.5, 0.5, 0.5}}}, l);
  EXPECT_GT(count_colour(flat, plot_series_colour(0)), 100u);

  PlotOptions tiny;
  tiny.width = tiny.height = 32;
  EXPECT_THROW(plot_lines(series, tiny), UserError);
  EXPECT_THROW(plot_lines({{"bad", {1, 2}, {1}}}, l), UserError);
  PlotOptions bad_range;
  bad_range.y.min = -1;
  bad_range.y.max = 1;
  EXPECT_THROW(plot_lines(series, bad_range), UserError);
}

TEST(Plot, Text) {
  EXPECT_EQ(text_width("", 1), 0);
  EXPECT_EQ(text_width("ab", 1), 11);
  EXPECT_EQ(text_width("ab", 2), 22);
  Image img(40, 20, Vec3f(1.0f));
  draw_text(img, 2, 3, "E1", Vec3f(0.0f), 2);
  size_t inside = 0, outside = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      if (img.at(x, y) != Vec3f(0.0f)) continue;
      const bool in_box = x >= 2 && x < 2 + text_width("E1", 2) && y >= 3 && y < 3 + 14;
      ++(in_box ? inside : outside);
    }
  EXPECT_GT(inside, 40u);
  EXPECT_EQ(outside, 0u);
  EXPECT_EQ(img.at(2, 3), Vec3f(0.0f));  // 'E' has its top-left pixel set
  draw_text(img, -100, -100, "clipped \x01", Vec3f(0.0f), 3);  // off the image, unprintable: no crash
}

// The command line

using test::line_count;
using test::RunResult;
using test::run_candela;
using test::slurp;

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::stringstream ss(s);
  std::string part;
  while (std::getline(ss, part, sep)) parts.push_back(part);
  return parts;
}

TEST(ConvergeCli, MasterThenConverge) {
  fs::path dir = test::temp_dir("cli-converge");
  RunResult dry = run_candela("master builtin:furnace -o dry.exr --spp 64 --resolution 16x16 --dry-run", dir);
  ASSERT_EQ(dry.code, 0) << dry.err;
  EXPECT_NE(dry.out.find("estimated "), std::string::npos) << dry.out;
  EXPECT_NE(dry.out.find("for 64 spp at 16x16"), std::string::npos) << dry.out;
  EXPECT_FALSE(fs::exists(dir / "dry.exr"));

  RunResult master = run_candela("master builtin:furnace -o ref.exr --spp 512 --resolution 16x16 --seed 7 --yes", dir);
  ASSERT_EQ(master.code, 0) << master.err;
  const size_t est = master.out.find("estimated "), wrote = master.out.find("wrote ref.exr");
  ASSERT_NE(est, std::string::npos) << master.out;
  ASSERT_NE(wrote, std::string::npos) << master.out;
  EXPECT_LT(est, wrote) << "the estimate comes before the render";
  Image ref = read_image(dir / "ref.exr");
  ASSERT_EQ(ref.width, 16);
  ASSERT_EQ(ref.height, 16);

  RunResult conv = run_candela(
      "converge builtin:furnace --reference ref.exr --light-samplers uniform,power --time 0.2 --csv c.csv --plot p.png "
      "--images imgs",
      dir);
  ASSERT_EQ(conv.code, 0) << conv.err;
  EXPECT_NE(conv.out.find("uniform/power "), std::string::npos) << conv.out;
  EXPECT_NE(conv.out.find("16x16"), std::string::npos) << conv.out;

  std::vector<std::string> lines = split(slurp(dir / "c.csv"), '\n');
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(lines[0], "light_sampler,integrator,seconds,spp,rmse,relmse,rmse_raw");
  std::map<std::string, std::vector<std::vector<std::string>>> rows;
  for (size_t i = 1; i < lines.size(); ++i) {
    std::vector<std::string> f = split(lines[i], ',');
    ASSERT_EQ(f.size(), 7u) << lines[i];
    EXPECT_EQ(f[1], "path");
    rows[f[0]].push_back(f);
  }
  ASSERT_EQ(rows.size(), 2u);
  for (const auto& [name, r] : rows) {
    SCOPED_TRACE(name);
    ASSERT_GE(r.size(), 2u);
    for (size_t i = 0; i < r.size(); ++i) EXPECT_EQ(std::stoul(r[i][3]), spp_after_pass(i)) << i;
    EXPECT_GE(std::stod(r.back()[2]), 0.2);
    EXPECT_LT(std::stod(r.back()[4]), std::stod(r.front()[4]));
    EXPECT_TRUE(fs::exists(dir / "imgs" / (name + ".exr")));
  }
  Image plot = read_image(dir / "p.png");
  EXPECT_EQ(plot.width, 800);
  EXPECT_EQ(plot.height, 600);
  EXPECT_GT(count_colour(plot, plot_series_colour(0), 1e-3f), 100u);
  EXPECT_GT(count_colour(plot, plot_series_colour(1), 1e-3f), 100u);
}

TEST(ConvergeCli, BadInputIsOneLineAndExitTwo) {
  fs::path dir = test::temp_dir("cli-converge-bad");
  write_image(dir / "ref.exr", Image(16, 16, Vec3f(2.0f)));
  struct Case {
    std::string args, needle;
  };
  const std::vector<Case> cases{
      {"converge builtin:furnace --reference ref.exr --light-samplers uniform,bogus --time 0.2 --csv c.csv", "'bogus'"},
      {"converge builtin:furnace --reference ref.exr --light-samplers power,power --time 0.2 --csv c.csv", "twice"},
      {"converge builtin:furnace --reference ref.exr --resolution 8x8 --time 0.2 --csv c.csv", "ref.exr"},
      {"converge builtin:furnace --reference missing.exr --time 0.2 --csv c.csv", "missing.exr"},
      {"converge builtin:furnace --reference ref.exr --time 0 --csv c.csv", "--time"},
      {"converge builtin:furnace --reference ref.exr --time 0.2 --csv c.txt", "c.txt"},
      {"converge builtin:furnace --reference ref.exr --time 0.2 --camera nope --csv c.csv", "nope"},
      {"converge builtin:furnace --time 0.2 --csv c.csv", "--reference"},
      {"master builtin:furnace -o m.exr --light-sampler bogus", "'bogus'"},
      {"master builtin:furnace -o m.png", "m.png"},
      {"master builtin:furnace -o m.exr --spp 0", "--spp"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    RunResult r = run_candela(c.args, dir);
    EXPECT_EQ(r.code, 2) << r.out << r.err;
    EXPECT_EQ(line_count(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "c.csv"));
    EXPECT_FALSE(fs::exists(dir / "m.exr"));
    EXPECT_EQ(r.out.find("rmse"), std::string::npos) << "nothing was rendered: " << r.out;
  }
}

TEST(ConvergeCli, Help) {
  fs::path dir = test::temp_dir("cli-converge-help");
  RunResult c = run_candela("converge --help", dir);
  ASSERT_EQ(c.code, 0);
  for (const char* opt : {"--reference", "--light-samplers", "--time", "--integrator", "--camera", "--resolution", "--seed",
                          "--threads", "--max-depth", "--csv", "--plot", "--images"})
    EXPECT_NE(c.out.find(opt), std::string::npos) << opt;
  RunResult m = run_candela("master --help", dir);
  ASSERT_EQ(m.code, 0);
  for (const char* opt : {"--output", "--spp", "--light-sampler", "--dry-run", "--yes", "--resolution", "--max-depth"})
    EXPECT_NE(m.out.find(opt), std::string::npos) << opt;
}

}  // namespace candela::converge_test

namespace candela::converge_test {

// The master's noise adds its variance to every measured MSE; the correction takes it out again, but
// never claims less than a tenth of the raw error.
TEST(ConvergeNoise, CorrectionRemovesTheReferenceVariance) {
  EXPECT_DOUBLE_EQ(noise_corrected_rmse(0.5, -1), 0.5);
  EXPECT_NEAR(noise_corrected_rmse(0.5, 0.09), 0.4, 1e-12);
  EXPECT_NEAR(noise_corrected_rmse(0.1, 1.0), 0.01, 1e-12);
  EXPECT_EQ(variance_path("out/ref.exr"), std::filesystem::path("out/ref.variance.exr"));
}

}  // namespace candela::converge_test
