#include "apps/candela/converge.h"

#include "apps/candela/cli_common.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <thread>

#include "core/error.h"
#include "core/sampling.h"
#include "core/files.h"
#include "film/compare.h"
#include "integrators/integrator.h"
#include "lights/lightsamplers.h"
#include "plot/plot.h"
#include "scene/loaders.h"

namespace candela {

namespace {


// No strategies, or one listed twice, fail here, before anything is loaded or rendered. `option` names
// the sampler option.
void check_strategies(const std::vector<LightSamplerKind>& samplers, const char* option = "--light-samplers") {
  if (samplers.empty()) throw_user_error("{}: no light samplers to compare", option);
  for (size_t i = 0; i < samplers.size(); ++i)
    if (std::find(samplers.begin(), samplers.begin() + std::ptrdiff_t(i), samplers[i]) != samplers.begin() + std::ptrdiff_t(i))
      throw_user_error("{}: '{}' is listed twice", option, name(samplers[i]));
}

std::string camera_name(const Scene& scene, const RenderOptions& o) {
  if (!o.camera.empty()) return scene.cameras[scene.find_camera(o.camera)].name;
  return scene.cameras.empty() ? std::string("(none)") : scene.cameras.front().name;
}

std::string short_scene_name(const std::string& source) {
  if (source.rfind("builtin:", 0) == 0) return source;
  std::string name = std::filesystem::path(source).filename().string();
  return name.empty() ? source : name;
}

}  // namespace

// Interpolation and the equal-time summary

std::optional<double> interpolate_log_log(const std::vector<double>& xs, const std::vector<double>& ys, double x0) {
  if (xs.empty() || xs.size() != ys.size() || !std::isfinite(x0)) return std::nullopt;
  if (x0 < xs.front() || x0 > xs.back()) return std::nullopt;
  // The last point at or before x0: xs[i] <= x0 < xs[i + 1], or i is the last point.
  const size_t i = size_t(std::upper_bound(xs.begin(), xs.end(), x0) - xs.begin()) - 1;
  if (xs[i] == x0 || i + 1 == xs.size()) return ys[i];
  const double xa = xs[i], xb = xs[i + 1], ya = ys[i], yb = ys[i + 1];
  if (!std::isfinite(ya) || !std::isfinite(yb)) return std::nan("");
  if (xa > 0 && ya > 0 && yb > 0) {
    const double f = (std::log(x0) - std::log(xa)) / (std::log(xb) - std::log(xa));
    return std::exp(std::log(ya) + f * (std::log(yb) - std::log(ya)));
  }
  const double f = (x0 - xa) / (xb - xa);
  return ya + f * (yb - ya);
}

std::filesystem::path variance_path(const std::filesystem::path& master) {
  std::filesystem::path p = master;
  p.replace_extension(".variance.exr");
  return p;
}

double mean_reference_variance(const std::string& reference_path, const Image& reference) {
  const std::filesystem::path vp = variance_path(reference_path);
  if (!std::filesystem::exists(vp)) return -1;
  const Image var = read_image(vp.string());
  if (var.width != reference.width || var.height != reference.height)
    throw_user_error("{}: size differs from {}", vp.string(), reference_path);
  double sum = 0;
  for (const Vec3f& v : var.pixels) sum += double(v.x) + double(v.y) + double(v.z);
  return sum / (3.0 * double(var.pixels.size()));
}

double noise_corrected_rmse(double rmse_raw, double mean_reference_variance) {
  if (mean_reference_variance < 0) return rmse_raw;
  const double mse = rmse_raw * rmse_raw;
  return std::sqrt(std::max(mse - mean_reference_variance, 0.01 * mse));
}

std::optional<double> rmse_at(const ConvergeCurve& curve, double seconds) {
  std::vector<double> xs, ys;
  for (const ConvergePoint& p : curve.points) {
    xs.push_back(p.seconds);
    ys.push_back(p.rmse);
  }
  return interpolate_log_log(xs, ys, seconds);
}

std::optional<double> common_time(const std::vector<ConvergeCurve>& curves) {
  if (curves.empty()) return std::nullopt;
  double t = INFINITY;
  for (const ConvergeCurve& c : curves) {
    if (c.points.empty()) return std::nullopt;
    t = std::min(t, c.points.back().seconds);
  }
  for (const ConvergeCurve& c : curves)
    if (c.points.front().seconds > t) return std::nullopt;
  return t;
}

std::vector<EqualTimeRatio> equal_time_ratios(const std::vector<ConvergeCurve>& curves) {
  std::vector<EqualTimeRatio> ratios;
  const std::optional<double> t = common_time(curves);
  if (!t) return ratios;
  std::vector<double> rmse;
  for (const ConvergeCurve& c : curves) rmse.push_back(rmse_at(c, *t).value_or(std::nan("")));
  for (size_t i = 0; i < curves.size(); ++i)
    for (size_t j = i + 1; j < curves.size(); ++j)
      ratios.push_back({curves[i].light_sampler, curves[j].light_sampler, *t, rmse[i] / rmse[j]});
  return ratios;
}

std::string convergence_summary(const std::vector<ConvergeCurve>& curves) {
  const std::optional<double> t = common_time(curves);
  size_t name_w = std::string("light sampler").size();
  for (const ConvergeCurve& c : curves) name_w = std::max(name_w, c.light_sampler.size());
  const std::string at = t ? fmt::format("rmse at {:.3g} s", *t) : std::string("rmse at equal time");
  std::string out = fmt::format("{:<{}}  {:>8}  {:>9}  {:>11}  {:>11}  {:>15}\n", "light sampler", name_w, "spp", "seconds",
                                "rmse", "relmse", at);
  for (const ConvergeCurve& c : curves) {
    if (c.points.empty()) {
      out += fmt::format("{:<{}}  (no complete pass)\n", c.light_sampler, name_w);
      continue;
    }
    const ConvergePoint& last = c.points.back();
    const std::optional<double> r = t ? rmse_at(c, *t) : std::nullopt;
    out += fmt::format("{:<{}}  {:>8}  {:>9.3f}  {:>11.5g}  {:>11.5g}  {:>15}\n", c.light_sampler, name_w, last.spp,
                       last.seconds, last.rmse, last.relmse, r ? fmt::format("{:.5g}", *r) : std::string("-"));
  }
  if (curves.size() < 2) return out;
  if (!t) return out + "no equal-time ratios: the curves do not overlap in time\n";
  out += fmt::format("RMSE ratios at equal time ({:.3g} s; > 1: the second has less error; the square is how much longer "
                     "the first needs for the same error):\n",
                     *t);
  for (const EqualTimeRatio& r : equal_time_ratios(curves))
    out += fmt::format("  {}/{} {:.3g}  (time x{:.3g})\n", r.numerator, r.denominator, r.ratio, r.ratio * r.ratio);
  return out;
}

void write_convergence_csv(const std::filesystem::path& path, const std::vector<ConvergeCurve>& curves) {
  std::string text = "light_sampler,integrator,seconds,spp,rmse,relmse,rmse_raw,worst_pixel_share,mean_abs_error\n";
  for (const ConvergeCurve& c : curves)
    for (const ConvergePoint& p : c.points)
      text += fmt::format("{},{},{:.6f},{},{:.9g},{:.9g},{:.9g},{:.6g},{:.9g}\n", c.light_sampler, c.integrator, p.seconds,
                          p.spp, p.rmse, p.relmse, p.rmse_raw, p.worst_pixel_share, p.mean_abs_error);
  write_file_atomic(path, text);
}

Image plot_convergence(const std::vector<ConvergeCurve>& curves, const std::string& title, int width, int height) {
  bool one_integrator = true;
  for (const ConvergeCurve& c : curves) one_integrator = one_integrator && c.integrator == curves.front().integrator;
  std::vector<PlotSeries> series;
  for (const ConvergeCurve& c : curves) {
    PlotSeries s;
    s.name = one_integrator ? c.light_sampler : c.light_sampler + " (" + c.integrator + ")";
    for (const ConvergePoint& p : c.points) {
      s.x.push_back(p.seconds);
      s.y.push_back(p.rmse);
    }
    series.push_back(std::move(s));
  }
  PlotOptions o;
  o.width = width;
  o.height = height;
  o.title = title;
  o.x = {"seconds", true};
  o.y = {"RMSE", true};
  return plot_lines(series, o);
}

// Names

std::vector<LightSamplerKind> parse_light_sampler_list(const std::vector<std::string>& names, const char* option) {
  if (names.empty()) throw_user_error("{}: no light samplers to compare", option);
  std::vector<LightSamplerKind> kinds;
  for (const std::string& n : names) {
    const std::optional<LightSamplerKind> kind = find_enum<LightSamplerKind>(n);
    if (!kind)
      throw_user_error("{}: unknown light sampler '{}' (choose from: {})", option, n, fmt::join(light_sampler_names(), ", "));
    if (std::find(kinds.begin(), kinds.end(), *kind) != kinds.end()) throw_user_error("{}: '{}' is listed twice", option, n);
    kinds.push_back(*kind);
  }
  return kinds;
}

IntegratorKind parse_converge_integrator(const std::string& text) {
  if (const std::optional<IntegratorKind> kind = find_enum<IntegratorKind>(text)) return *kind;
  throw_user_error("--integrator: unknown integrator '{}' (choose from: {})", text, fmt::join(integrator_names(), ", "));
}

// Measuring

ConvergeResult measure_convergence(const Scene& scene, const Image& reference, const ConvergeSettings& s) {
  check_strategies(s.light_samplers);
  if (!(s.seconds > 0) || !std::isfinite(s.seconds)) throw_user_error("--time: {} is not a positive number of seconds", s.seconds);
  if (reference.width != s.render.width || reference.height != s.render.height)
    throw_user_error("reference image is {}x{} but the render is {}x{}", reference.width, reference.height, s.render.width,
                     s.render.height);
  auto user_cancelled = [&] { return s.cancel && s.cancel->load(); };

  ConvergeResult result;
  for (const LightSamplerKind kind : s.light_samplers) {
    if (user_cancelled()) {
      result.interrupted = true;
      break;
    }
    const std::string name = candela::name(kind);
    ConvergeCurve curve{name, candela::name(s.render.integrator), {}};
    std::atomic<bool> stop{false};
    RenderOptions ro = s.render;
    ro.light_sampler = kind;
    ro.spp = 1 << 30;  // no sample limit: the time decides, at pass ends
    ro.time_seconds = 0;
    ro.progress = false;
    ro.cancel = &stop;
    ro.on_pass = [&](const Image& image, uint32_t spp, double seconds) {
      // After a stop the renderer runs one empty pass; a pass cut short by Ctrl-C adds no spp.
      if (stop.load() || spp == 0 || (!curve.points.empty() && spp == curve.points.back().spp)) return;
      const ImageComparison c = compare_images(image, reference);
      curve.points.push_back({seconds, spp, noise_corrected_rmse(c.rmse, s.reference_variance), c.relmse, c.rmse,
                              c.worst_pixel_share, c.mean_abs_error});
      if (s.on_point) s.on_point(name, curve.points.back());
      if (curve.points.size() >= 2 && seconds >= s.seconds) stop = true;
    };
    // Ctrl-C reaches the renderer through `stop`, so it ends the running pass, not only the next one.
    std::jthread watcher;
    if (s.cancel)
      watcher = std::jthread([&](std::stop_token st) {
        while (!st.stop_requested()) {
          if (s.cancel->load()) {
            stop = true;
            return;
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
      });
    RenderResult r = render(scene, ro);
    watcher.request_stop();
    if (watcher.joinable()) watcher.join();

    if (!s.images_dir.empty()) {
      const Image img = r.image();
      write_image(s.images_dir / (name + ".exr"), img);
      write_image(s.images_dir / (name + ".png"), img);
    }
    result.curves.push_back(std::move(curve));
    if (user_cancelled()) {
      result.interrupted = true;
      break;
    }
  }
  return result;
}

RenderTimeEstimate estimate_render_time(const Scene& scene, const RenderOptions& options, uint32_t trial_spp) {
  RenderTimeEstimate e;
  e.trial_spp = std::max(1u, trial_spp);
  RenderOptions ro = options;
  ro.spp = int(e.trial_spp);
  ro.time_seconds = 0;
  ro.progress = false;
  std::vector<std::pair<uint32_t, double>> passes;  // (spp, seconds) after each complete pass
  ro.on_pass = [&](const Image&, uint32_t spp, double seconds) {
    if (spp > 0 && (passes.empty() || spp > passes.back().first)) passes.emplace_back(spp, seconds);
  };
  RenderResult r = render(scene, ro);
  e.accel_seconds = r.accel_seconds;
  e.interrupted = r.interrupted;
  if (passes.empty()) return e;
  // The slope between the first and last passes is the cost of a sample per pixel; what the first pass
  // took beyond its share is setup (light sampler preparation, warm-up), paid once.
  const auto [spp0, t0] = passes.front();
  const auto [spp1, t1] = passes.back();
  if (spp1 > spp0) {
    e.seconds_per_spp = std::max(0.0, (t1 - t0) / double(spp1 - spp0));
    e.setup_seconds = std::max(0.0, t0 - e.seconds_per_spp * double(spp0));
  } else {
    e.seconds_per_spp = t1 / double(spp1);
  }
  return e;
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  if (seconds < 9.95) return fmt::format("{:.1f} s", seconds);
  if (seconds < 59.5) return fmt::format("{:.0f} s", seconds);
  const long total = std::lround(seconds);
  if (total < 3600) return fmt::format("{} min {} s", total / 60, total % 60);
  const long minutes = std::lround(seconds / 60);
  return fmt::format("{} h {:02} min", minutes / 60, minutes % 60);
}

// The command lines

namespace {

// The render options converge and master share: --integrator, --camera, --resolution (with its help),
// --seed, --threads, --max-depth.
void add_shared_render_options(CLI::App* c, std::string& integrator, std::string& resolution, RenderOptions& o,
                               const std::string& resolution_help) {
  c->add_option("--integrator", integrator, "Integrator: " + fmt::format("{}", fmt::join(integrator_names(), ", ")))
      ->capture_default_str();
  c->add_option("--camera", o.camera, "Camera name [the scene's first camera]");
  add_resolution_option(*c, resolution, resolution_help);
  add_seed_threads_depth_options(*c, o);
}

}  // namespace

CLI::App* add_converge_command(CLI::App& app, ConvergeArgs& a) {
  auto* c = app.add_subcommand("converge", "RMSE over time against a reference for several light samplers: CSV, plot, "
                                           "equal-time ratios");
  c->add_option("scene", a.scene, "Scene file (.obj, .gltf, .glb, .json) or builtin:NAME")->required();
  c->add_option("--reference", a.reference, "Reference image (.exr, .pfm; see candela master); sets the render size")
      ->required();
  c->add_option("--light-samplers", a.light_samplers,
                "Comma-separated light samplers to compare [all: " + fmt::format("{}", fmt::join(light_sampler_names(), ",")) +
                    "]")
      ->delimiter(',');
  c->add_option("--time", a.seconds, "Seconds of rendering per light sampler (whole passes, at least two)")->required();
  add_shared_render_options(c, a.integrator, a.resolution, a.options, "Image size WIDTHxHEIGHT; must match the reference [its size]");
  c->add_option("--csv", a.csv, "Write every pass' error to this .csv file");
  c->add_option("--plot", a.plot, "Write a log-log plot of RMSE over time to this .png file");
  c->add_option("--images", a.images_dir, "Write each light sampler's final image to DIR/NAME.exr and .png");
  return c;
}

int run_converge(ConvergeArgs& a) {
  RenderOptions& o = a.options;
  // Check everything cheap before loading anything: a typo costs nothing.
  if (a.light_samplers.empty()) a.light_samplers = light_sampler_names();
  const std::vector<LightSamplerKind> samplers = parse_light_sampler_list(a.light_samplers);
  o.integrator = parse_converge_integrator(a.integrator);
  if (!(a.seconds > 0) || !std::isfinite(a.seconds)) throw_user_error("--time: {} is not a positive number of seconds", a.seconds);
  if (!a.csv.empty()) check_output_file("--csv", a.csv, {".csv"});
  if (!a.plot.empty()) check_output_file("--plot", a.plot, {".png"});
  const Image reference = read_image(a.reference);
  const double reference_variance = mean_reference_variance(a.reference, reference);
  if (!a.resolution.empty()) {
    std::tie(o.width, o.height) = parse_size(a.resolution);
    if (o.width != reference.width || o.height != reference.height)
      throw_user_error("{}: the reference is {}x{} but --resolution is {}x{}", a.reference, reference.width, reference.height,
                       o.width, o.height);
  } else {
    o.width = reference.width;
    o.height = reference.height;
  }
  Scene scene = load_scene(a.scene);
  const std::string camera = camera_name(scene, o);  // fails for an unknown camera before rendering
  validate_options(o);
  if (!a.images_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(a.images_dir, ec);
    if (!std::filesystem::is_directory(a.images_dir))
      throw_user_error("--images: {}: cannot create the directory{}", a.images_dir, ec ? ": " + ec.message() : "");
  }

  std::printf("converge %s: %dx%d, camera '%s', %s integrator, max depth %d, %s per light sampler\n", scene.source.c_str(),
              o.width, o.height, camera.c_str(), name(o.integrator), o.max_depth, format_duration(a.seconds).c_str());
  std::fflush(stdout);

  ConvergeSettings s;
  s.render = o;
  s.light_samplers = samplers;
  s.reference_variance = reference_variance;
  if (reference_variance >= 0)
    std::printf("  rmse corrected for the master's own noise (%s: mean variance %.3g)\n",
                variance_path(a.reference).filename().c_str(), reference_variance);
  s.seconds = a.seconds;
  s.images_dir = a.images_dir;
  const bool tty = ::isatty(STDERR_FILENO);
  if (tty)
    s.on_point = [&](const std::string& name, const ConvergePoint& p) {
      std::fprintf(stderr, "\r  %s: %.1f / %.1f s, %u spp, rmse %.4g    ", name.c_str(), p.seconds, a.seconds, p.spp, p.rmse);
      std::fflush(stderr);
    };
  ConvergeResult r;
  {
    InterruptScope interrupt;
    s.cancel = &g_cancel;
    r = measure_convergence(scene, reference, s);
  }
  if (tty) std::fprintf(stderr, "\n");

  std::vector<std::string> written;
  if (!a.csv.empty()) {
    write_convergence_csv(a.csv, r.curves);
    written.push_back(a.csv);
  }
  if (!a.plot.empty()) {
    const std::string title = fmt::format("RMSE over time: {}, {}, {}x{}", short_scene_name(scene.source), name(o.integrator),
                                          o.width, o.height);
    write_image(a.plot, plot_convergence(r.curves, title));
    written.push_back(a.plot);
  }
  if (!a.images_dir.empty()) written.push_back(a.images_dir + "/");
  if (r.interrupted) std::printf("interrupted: results so far\n");
  std::printf("%s", convergence_summary(r.curves).c_str());
  if (!written.empty()) std::printf("wrote %s\n", fmt::format("{}", fmt::join(written, ", ")).c_str());
  return r.interrupted ? interrupted_exit_code() : 0;
}

CLI::App* add_master_command(CLI::App& app, MasterArgs& a) {
  auto* c = app.add_subcommand("master", "Render a high-sample reference image, after estimating how long it takes");
  a.light_sampler = name(kCliLightSampler);  // render's default too (any unbiased sampler converges to the same image)
  c->add_option("scene", a.scene, "Scene file (.obj, .gltf, .glb, .json) or builtin:NAME")->required();
  c->add_option("-o,--output", a.output, "Reference image to write (.exr or .pfm)")->required();
  c->add_option("--spp", a.spp, "Samples per pixel")->capture_default_str();
  c->add_option("--light-sampler", a.light_sampler,
                "Light selection: " + fmt::format("{}", fmt::join(light_sampler_names(), ", ")))
      ->capture_default_str();
  add_shared_render_options(c, a.integrator, a.resolution, a.options, "Image size WIDTHxHEIGHT [scene setting, else 640x480]");
  c->add_option("--batches", a.batches,
                 "Independent renders (seeds) the samples are split into; their spread gives the variance image "
                 "that converge uses to correct for the master's noise")
      ->check(CLI::Range(2, 1024))
      ->capture_default_str();
  c->add_flag("--dry-run", a.dry_run, "Print the estimate only");
  c->add_flag("-y,--yes", a.yes, "Do not ask before rendering (it only asks on a terminal)");
  c->add_flag("--no-progress", a.no_progress, "Do not draw the progress bar");
  return c;
}

int run_master(MasterArgs& a) {
  RenderOptions& o = a.options;
  check_output_file("-o", a.output, {".exr", ".pfm"});
  if (a.spp < 1) throw_user_error("--spp: {} must be at least 1", a.spp);
  o.light_sampler = parse_light_sampler_list({a.light_sampler}, "--light-sampler").front();
  o.integrator = parse_converge_integrator(a.integrator);
  const std::optional<std::pair<int, int>> size = parse_resolution(a.resolution);
  Scene scene = load_scene(a.scene);
  std::tie(o.width, o.height) = image_size(size, scene, {o.width, o.height});
  o.spp = a.spp;
  o.time_seconds = 0;
  validate_options(o);
  const std::string camera = camera_name(scene, o);
  std::printf("master %s: %dx%d, camera '%s', %s + %s light sampler, max depth %d, seed %llu\n", scene.source.c_str(),
              o.width, o.height, camera.c_str(), name(o.integrator), name(o.light_sampler), o.max_depth,
              static_cast<unsigned long long>(o.seed));

  // Trial
  const uint32_t trial_spp = std::min(4u, uint32_t(a.spp));
  std::printf("  trial of %u spp...\n", trial_spp);
  std::fflush(stdout);
  RenderTimeEstimate est;
  {
    InterruptScope interrupt;
    o.cancel = &g_cancel;
    est = estimate_render_time(scene, o, trial_spp);
  }
  if (est.interrupted) {
    std::printf("interrupted during the trial: nothing written\n");
    return interrupted_exit_code();
  }
  const double estimate = est.seconds(uint32_t(a.spp));
  std::printf("estimated %s for %d spp at %dx%d (BVH %s, setup %s, %.3g s per spp)\n", format_duration(estimate).c_str(),
              a.spp, o.width, o.height, format_duration(est.accel_seconds).c_str(),
              format_duration(est.setup_seconds).c_str(), est.seconds_per_spp);
  std::fflush(stdout);
  if (a.dry_run) return 0;

  // Ask on a terminal, unless --yes
  if (!a.yes && ::isatty(STDIN_FILENO) && ::isatty(STDOUT_FILENO)) {
    const bool exists = std::filesystem::exists(a.output);
    std::printf("render it%s? [Y/n] ", exists ? fmt::format(" (replacing {})", a.output).c_str() : "");
    std::fflush(stdout);
    char line[64] = {};
    if (!std::fgets(line, sizeof line, stdin) || line[0] == 'n' || line[0] == 'N') {
      std::printf("not rendered\n");
      return 0;
    }
  }

  // The render: `batches` independent renders (seeds) of spp / batches samples each. The master is their
  // mean; the spread between them gives the variance of that mean per pixel, which stays right for
  // quasi-Monte Carlo samples (whose per-pixel sample variance would overstate the error).
  o.progress = !a.no_progress && ::isatty(STDERR_FILENO);
  const int batches = std::min(a.batches, a.spp);
  RenderResult r;
  std::vector<double> sum, sum_sq;
  int done = 0;
  uint32_t spp_done = 0;
  double took_render = 0;
  {
    InterruptScope interrupt;
    o.cancel = &g_cancel;
    const uint64_t base_seed = o.seed;
    for (int b = 0; b < batches; ++b) {
      o.seed = hash_values(base_seed, uint64_t(b));
      o.spp = a.spp / batches + (b < a.spp % batches ? 1 : 0);
      r = render(scene, o);
      took_render += r.accel_seconds + r.render_seconds;
      if (r.interrupted) break;
      const Image img = r.image();
      if (sum.empty()) sum.assign(3 * img.pixels.size(), 0.0), sum_sq.assign(3 * img.pixels.size(), 0.0);
      for (size_t i = 0; i < img.pixels.size(); ++i)
        for (int c = 0; c < 3; ++c) {
          const double v = double(img.pixels[i][c]) * double(o.spp);  // weight batches by their spp
          sum[3 * i + c] += v;
          sum_sq[3 * i + c] += double(img.pixels[i][c]) * double(img.pixels[i][c]) * double(o.spp);
        }
      spp_done += uint32_t(o.spp);
      ++done;
    }
  }
  Image master(o.width, o.height), variance(o.width, o.height);
  if (done > 0) {
    for (size_t i = 0; i < master.pixels.size(); ++i)
      for (int c = 0; c < 3; ++c) {
        const double mean = sum[3 * i + c] / double(spp_done);
        // Batch means weighted by spp: variance of one sample-weighted batch, scaled to the mean of all.
        const double var_batch = std::max(0.0, sum_sq[3 * i + c] / double(spp_done) - mean * mean);
        master.pixels[i][c] = float(mean);
        variance.pixels[i][c] = done > 1 ? float(var_batch / double(done - 1)) : 0.0f;
      }
  } else {
    master = r.image();  // interrupted in the first batch: what it has
  }
  const size_t bad = write_image(a.output, master);
  if (done > 1) write_image(variance_path(a.output), variance);
  r.spp_completed = spp_done;
  r.interrupted = done < batches;
  if (bad) std::fprintf(stderr, "candela: warning: %s: %zu non-finite pixels written as black\n", a.output.c_str(), bad);
  const double took = took_render;
  if (r.interrupted)
    std::printf("interrupted at %u of %d spp: wrote %s (%u spp) after %s\n", r.spp_completed, a.spp, a.output.c_str(),
                r.spp_completed, format_duration(took).c_str());
  else
    std::printf("wrote %s: %u spp at %dx%d in %s (estimated %s)\n", a.output.c_str(), r.spp_completed, o.width, o.height,
                format_duration(took).c_str(), format_duration(estimate).c_str());
  if (r.counters.nonfinite)
    std::printf("  %llu non-finite samples dropped\n", static_cast<unsigned long long>(r.counters.nonfinite));
  return r.interrupted ? interrupted_exit_code() : 0;
}

}  // namespace candela
