// Error over time against a master image: the log-log interpolation and equal-time ratios on synthetic
// curves, measure_convergence on the furnace against a reference rendered here, the plot renderer, and
// `candela converge` / `candela master` end to end through the binary (outputs, bad input: exit 2).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <tuple>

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

// Measuring against a reference

// The built-in building's doorway view, where light samplers differ (most lights behind walls, two in a
// sealed room): a uniform reference of 1024 spp.
Image doorway_reference(uint32_t spp) {
  Scene scene = load_scene("builtin:default");
  RenderOptions o;
  o.width = 32;
  o.height = 24;
  o.camera = "doorway";
  o.light_sampler = LightSamplerKind::Uniform;
  o.spp = int(spp);
  o.seed = 12345;
  o.threads = 2;
  return render(scene, o).image();
}

// measure_convergence on a scene where the strategies differ: uniform selection and the light BVH on the
// doorway view (not the cache: its learning pass, a quarter second at this size, would make the sample
// counts reached in the time depend on the machine). Checked in samples, which for fixed seeds is
// deterministic, rather than in seconds: each curve's error falls as Monte Carlo error does (16 spp at
// most half the error of 1 spp, where 1/sqrt(N) gives a quarter), and at the sample counts 8 to 64 that
// both curves reached the BVH's error is well below uniform's (measured 1.7x to 2.2x, required 1.4x;
// past 64 spp the reference's own noise, 1024 spp, narrows the gap): the curves measure the named
// strategies, not one image twice. Then the bookkeeping: the pass schedule, times that increase and
// stop at the first pass past the limit, the images and the CSV.
TEST(Converge, ErrorFallsOverTimeAndSeparatesTheSamplers) {
  const Image reference = doorway_reference(1024);
  Scene scene = load_scene("builtin:default");
  fs::path dir = test::temp_dir("converge-measure");
  ConvergeSettings s;
  s.render.width = 32;
  s.render.height = 24;
  s.render.camera = "doorway";
  s.render.seed = 1;
  s.render.threads = 2;
  s.light_samplers = {LightSamplerKind::Uniform, LightSamplerKind::Bvh};
  s.seconds = 0.3;
  s.images_dir = dir;
  size_t reported = 0;
  s.on_point = [&](const std::string&, const ConvergePoint&) { ++reported; };
  ConvergeResult r = measure_convergence(scene, reference, s);
  EXPECT_FALSE(r.interrupted);
  ASSERT_EQ(r.curves.size(), 2u);
  EXPECT_EQ(r.curves[0].light_sampler, "uniform");
  EXPECT_EQ(r.curves[1].light_sampler, "bvh");
  size_t points = 0;
  for (const ConvergeCurve& c : r.curves) {
    SCOPED_TRACE(c.light_sampler);
    EXPECT_EQ(c.integrator, "path");
    ASSERT_GE(c.points.size(), 5u) << "0.3 s should reach 16 spp at 32x24";
    points += c.points.size();
    for (size_t i = 0; i < c.points.size(); ++i) {
      EXPECT_EQ(c.points[i].spp, spp_after_pass(i)) << i;
      EXPECT_GT(c.points[i].rmse, 0.0);
      EXPECT_GT(c.points[i].relmse, 0.0);
      if (i > 0) {
        EXPECT_GE(c.points[i].seconds, c.points[i - 1].seconds);
      }
    }
    // The error falls with the samples, at about the Monte Carlo rate (spp 1 -> 16 at point 4)
    EXPECT_EQ(c.points[4].spp, 16u);
    EXPECT_LT(c.points[4].rmse, 0.5 * c.points[0].rmse) << "rmse at 1 spp " << c.points[0].rmse << ", at 16 spp "
                                                          << c.points[4].rmse;
    EXPECT_LT(c.points.back().rmse, c.points[4].rmse * (c.points.back().spp > 64 ? 0.75 : 1.0));
    EXPECT_GE(c.points.back().seconds, s.seconds);
    // Only the last pass reaches the time: whole passes, stopped at the first one past it.
    for (size_t i = 0; i + 1 < c.points.size(); ++i) EXPECT_LT(c.points[i].seconds, s.seconds);
    Image final_image = read_image(dir / (c.light_sampler + ".exr"));
    EXPECT_EQ(final_image.width, 32);
    EXPECT_TRUE(fs::exists(dir / (c.light_sampler + ".png")));
  }
  // At equal samples the BVH beats uniform selection clearly (points 3 .. 7 are 8 .. 64 spp)
  const ConvergeCurve &uni = r.curves[0], &bvh = r.curves[1];
  for (size_t i = 3; i < std::min({uni.points.size(), bvh.points.size(), size_t(8)}); ++i)
    EXPECT_GT(uni.points[i].rmse, 1.4 * bvh.points[i].rmse)
        << "at " << uni.points[i].spp << " spp: uniform " << uni.points[i].rmse << ", bvh " << bvh.points[i].rmse;
  EXPECT_EQ(reported, points);
  std::vector<EqualTimeRatio> ratios = equal_time_ratios(r.curves);
  ASSERT_EQ(ratios.size(), 1u);
  EXPECT_TRUE(std::isfinite(ratios[0].ratio) && ratios[0].ratio > 0) << ratios[0].ratio;

  // The CSV: the header, then one row per pass.
  write_convergence_csv(dir / "c.csv", r.curves);
  std::ifstream in(dir / "c.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "light_sampler,integrator,seconds,spp,rmse,relmse,rmse_raw,worst_pixel_share,mean_abs_error");
  size_t rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, points);
}

