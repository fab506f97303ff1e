// Error over time against a master image: `candela converge` (curves of RMSE against render time for
// several light samplers, as CSV, a plot and an equal-time summary) and `candela master` (renders the
// reference, after a trial that estimates how long it will take). See docs/CONVERGE.md.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "film/image.h"
#include "render/renderer.h"
#include "scene/scene.h"

namespace CLI {
class App;
}

namespace candela {

// One progressive pass of one strategy: the image after `spp` samples per pixel, `seconds` after the
// render's sampling work began (RenderOptions::on_pass: it includes the light sampler's preparation and
// excludes the BVH build and the time spent measuring), and its error against the reference
// (compare_images: rmse, and relmse = mean of (a - b)^2 / (b^2 + 1e-2)).
// When the reference's per-pixel variance is known (the .variance.exr `master` writes beside it, from
// the spread between its independent batches: per-pixel sample variances would overstate the error of
// a quasi-Monte Carlo render),
// `rmse` is corrected for the reference's own noise: sqrt(MSE - mean variance of the reference), but
// never below a tenth of the raw value (past that the master cannot resolve the error); `rmse_raw` is
// always the plain RMSE.
struct ConvergePoint {
  double seconds = 0;
  uint32_t spp = 0;
  double rmse = 0, relmse = 0;
  double rmse_raw = 0;
  double worst_pixel_share = 0;  // the worst pixel's share of the squared error (compare_images; raw, not corrected)
  double mean_abs_error = 0;
};

// The variance file `master` writes beside a master image: "ref.exr" -> "ref.variance.exr".
std::filesystem::path variance_path(const std::filesystem::path& master);
// The mean over pixels and channels of the variance file beside `reference_path` (the master's noise),
// or -1 when there is none; throws UserError when its size differs from `reference`'s.
double mean_reference_variance(const std::string& reference_path, const Image& reference);
// RMSE corrected for the reference's noise (see ConvergePoint); mean_reference_variance < 0: none known.
double noise_corrected_rmse(double rmse_raw, double mean_reference_variance);

// A strategy's curve, points in pass order (so seconds and spp increase).
struct ConvergeCurve {
  std::string light_sampler, integrator;
  std::vector<ConvergePoint> points;
};

// Piecewise-linear interpolation of y(x) in log-log space: log y is linear in log x between the two
// points around x0, which is exact for power laws such as rmse = c / sqrt(t). xs must be non-decreasing
// and as long as ys; a segment where either end has x <= 0 or y <= 0 is interpolated linearly instead.
// A point at exactly x0 gives its y (the last such point where xs repeat). Returns nullopt when xs is
// empty or x0 lies outside [xs.front(), xs.back()] (no extrapolation). Non-finite ys give NaN.
std::optional<double> interpolate_log_log(const std::vector<double>& xs, const std::vector<double>& ys, double x0);

// The curve's RMSE at `seconds`, by interpolate_log_log over its points.
std::optional<double> rmse_at(const ConvergeCurve& curve, double seconds);

// The time the equal-time comparison uses: the smallest final time over the curves, where every curve
// has a value. nullopt when there are no curves, a curve is empty, or the curves do not overlap in time
// (one strategy's first pass ended after another's last).
std::optional<double> common_time(const std::vector<ConvergeCurve>& curves);

// RMSE(numerator) / RMSE(denominator) at the common time: > 1 means the denominator has less error at
// equal time. Under the Monte Carlo rate rmse ~ 1/sqrt(t), ratio^2 is how much longer the numerator
// needs to reach the same error.
struct EqualTimeRatio {
  std::string numerator, denominator;
  double seconds = 0;
  double ratio = 0;
};
// One ratio per pair (i, j), i < j, in the curves' order; empty when common_time is nullopt.
std::vector<EqualTimeRatio> equal_time_ratios(const std::vector<ConvergeCurve>& curves);

// The summary table printed by `candela converge`: per strategy the final spp, seconds, RMSE, relMSE and
// the RMSE at the common time, then the ratios as "uniform/power 2.31".
std::string convergence_summary(const std::vector<ConvergeCurve>& curves);

// CSV with the header "light_sampler,integrator,seconds,spp,rmse,relmse,rmse_raw,worst_pixel_share,mean_abs_error" and
// one row per point, curves in
// order. Written atomically (write_file_atomic); throws UserError "<path>: cannot write: <reason>".
void write_convergence_csv(const std::filesystem::path& path, const std::vector<ConvergeCurve>& curves);

// Log-log plot of RMSE against seconds, one series per curve (named by its light sampler), with `title`.
Image plot_convergence(const std::vector<ConvergeCurve>& curves, const std::string& title, int width = 800,
                       int height = 600);

struct ConvergeSettings {
  // Size, camera, integrator, seed, threads, max depth; spp, time limit, light sampler, progress,
  // cancel and on_pass are set per strategy.
  RenderOptions render;
  std::vector<LightSamplerKind> light_samplers;
  // Mean over pixels and channels of the reference's variance of the mean (-1: unknown).
  double reference_variance = -1;
  double seconds = 10;  // per strategy: passes run until one ends at or after this time (at least two)
  const std::atomic<bool>* cancel = nullptr;  // Ctrl-C: stops the running pass and the remaining strategies
  std::filesystem::path images_dir;  // when not empty: each strategy's final image as <name>.exr and .png
  // Called after each measured pass (on the calling thread), e.g. for a progress line.
  std::function<void(const std::string& light_sampler, const ConvergePoint& point)> on_point;
};

struct ConvergeResult {
  std::vector<ConvergeCurve> curves;  // in the order of settings.light_samplers (fewer if interrupted)
  bool interrupted = false;
};

// Renders each strategy in turn with passes of 1, 1, 2, 4, ... 16 spp and measures every pass against
// `reference`. Passes are whole: a strategy stops at the end of the first pass that reaches
// settings.seconds, once it has at least two, so each curve covers [first pass, seconds] and overshoots
// by at most one pass. Throws UserError (before rendering) for no strategies, one listed twice, seconds <= 0, or a reference whose size is not settings.render's width x height.
ConvergeResult measure_convergence(const Scene& scene, const Image& reference, const ConvergeSettings& settings);

// The light samplers `names` names (--light-samplers, or `option`), in order; throws UserError naming
// `option` for no names, an unknown name ("unknown light sampler 'x' (choose from: ...)") or one listed
// twice, whichever comes first in the list.
std::vector<LightSamplerKind> parse_light_sampler_list(const std::vector<std::string>& names,
                                                       const char* option = "--light-samplers");
// converge's and master's --integrator: throws UserError "--integrator: unknown integrator 'x' (choose
// from: path, bdpt, igi)".
IntegratorKind parse_converge_integrator(const std::string& text);

// How long a render of `spp` samples per pixel will take, from a short trial render: the BVH build, a
// fixed setup cost (the light sampler's preparation and the first pass' warm-up, extrapolated to 0 spp)
// and the seconds per spp measured between the trial's first and last passes.
struct RenderTimeEstimate {
  double accel_seconds = 0, setup_seconds = 0, seconds_per_spp = 0;
  uint32_t trial_spp = 0;
  bool interrupted = false;  // the trial was cancelled: the estimate is meaningless
  double seconds(uint32_t spp) const { return accel_seconds + setup_seconds + seconds_per_spp * double(spp); }
};
// Renders `trial_spp` (at least 1) samples per pixel with `options` (its spp, time limit, progress and
// on_pass are replaced) and fits the estimate.
RenderTimeEstimate estimate_render_time(const Scene& scene, const RenderOptions& options, uint32_t trial_spp = 4);

// "0.4 s", "42 s", "12 min 30 s", "2 h 05 min".
std::string format_duration(double seconds);

// The command lines. Each add_* registers the subcommand with options bound to `args` (which must
// outlive the parse); run_* runs it and returns the exit code (0, or 130 after Ctrl-C), throwing
// UserError for bad input.
struct ConvergeArgs {
  std::string scene;
  std::string reference;
  std::vector<std::string> light_samplers;  // empty: all of light_sampler_names()
  std::string integrator = name(IntegratorKind::Path);  // --integrator, read by parse_converge_integrator
  double seconds = 0;
  std::string resolution;
  std::string csv, plot, images_dir;
  RenderOptions options;
};
CLI::App* add_converge_command(CLI::App& app, ConvergeArgs& args);
int run_converge(ConvergeArgs& args);

struct MasterArgs {
  std::string scene;
  std::string output;
  int spp = 4096;
  int batches = 8;  // independent renders (seeds) the spp are split into, for the variance image
  std::string resolution;
  bool yes = false, dry_run = false, no_progress = false;
  std::string integrator = name(IntegratorKind::Path), light_sampler;  // --integrator, --light-sampler: read before the scene loads
  RenderOptions options;
};
CLI::App* add_master_command(CLI::App& app, MasterArgs& args);
int run_master(MasterArgs& args);

}  // namespace candela