TEST(Converge, BadInputThrowsBeforeRendering) {
  Scene scene = load_scene("builtin:furnace");
  ConvergeSettings s;
  s.render.width = s.render.height = 8;
  s.seconds = 0.1;
  Image reference(8, 8, Vec3f(2.0f));
  // Names are read before measuring (converge's --light-samplers)
  try {
    parse_light_sampler_list({"uniform", "bogus"});
    FAIL() << "no error for an unknown light sampler";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("'bogus'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_light_sampler_list({"power", "power"}), UserError);
  EXPECT_THROW(parse_light_sampler_list({}), UserError);
  s.light_samplers = {LightSamplerKind::Power, LightSamplerKind::Power};
  EXPECT_THROW(measure_convergence(scene, reference, s), UserError);
  s.light_samplers = {};
  EXPECT_THROW(measure_convergence(scene, reference, s), UserError);
  s.light_samplers = {LightSamplerKind::Power};
  s.seconds = 0;
  EXPECT_THROW(measure_convergence(scene, reference, s), UserError);
  s.seconds = 0.1;
  EXPECT_THROW(measure_convergence(scene, Image(8, 9, Vec3f(2.0f)), s), UserError);
  EXPECT_THROW(parse_converge_integrator("nope"), UserError);  // converge's --integrator
}

// What `master` promises with its trial: that a render of N spp will take about e.seconds(N). Checked
// in samples against a real render: the render gets the time the trial predicts for N spp
// (e.seconds(N) less the BVH build, which the renderer's time limit does not count) as its time limit,
// and must reach N within a factor of two (passes are whole, up to 16 spp). With master's default light
// sampler, the cache, the learning pass is a fixed setup cost; N is chosen where the trial says setup
// and passes take equal time (about 100 spp on the doorway view at 32x24), so both halves of the model
// matter: a setup left out would let the render stop about when its passes begin (far fewer than N/2
// spp), and a slope that absorbed the setup (setup / 4 per spp) would give it tens of times N.
// Wall-clock time underlies both, so a change of machine load between trial and render could mislead
// one attempt: the test passes when one of three (trial, render) attempts agrees.
TEST(Converge, TrialPredictsTheSamplesARenderReaches) {
  Scene scene = load_scene("builtin:default");
  RenderOptions o;
  o.width = 32;
  o.height = 24;
  o.camera = "doorway";
  o.light_sampler = LightSamplerKind::Cache;
  o.threads = 2;
  {
    RenderOptions warm = o;  // thread pool and caches warm before the first trial
    warm.spp = 1;
    render(scene, warm);
  }
  std::ostringstream attempts;
  bool agreed = false;
  for (int attempt = 0; attempt < 3 && !agreed; ++attempt) {
    RenderTimeEstimate e = estimate_render_time(scene, o, 4);
    ASSERT_FALSE(e.interrupted);
    EXPECT_EQ(e.trial_spp, 4u);
    ASSERT_GT(e.seconds_per_spp, 0.0);
    EXPECT_GE(e.setup_seconds, 0.0);
    EXPECT_NEAR(e.seconds(1000) - e.seconds(0), 1000 * e.seconds_per_spp, 1e-9);
    const uint32_t target =
        uint32_t(std::clamp(std::lround(e.setup_seconds / e.seconds_per_spp), long(16), long(4096)));
    RenderOptions timed = o;
    timed.spp = 0;  // the time decides
    timed.time_seconds = e.seconds(target) - e.accel_seconds;
    timed.seed = uint64_t(attempt) + 1;
    const RenderResult r = render(scene, timed);
    attempts << "\n  setup " << e.setup_seconds << " s, " << e.seconds_per_spp << " s per spp: " << target << " spp in "
             << timed.time_seconds << " s; the render reached " << r.spp_completed << " spp in " << r.render_seconds
             << " s";
    agreed = r.spp_completed >= target / 2 && r.spp_completed <= 2 * target + 16;
  }
  EXPECT_TRUE(agreed) << "the trial's prediction missed the real render by more than 2x:" << attempts.str();
}

// The plot

size_t count_colour(const Image& img, Vec3f c, float tolerance = 0.0f) {
  size_t n = 0;
  for (const Vec3f& p : img.pixels)
    n += std::abs(p.x - c.x) <= tolerance && std::abs(p.y - c.y) <= tolerance && std::abs(p.z - c.z) <= tolerance;
  return n;
}

bool near_colour(Vec3f p, Vec3f c, float tolerance) {
  return std::abs(p.x - c.x) <= tolerance && std::abs(p.y - c.y) <= tolerance && std::abs(p.z - c.z) <= tolerance;
}

// Text and the frame are black with anti-aliased edges: ink is anything darker than a mid grey (the grid
// is sRGB 225, linear 0.75).
bool ink(Vec3f p) { return std::max({p.x, p.y, p.z}) < 0.3f; }

// Pixels [x0, x1) x [y0, y1).
struct Box {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool contains(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
};

// The inside of the axes: the frame is a one-pixel black rectangle, the only black line longer than half
// the image in either direction.
std::optional<Box> find_frame(const Image& img) {
  const Vec3f black(0.0f);
  int top = -1, bottom = -1, left = -1, right = -1;
  for (int y = 0; y < img.height; ++y) {
    int n = 0;
    for (int x = 0; x < img.width; ++x) n += img.at(x, y) == black;
    if (n > img.width / 2) {
      if (top < 0) top = y;
      bottom = y;
    }
  }
  for (int x = 0; x < img.width; ++x) {
    int n = 0;
    for (int y = 0; y < img.height; ++y) n += img.at(x, y) == black;
    if (n > img.height / 2) {
      if (left < 0) left = x;
      right = x;
    }
  }
  if (top < 0 || left < 0 || bottom - top < 2 || right - left < 2) return std::nullopt;
  return Box{left + 1, top + 1, right, bottom};
}

// The bounding box of the pixels in `region` that satisfy `pred`; empty (x1 <= x0) when there are none.
template <typename Pred>
Box bounding_box(const Image& img, const Box& region, Pred pred) {
  Box b{region.x1, region.y1, region.x0, region.y0};
  for (int y = std::max(region.y0, 0); y < std::min(region.y1, img.height); ++y)
    for (int x = std::max(region.x0, 0); x < std::min(region.x1, img.width); ++x)
      if (pred(img.at(x, y))) {
        b.x0 = std::min(b.x0, x);
        b.y0 = std::min(b.y0, y);
        b.x1 = std::max(b.x1, x + 1);
        b.y1 = std::max(b.y1, y + 1);
      }
  return b;
}

// Runs of consecutive rows (or columns) of `region` holding ink, as [begin, end) pairs, top to bottom
// (left to right).
std::vector<std::pair<int, int>> ink_bands(const Image& img, const Box& region, bool rows) {
  std::vector<std::pair<int, int>> bands;
  const int n0 = rows ? region.y0 : region.x0, n1 = rows ? region.y1 : region.x1;
  for (int i = n0; i < n1; ++i) {
    bool any = false;
    for (int j = rows ? region.x0 : region.y0; j < (rows ? region.x1 : region.y1) && !any; ++j)
      any = ink(rows ? img.at(j, i) : img.at(i, j));
    if (!any) continue;
    if (!bands.empty() && bands.back().second == i) bands.back().second = i + 1;
    else bands.push_back({i, i + 1});
  }
  return bands;
}

TEST(Plot, DrawsSeriesInTheirColours) {
  // Two power laws y = c / sqrt(x), straight lines of slope -1/2 on log-log axes.
  const double c[2] = {0.5, 0.1 * std::sqrt(1.1)};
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
  o.x.min = 0.02;  // the first two points of each series lie left of the axes: their lines are clipped
  o.x.max = 200;
  o.y.min = 0.005;
  o.y.max = 10;
  Image img = plot_lines(series, o);
  ASSERT_EQ(img.width, 480);
  ASSERT_EQ(img.height, 320);
  const std::optional<Box> frame = find_frame(img);
  ASSERT_TRUE(frame);
  const Box a = *frame;
  EXPECT_GT(a.x1 - a.x0, img.width * 3 / 4);
  EXPECT_GT(a.y1 - a.y0, img.height * 2 / 3);
  // Pixel centres of data (plot.h): the ranges span from the first pixel inside the frame to the last.
  const double xdec = std::log10(200 / 0.02), ydec = std::log10(10 / 0.005);
  auto col = [&](double x) { return a.x0 + std::log10(x / 0.02) / xdec * (a.x1 - 1 - a.x0); };
  auto x_at = [&](int px) { return 0.02 * std::pow(10.0, (px - a.x0) / double(a.x1 - 1 - a.x0) * xdec); };
  auto row = [&](double y) { return a.y1 - 1 - std::log10(y / 0.005) / ydec * (a.y1 - 1 - a.y0); };
  // The legend sits in the top right corner of the axes, where neither curve goes.
  const Box legend{a.x1 - 160, a.y0, a.x1, a.y0 + 60};
  EXPECT_GT(row(c[0] / std::sqrt(x_at(legend.x0))), legend.y1 + 10);

  for (size_t i = 0; i < 2; ++i) {
    SCOPED_TRACE(i);
    const Vec3f colour = plot_series_colour(i);
    size_t on_curve = 0, in_legend = 0, off_curve = 0, outside = 0;
    int lo = img.width, hi = -1;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) {
        if (!near_colour(img.at(x, y), colour, 0.01f)) continue;
        if (!a.contains(x, y)) ++outside;
        else if (legend.contains(x, y)) ++in_legend;
        else if (std::abs(y - row(c[i] / std::sqrt(x_at(x)))) <= 4.0) {
          ++on_curve;
          lo = std::min(lo, x);
          hi = std::max(hi, x);
        } else {
          ++off_curve;
        }
      }
    EXPECT_EQ(outside, 0u) << "clipped to the axes";
    EXPECT_EQ(off_curve, 0u) << "only where the data lie";
    EXPECT_GT(on_curve, 400u);
    EXPECT_GT(in_legend, 20u) << "the legend's swatch";
    // From the left edge of the axes (the clipped segment) to the last point and its marker.
    EXPECT_LE(lo, a.x0 + 1);
    EXPECT_NEAR(hi, col(series[i].x.back()), 3.5);
  }
  EXPECT_NE(plot_series_colour(0), plot_series_colour(1));

  // Through a PNG file the 8-bit sRGB palette colours survive.
  fs::path dir = test::temp_dir("plot");
  write_image(dir / "plot.png", img);
  Image back = read_image(dir / "plot.png");
  EXPECT_EQ(back.width, 480);
  EXPECT_GT(count_colour(back, plot_series_colour(1), 1e-3f), 200u);
}

TEST(Plot, LogAxisPutsDecadesWhereExpected) {
  // One point per series at 1, 10, 100 and 1000 on an x axis from 0.1 to 10^4: the markers fall at 1/5,
  // 2/5, 3/5 and 4/5 of the axes' width; grid lines and labels are at the six decades and nowhere else.
  std::vector<PlotSeries> series;
  for (int k = 0; k < 4; ++k) series.push_back({fmt::format("1e{}", k), {std::pow(10.0, k)}, {0.5}});
  PlotOptions o;
  o.width = 600;
  o.height = 300;
  o.font_size = 12;
  o.x = {"", true, 0.1, 1e4};  // no axis title: nothing but the tick labels below the axes
  o.y = {"y", false, 0.25, 1.25};  // no y tick label near the bottom, where it could reach below the axes
  o.legend = false;
  Image img = plot_lines(series, o);
  const std::optional<Box> frame = find_frame(img);
  ASSERT_TRUE(frame);
  const Box a = *frame;
  auto col = [&](double e) { return a.x0 + (e + 1) / 5 * (a.x1 - 1 - a.x0); };  // e = log10 x

  for (int k = 0; k < 4; ++k) {
    SCOPED_TRACE(k);
    const Box marker = bounding_box(img, a, [&](Vec3f p) { return p == plot_series_colour(size_t(k)); });
    EXPECT_EQ(marker.x1 - marker.x0, 5) << "a 5 x 5 square for line width 2";
    EXPECT_EQ(marker.y1 - marker.y0, 5);
    EXPECT_NEAR((marker.x0 + marker.x1 - 1) / 2.0, col(k), 0.51);
    EXPECT_NEAR((marker.y0 + marker.y1 - 1) / 2.0, a.y1 - 1 - 0.25 * (a.y1 - 1 - a.y0), 0.51);  // y = 0.5
  }

  // Grid: in a row near the top of the axes (above the y grid line at 1.2), the grid grey is in the six
  // decade columns only; the minor ticks (2 to 9 x 10^k) have no grid line.
  const Vec3f grid(srgb_to_linear(225.0f / 255.0f));
  std::vector<int> grid_cols;
  for (int x = a.x0; x < a.x1; ++x)
    if (img.at(x, a.y0 + 3) == grid) grid_cols.push_back(x);
  ASSERT_EQ(grid_cols.size(), 6u);
  for (int e = -1; e <= 4; ++e) EXPECT_NEAR(grid_cols[size_t(e + 1)], col(e), 0.51) << e;

  // Labels: below the ticks, one centred under every decade and none half-way between decades. The
  // tick marks (black columns from the frame down) are skipped.
  auto label_box = [&](double from, double to) {
    Box b{img.width, img.height, 0, 0};
    for (int y = a.y1 + 1; y < img.height; ++y)
      for (int x = std::max(0, int(std::ceil(from))); x <= std::min(img.width - 1, int(std::floor(to))); ++x)
        if (img.at(x, a.y1 + 1) != Vec3f(0.0f) && ink(img.at(x, y))) b = {std::min(b.x0, x), 0, std::max(b.x1, x + 1), 0};
    return b;
  };
  for (int e = -1; e <= 4; ++e) {
    const Box b = label_box(col(e - 0.5), col(e + 0.5));
    ASSERT_GT(b.x1, b.x0) << "no label at 1e" << e;
    EXPECT_NEAR((b.x0 + b.x1) / 2.0, col(e) + 0.5, 2.0) << "label of 1e" << e;
  }
  for (int e = -1; e < 4; ++e) {
    const Box b = label_box(col(e + 0.5) - 8, col(e + 0.5) + 8);
    EXPECT_LE(b.x1, b.x0) << "ink between 1e" << e << " and 1e" << e + 1;
  }
}

TEST(Plot, LinearAxesAndDegenerateData) {
  std::vector<PlotSeries> series(3);
  series[0] = {"line", {-1, 0, 1, 2}, {-5, 0, 5, 10}};  // y = 5x
  series[1] = {"one point", {0.5}, {2.5}};                // on that line
  // y = x + 1, broken by the non-finite points between x = 0.5 and x = 1.5
  series[2] = {"gaps", {0, 0.5, NAN, 1, 1.5, 2}, {1, 1.5, 9, INFINITY, 2.5, 3}};
  PlotOptions o;
  o.width = 300;
  o.height = 200;
  o.x = {"x", false, -1.5, 2.5};
  o.y = {"y", false, -6, 11};
  o.legend = false;
  Image img = plot_lines(series, o);
  EXPECT_EQ(img.width, 300);
  const std::optional<Box> frame = find_frame(img);
  ASSERT_TRUE(frame);
  const Box a = *frame;
  auto col = [&](double x) { return a.x0 + (x + 1.5) / 4 * (a.x1 - 1 - a.x0); };
  auto row = [&](double y) { return a.y1 - 1 - (y + 6) / 17 * (a.y1 - 1 - a.y0); };

  // The line: its colour only within 3 pixels of y = 5x, from x = -1 to x = 2.
  {
    const double ax = col(-1), ay = row(-5), bx = col(2), by = row(10);
    const double len = std::hypot(bx - ax, by - ay);
    size_t on = 0, off = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) {
        if (!near_colour(img.at(x, y), plot_series_colour(0), 0.01f)) continue;
        const double dist = std::abs((bx - ax) * (ay - y) - (ax - x) * (by - ay)) / len;
        const bool within = dist <= 3.0 && x >= ax - 3 && x <= bx + 3;
        ++(within ? on : off);
      }
    EXPECT_GT(on, 100u);
    EXPECT_EQ(off, 0u);
  }
  // The lone point: a 5 x 5 marker centred on the line at x = 0.5.
  {
    const Box marker = bounding_box(img, a, [&](Vec3f p) { return p == plot_series_colour(1); });
    EXPECT_EQ(marker.x1 - marker.x0, 5);
    EXPECT_EQ(marker.y1 - marker.y0, 5);
    EXPECT_NEAR((marker.x0 + marker.x1 - 1) / 2.0, col(0.5), 0.51);
    EXPECT_NEAR((marker.y0 + marker.y1 - 1) / 2.0, row(2.5), 0.51);
  }
  // The broken series: green along the segments 0 - 0.5 and 1.5 - 2, and nothing greenish (not even an
  // anti-aliased edge) in the columns between them.
  {
    auto greenish = [](Vec3f p) {
      return linear_to_srgb(p.y) - std::max(linear_to_srgb(p.x), linear_to_srgb(p.z)) > 0.08f;
    };
    auto count = [&](double from, double to) {
      const Box cols{int(std::ceil(from)), a.y0, int(std::floor(to)) + 1, a.y1};
      size_t n = 0;
      for (int y = cols.y0; y < cols.y1; ++y)
        for (int x = cols.x0; x < cols.x1; ++x) n += greenish(img.at(x, y));
      return n;
    };
    EXPECT_GT(count(col(0) + 4, col(0.5) - 4), 10u);
    EXPECT_EQ(count(col(0.5) + 4, col(1.5) - 4), 0u) << "the line breaks at the non-finite points";
    EXPECT_GT(count(col(1.5) + 4, col(2) - 4), 10u);
  }

  // Log axes drop what they cannot show; an empty plot still draws its frame and lists the series in
  // the legend (its top right corner), with no other pixel in their colours.
  PlotOptions l;
  Image empty = plot_lines({{"none", {}, {}}, {"negative", {-1, 0}, {1, 2}}}, l);
  EXPECT_EQ(empty.width, 800);
  const std::optional<Box> empty_frame = find_frame(empty);
  ASSERT_TRUE(empty_frame);
  for (size_t i = 0; i < 2; ++i) {
    const Box swatch = bounding_box(empty, {0, 0, empty.width, empty.height},
                                    [&](Vec3f p) { return near_colour(p, plot_series_colour(i), 0.01f); });
    ASSERT_GT(swatch.x1, swatch.x0) << i;
    EXPECT_GT(swatch.x0, empty_frame->x1 - 200) << i;
    EXPECT_LT(swatch.y1, empty_frame->y0 + 60) << i;
  }
  // A flat series over less than a decade gets a range around it: a horizontal line across the middle.
  l.legend = false;
  Image flat = plot_lines({{"flat", {1, 2, 3}, {0.5, 0.5, 0.5}}}, l);
  const std::optional<Box> flat_frame = find_frame(flat);
  ASSERT_TRUE(flat_frame);
  const Box line = bounding_box(flat, {0, 0, flat.width, flat.height},
                                [&](Vec3f p) { return near_colour(p, plot_series_colour(0), 0.01f); });
  EXPECT_GT(line.x1 - line.x0, (flat_frame->x1 - flat_frame->x0) * 4 / 5);
  EXPECT_LE(line.y1 - line.y0, 5);
  EXPECT_NEAR((line.y0 + line.y1) / 2.0, (flat_frame->y0 + flat_frame->y1) / 2.0, 2.0);

  // The UserErrors of plot.h
  PlotOptions tiny;
  tiny.width = tiny.height = 32;
  EXPECT_THROW(plot_lines(series, tiny), UserError);
  PlotOptions huge;
  huge.width = 20000;
  EXPECT_THROW(plot_lines(series, huge), UserError);
  EXPECT_THROW(plot_lines({{"bad", {1, 2}, {1}}}, l), UserError);
  const std::tuple<double, double, bool> bad_ranges[] = {{-1.0, 1.0, true},  {0.0, 1.0, true},      {2.0, 2.0, false},
                                                         {3.0, 1.0, false}, {0.0, INFINITY, false}, {NAN, 1.0, false}};
  for (const auto& [lo, hi, is_log] : bad_ranges) {
    PlotOptions bad_range;
    bad_range.y = {"y", is_log, lo, hi};
    EXPECT_THROW(plot_lines(series, bad_range), UserError) << lo << " " << hi << " " << is_log;
  }
  PlotOptions bad_font;
  bad_font.font_size = -1;
  EXPECT_THROW(plot_lines(series, bad_font), UserError);
}

TEST(Plot, Text) {
  const std::vector<PlotSeries> series{{"uniform", {1, 10}, {1, 0.1}}};  // top left to bottom right
  PlotOptions o;
  o.width = 400;
  o.height = 300;
  o.font_size = 14;
  o.x = {"", true};
  o.y = {"", true};
  o.legend = false;
  struct Drawn {
    Image img;
    Box frame;
  };
  auto draw = [&](const PlotOptions& options) {
    Image img = plot_lines(series, options);
    const std::optional<Box> frame = find_frame(img);
    EXPECT_TRUE(frame);
    return Drawn{img, frame.value_or(Box{})};
  };
  const Drawn bare = draw(o);

  // The title: nothing above the frame without one; centred, one line high, wider for a longer text.
  auto title_box = [](const Drawn& d) {
    return bounding_box(d.img, {d.frame.x0, 0, d.frame.x1, d.frame.y0 - 1}, ink);
  };
  EXPECT_LE(title_box(bare).x1, title_box(bare).x0) << "no title, no ink above the axes";
  o.title = "A";
  const Drawn short_title = draw(o);
  o.title = "A much longer title";
  const Drawn long_title = draw(o);
  EXPECT_GT(long_title.frame.y0, bare.frame.y0) << "the axes make room for the title";
  for (const Drawn* d : {&short_title, &long_title}) {
    const Box b = title_box(*d);
    ASSERT_GT(b.x1, b.x0);
    EXPECT_NEAR((b.x0 + b.x1) / 2.0, o.width / 2.0, 2.0);
    EXPECT_GE(b.y1 - b.y0, 8);  // cap height of a 14-pixel font: about 10; with the descender of 'g': 13
    EXPECT_LE(b.y1 - b.y0, 18);
  }
  const int short_w = title_box(short_title).x1 - title_box(short_title).x0;
  const int long_w = title_box(long_title).x1 - title_box(long_title).x0;
  EXPECT_GE(short_w, 6);
  EXPECT_GT(long_w, 8 * short_w);
  EXPECT_LT(long_w, 19 * 14);

  // Axis titles: one more band of ink below the axes (x) and left of them (y), the outermost one,
  // centred on the axes; the y title reads upwards, so its ink is taller than wide.
  o.title.clear();
  o.x.title = "seconds";
  o.y.title = "RMSE";
  const Drawn titled = draw(o);
  auto below = [](const Drawn& d) { return ink_bands(d.img, {d.frame.x0, d.frame.y1 + 1, d.img.width, d.img.height}, true); };
  auto left = [](const Drawn& d) { return ink_bands(d.img, {0, d.frame.y0 - 1, d.frame.x0 - 1, d.frame.y1 + 1}, false); };
  const std::vector<std::pair<int, int>> below_titled = below(titled), left_titled = left(titled);
  ASSERT_EQ(below_titled.size(), below(bare).size() + 1);
  ASSERT_EQ(left_titled.size(), left(bare).size() + 1);
  const Box f = titled.frame;
  const auto [x_top, x_bottom] = below_titled[below_titled.size() - 1];
  const Box x_title = bounding_box(titled.img, {f.x0, x_top, f.x1, x_bottom}, ink);
  EXPECT_NEAR((x_title.x0 + x_title.x1) / 2.0, (f.x0 + f.x1) / 2.0, 2.0);
  EXPECT_GT(x_title.x1 - x_title.x0, 3 * (x_title.y1 - x_title.y0));
  const auto [y_left, y_right] = left_titled[0];
  const Box y_title = bounding_box(titled.img, {y_left, f.y0, y_right, f.y1}, ink);
  EXPECT_NEAR((y_title.y0 + y_title.y1) / 2.0, (f.y0 + f.y1) / 2.0, 2.0);
  EXPECT_GT(y_title.y1 - y_title.y0, 2 * (y_title.x1 - y_title.x0));

  // The legend's name: anti-aliased text (grey pixels; the legend's box and the frame are pure black on
  // white) in the top right corner of the axes, where the data do not go. Bytes that are not printable
  // ASCII are drawn as '?': left as they are, the invalid UTF-8 would put cairo's context into an error
  // state and plot_lines would throw.
  o.legend = true;
  const std::vector<PlotSeries> odd{{"bad \x01\xff\xc3(", {1, 10}, {1, 0.1}}};
  Image with_legend;
  ASSERT_NO_THROW(with_legend = plot_lines(odd, o));
  auto grey_text = [](const Image& img, const Box& region) {
    size_t n = 0;
    for (int y = region.y0; y < region.y1; ++y)
      for (int x = region.x0; x < region.x1; ++x) {
        const Vec3f p = img.at(x, y);
        n += ink(p) && p != Vec3f(0.0f);
      }
    return n;
  };
  const Box corner{f.x1 - 100, f.y0, f.x1, f.y0 + 40};
  EXPECT_GT(grey_text(with_legend, corner), 20u) << "the legend";
  EXPECT_EQ(bounding_box(titled.img, corner, ink).x1, corner.x0) << "no legend, no ink";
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
  EXPECT_EQ(lines[0], "light_sampler,integrator,seconds,spp,rmse,relmse,rmse_raw,worst_pixel_share,mean_abs_error");
  std::map<std::string, std::vector<std::vector<std::string>>> rows;
  for (size_t i = 1; i < lines.size(); ++i) {
    std::vector<std::string> f = split(lines[i], ',');
    ASSERT_EQ(f.size(), 9u) << lines[i];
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
