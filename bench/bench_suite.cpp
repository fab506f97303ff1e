// The benchmark suite runner: every scene of bench/suite.json through the candela binary, then the
// tables of docs/BENCHMARKS.md rewritten from the measurements.
//
//   ./build/bench/bench_suite [--only small,soda] [--no-quality] [--quick] [--no-update]
//
// Per scene: generate it (presets), render a first image at 1 spp (load time, BVH build, peak memory),
// render for a fixed time (path-tracer samples per second), count the lights unoccluded from the camera,
// and, unless --no-quality, make the master image (candela master) and run the equal-time comparison of
// the light samplers (candela converge). Everything lands in bench-out/suite/; results.json holds the
// numbers, and the tables between the <!-- suite:... --> markers of docs/BENCHMARKS.md are replaced.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Options {
  fs::path suite = "bench/suite.json";
  fs::path out = "bench-out/suite";
  fs::path candela = "build/candela";
  fs::path doc = "docs/BENCHMARKS.md";
  std::vector<std::string> only;
  bool quality = true, quick = false, update = true, reuse_masters = false, quality_only = false;
  int seeds = 0;         // equal-time runs per scene, seeds seed, seed + 1, ... (0: the suite's setting, else 1)
  double seconds = 0;    // per sampler and seed (0: the suite's setting)
  std::string light_samplers, integrators;  // comma-separated overrides of the suite's lists
};

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string v; std::getline(ss, v, ',');)
    if (!v.empty()) out.push_back(v);
  return out;
}

double median_of(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs a shell command with stdout to `log`; exits the runner when it fails.
void run(const std::string& cmd, const fs::path& log) {
  fmt::print("  $ {}\n", cmd);
  std::fflush(stdout);
  const int rc = std::system((cmd + " > " + log.string() + " 2>&1").c_str());
  if (rc != 0) {
    fmt::print(stderr, "bench_suite: command failed ({}): {}\n{}\n", rc, cmd, slurp(log));
    std::exit(1);
  }
}

json merged(const json& defaults, const json& scene, const char* key) {
  json m = defaults.value(key, json::object());
  if (scene.contains(key))
    for (const auto& [k, v] : scene[key].items()) m[k] = v;
  return m;
}

// log-log interpolation of a sampler's RMSE curve at time t (clamped to its first and last pass).
double rmse_at(const std::vector<std::pair<double, double>>& curve, double t) {
  if (curve.empty()) return kNaN;
  if (t <= curve.front().first) return curve.front().second;
  for (size_t i = 1; i < curve.size(); ++i)
    if (curve[i].first >= t) {
      const auto [t0, e0] = curve[i - 1];
      const auto [t1, e1] = curve[i];
      const double u = (std::log(t) - std::log(t0)) / (std::log(t1) - std::log(t0));
      return std::exp(std::log(e0) + u * (std::log(e1) - std::log(e0)));
    }
  return curve.back().second;
}

std::string thousands(double v) {
  const std::string digits = fmt::format("{:.0f}", v);
  std::string s;
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && digits[i - 1] != '-' && (digits.size() - i) % 3 == 0) s += ',';
    s += digits[i];
  }
  return s;
}

std::string sig(double v) { return std::isfinite(v) ? fmt::format("{:.3g}", v) : "-"; }

std::string replace_block(const std::string& doc, const std::string& name, const std::string& body) {
  const std::string begin = "<!-- suite:" + name + " -->", end = "<!-- /suite:" + name + " -->";
  const size_t a = doc.find(begin), b = doc.find(end);
  if (a == std::string::npos || b == std::string::npos || b < a)
    return doc + "\n" + begin + "\n" + body + end + "\n";
  return doc.substr(0, a + begin.size()) + "\n" + body + doc.substr(b);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        fmt::print(stderr, "bench_suite: {} needs a value\n", a);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--suite") o.suite = value();
    else if (a == "--out") o.out = value();
    else if (a == "--candela") o.candela = value();
    else if (a == "--doc") o.doc = value();
    else if (a == "--only") {
      std::stringstream ss(value());
      for (std::string s; std::getline(ss, s, ',');) o.only.push_back(s);
    } else if (a == "--no-quality") o.quality = false;
    else if (a == "--quick") o.quick = true;
    else if (a == "--no-update") o.update = false;
    else if (a == "--reuse-masters") o.reuse_masters = true;
    else if (a == "--quality-only") o.quality_only = true;
    else if (a == "--seeds") o.seeds = std::atoi(value().c_str());
    else if (a == "--seconds") o.seconds = std::atof(value().c_str());
    else if (a == "--light-samplers") o.light_samplers = value();
    else if (a == "--integrators") o.integrators = value();
    else if (a == "--help" || a == "-h") {
      std::puts("bench_suite [--suite bench/suite.json] [--out bench-out/suite] [--candela build/candela] [--doc docs/BENCHMARKS.md]\n"
                "            [--only NAME,NAME] [--no-quality] [--quick] [--no-update] [--reuse-masters] [--quality-only]\n"
                "            [--seeds N] [--seconds T] [--light-samplers A,B] [--integrators path,bdpt]\n"
                "Run from the repository root. --quick: masters at 1/16 of their spp, 1 s per sampler, 2 s speed runs\n"
                "(a smoke test; the tables it writes say so). --no-update: leave docs/BENCHMARKS.md alone.\n"
                "--reuse-masters: keep master images already in the output directory (after a change that\n"
                "cannot change the converged image, such as a new light sampler). --quality-only: only the masters\n"
                "and the equal-time runs. --seeds N: N equal-time runs per scene (seeds S, S + 1, ...), tabled as the\n"
                "median and worst RMSE per sampler with the worst pixel's share of the squared error.");
      return 0;
    } else {
      fmt::print(stderr, "bench_suite: unknown option '{}' (see --help)\n", a);
      return 2;
    }
  }
  json suite;
  try {
    suite = json::parse(slurp(o.suite), nullptr, true, true);
  } catch (const json::exception& e) {
    fmt::print(stderr, "bench_suite: {}: {}\n", o.suite.string(), e.what());
    return 2;
  }
  if (!fs::exists(o.candela)) {
    fmt::print(stderr, "bench_suite: {}: no such file (build first: bash scripts/build.sh)\n", o.candela.string());
    return 2;
  }
  fs::create_directories(o.out);
  const json& d = suite["defaults"];
  const std::string candela = o.candela.string();
  json results = json::object();
  const fs::path results_path = o.out / "results.json";
  if (fs::exists(results_path)) results = json::parse(slurp(results_path));  // keep scenes not rerun

  for (const json& sc : suite["scenes"]) {
    const std::string name = sc["name"];
    if (!o.only.empty() && std::find(o.only.begin(), o.only.end(), name) == o.only.end()) continue;
    fmt::print("{}\n", name);
    json r = results.value(name, json::object());  // a partial rerun (--no-quality) keeps the rest
    const std::string res = sc.value("resolution", d.value("resolution", std::string("160x120")));
    const int depth = sc.value("max_depth", d.value("max_depth", 5));
    const std::string camera = sc["camera"];
    std::string scene;
    if (sc.contains("generate")) {
      const json& g = sc["generate"];
      scene = (o.out / (name + ".json")).string();
      std::string cmd = fmt::format("{} generate building --preset {} --seed {} -o {}", candela, g["preset"].get<std::string>(),
                                    g.value("seed", 1), scene);
      if (g.contains("lights_off")) cmd += fmt::format(" --lights-off {}", g["lights_off"].get<double>());
      const fs::path log = o.out / (name + "-generate.txt");
      run(cmd, log);
      std::smatch m;
      const std::string text = slurp(log);
      if (std::regex_search(text, m, std::regex("generated in ([0-9.]+) s, written in ([0-9.]+) s"))) {
        r["generate_seconds"] = std::stod(m[1]);
        r["write_seconds"] = std::stod(m[2]);
      }
    } else {
      scene = sc["file"];
    }
    // First image: load, BVH, peak memory
    const std::string common = fmt::format("--camera {} --max-depth {} --no-progress", camera, depth);
    if (!o.quality_only) {
    run(fmt::format("{} render {} {} --spp 1 --resolution {} --stats {} -o {}", candela, scene, common, res,
                    (o.out / (name + "-first.json")).string(), (o.out / (name + "-first.exr")).string()),
        o.out / (name + "-first.txt"));
    const json first = json::parse(slurp(o.out / (name + "-first.json")));
    r["triangles"] = first["triangles"];
    r["lights"] = first["lights"]["total"];
    r["load_seconds"] = first["wall_seconds"]["load"];
    r["bvh_seconds"] = first["wall_seconds"]["accel_build"];
    r["peak_memory_bytes"] = first["peak_memory_bytes"];
    // Visibility from the camera
    const fs::path info_log = o.out / (name + "-info.txt");
    run(fmt::format("{} info {} --camera {}", candela, scene, camera), info_log);
    std::smatch m;
    const std::string info = slurp(info_log);
    if (std::regex_search(info, m, std::regex("lights unoccluded from camera '[^']*' ([0-9]+) of ([0-9]+)")))
      r["lights_unoccluded"] = std::stoll(m[1]);
    if (!sc.value("scale_only", false)) {
      // Path-tracer speed with the default light sampler
      const double secs = o.quick ? 2.0 : d.value("speed_seconds", 10.0);
      const fs::path estimate = o.out / (name + "-importance.json");
      run(fmt::format("{} render {} {} --time {} --spp 0 --resolution {} --stats {} -o {} --importance-out {}", candela, scene,
                      common, secs, d.value("speed_resolution", std::string("320x240")),
                      (o.out / (name + "-speed.json")).string(), (o.out / (name + "-speed.exr")).string(), estimate.string()),
          o.out / (name + "-speed.txt"));
      // Relevant lights, as the paper counts them: those the view-importance estimate credits at all,
      // and how few of them carry 99% of the estimate.
      if (fs::exists(estimate)) {
        const json est = json::parse(slurp(estimate));
        std::vector<double> shares;
        for (const json& l : est["per_light"]) shares.push_back(l["share"].get<double>());
        std::sort(shares.rbegin(), shares.rend());
        size_t credited = 0, carry99 = 0;
        double acc = 0;
        for (double v : shares) credited += v > 0;
        for (double v : shares) {
          if (acc >= 0.99) break;
          acc += v;
          ++carry99;
        }
        r["lights_credited"] = credited;
        r["lights_99pct"] = carry99;
      }
      const json speed = json::parse(slurp(o.out / (name + "-speed.json")));
      r["samples_per_second"] = speed["samples"].get<double>() / speed["wall_seconds"]["render"].get<double>();
      r["light_sampler"] = speed["light_sampler"];
    }
    }  // !quality_only
    if (o.quality && !sc.value("scale_only", false)) {
      const json ms = merged(d, sc, "master");
      const json et = merged(d, sc, "equal_time");
      const int spp = std::max(16, ms.value("spp", 4096) / (o.quick ? 16 : 1));
      const fs::path master = o.out / (name + "-master.exr");
      if (!(o.reuse_masters && fs::exists(master)))
        run(fmt::format("{} master {} {} -o {} --spp {} --resolution {} --light-sampler {} --batches {} --seed {} --yes",
                        candela, scene, common, master.string(), spp, res,
                        ms.value("light_sampler", std::string("importance-bvh")), ms.value("batches", 8), ms.value("seed", 1000)),
            o.out / (name + "-master.txt"));
      r["master_spp"] = spp;
      // Per sampler: samples per second and the share of its shadow rays that reach the chosen light
      for (const char* ls : {"uniform", "bvh", "importance-bvh", "cache"}) {
        if (o.quality_only) break;
        const fs::path stats = o.out / fmt::format("{}-reach-{}.json", name, ls);
        run(fmt::format("{} render {} {} --time {} --spp 0 --resolution {} --light-sampler {} --stats {} -o {}", candela,
                        scene, common, o.quick ? 1.0 : 3.0, res, ls, stats.string(),
                        (o.out / fmt::format("{}-reach-{}.exr", name, ls)).string()),
            o.out / fmt::format("{}-reach-{}.txt", name, ls));
        const json st = json::parse(slurp(stats));
        r["reach"][ls] = st["light_shadow_rays"]["unoccluded_share"];
        r["sampler_speed"][ls] = st["samples"].get<double>() / st["wall_seconds"]["render"].get<double>();
        if (st.contains("cache")) r["cache"] = st["cache"];
      }
      const double secs = o.quick ? 1.0 : o.seconds > 0 ? o.seconds : et.value("seconds", 6.0);
      const int seeds = std::max(1, o.seeds > 0 ? o.seeds : et.value("seeds", 1));
      const std::string samplers = !o.light_samplers.empty() ? o.light_samplers : et.value("light_samplers", std::string());
      std::vector<std::string> integrators = split_list(o.integrators);
      if (integrators.empty())
        for (const std::string i : et.value("integrators", json::array({"path"}))) integrators.push_back(i);
      for (const std::string& integrator : integrators) {
        json per_seed = json::object();  // sampler -> {"rmse": [...], "worst_share": [...], "mae": [...]}
        double seconds_min = kInf;
        for (int k = 0; k < seeds; ++k) {
          const int seed = et.value("seed", 7) + k;
          const std::string tag = seeds > 1 ? fmt::format("{}-{}-s{}", name, integrator, seed) : fmt::format("{}-{}", name, integrator);
          const fs::path csv = o.out / (tag + ".csv");
          run(fmt::format("{} converge {} --camera {} --max-depth {} --reference {} --integrator {} --light-samplers {} --time {} "
                          "--seed {} --csv {} --plot {}",
                          candela, scene, camera, depth, master.string(), integrator, samplers, secs, seed, csv.string(),
                          (o.out / (tag + ".png")).string()),
              o.out / (tag + ".txt"));
          // Each sampler's RMSE at the latest time every sampler reached, and its last pass's tail
          std::map<std::string, std::vector<std::pair<double, double>>> curves;
          std::map<std::string, std::pair<double, double>> tail;  // worst pixel's share, mean absolute error
          std::ifstream in(csv);
          std::string line;
          std::getline(in, line);
          std::vector<std::string> order;
          while (std::getline(in, line)) {
            std::stringstream ls(line);
            std::vector<std::string> f;
            for (std::string c; std::getline(ls, c, ',');) f.push_back(c);
            if (f.size() < 5) continue;
            if (!curves.count(f[0])) order.push_back(f[0]);
            curves[f[0]].emplace_back(std::stod(f[2]), std::stod(f[4]));
            if (f.size() >= 9) tail[f[0]] = {std::stod(f[7]), std::stod(f[8])};
          }
          double t = kInf;
          for (const auto& [s, c] : curves) t = std::min(t, c.back().first);
          seconds_min = std::min(seconds_min, t);
          json q;
          q["seconds"] = t;
          for (const std::string& s : order) {
            q["rmse"][s] = rmse_at(curves[s], t);
            per_seed[s]["rmse"].push_back(rmse_at(curves[s], t));
            per_seed[s]["worst_share"].push_back(tail.count(s) ? tail[s].first : kNaN);
            per_seed[s]["mae"].push_back(tail.count(s) ? tail[s].second : kNaN);
          }
          if (k == 0) r["equal_time"][integrator] = q;
        }
        r["seeds"][integrator] = {{"count", seeds}, {"seconds", seconds_min}, {"samplers", per_seed}};
      }
    }
    r["quick"] = o.quick;
    results[name] = r;
    std::ofstream(results_path) << results.dump(1) << "\n";
  }

  // ---- Tables ----
  const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
  std::string scale = fmt::format(
      "Written by `./build/bench/bench_suite` on {}{}. Resolution {} for the first image, {} for the speed run "
      "({} s, default light sampler, both cores).\n\n",
      date, o.quick ? " in --quick mode (a smoke test, not measurements)" : "", d.value("resolution", std::string()),
      d.value("speed_resolution", std::string()), o.quick ? 2.0 : d.value("speed_seconds", 10.0));
  scale += "| scene | triangles | lights | generate + write (s) | load (s) | BVH (s) | peak memory (MB) | bytes / triangle | PT samples/s | lights unoccluded from the camera | lights the estimate credits (99% in) |\n";
  scale += "|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::map<std::string, std::string> quality;  // per integrator
  auto quality_header = [](const std::string& integrator) {
    return fmt::format(
        "RMSE against the master at equal time, {} (lower is better; each sampler's curve interpolated at the latest "
        "time all reached), and the other samplers' RMSE over the light cache's (> 1: cache wins; the issue's goals: "
        "bvh / cache >= 3 and uniform / cache >= 10 on occluded scenes, best other / cache >= 1 / 1.1 on open ones).\n\n"
        "| scene | lights | time (s) | uniform | power | bvh | importance | importance-bvh | cache | uniform / cache | "
        "bvh / cache | best other / cache |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        integrator == "path" ? "path tracer" : integrator == "bdpt" ? "bidirectional path tracer" : integrator);
  };
  for (const json& sc : suite["scenes"]) {
    const std::string name = sc["name"];
    if (!results.contains(name)) continue;
    const json& r = results[name];
    const double tris = r.value("triangles", 0.0), mem = r.value("peak_memory_bytes", 0.0);
    const double lights = r.value("lights", 0.0);
    const std::string gen = r.contains("generate_seconds")
                                ? fmt::format("{:.2f} + {:.2f}", r["generate_seconds"].get<double>(), r["write_seconds"].get<double>())
                                : "-";
    const std::string seen = r.contains("lights_unoccluded")
                                 ? fmt::format("{} ({:.2f}%)", thousands(r["lights_unoccluded"].get<double>()),
                                               100.0 * r["lights_unoccluded"].get<double>() / std::max(lights, 1.0))
                                 : "-";
    const std::string credited = r.contains("lights_credited")
                                     ? fmt::format("{} ({})", thousands(r["lights_credited"].get<double>()),
                                                   thousands(r["lights_99pct"].get<double>()))
                                     : "-";
    scale += fmt::format("| {} | {} | {} | {} | {:.2f} | {:.2f} | {:.0f} | {:.0f} | {} | {} | {} |\n", name, thousands(tris),
                         thousands(lights), gen, r.value("load_seconds", 0.0), r.value("bvh_seconds", 0.0), mem / 1e6,
                         mem / std::max(tris, 1.0),
                         r.contains("samples_per_second") ? thousands(r["samples_per_second"].get<double>()) : "-", seen,
                         credited);
    const json equal_time = r.value("equal_time", json::object());  // named: items() would dangle on a temporary
    for (const auto& [integrator, q] : equal_time.items()) {
      if (!quality.count(integrator)) quality[integrator] = quality_header(integrator);
      std::string row = fmt::format("| {} | {} | {:.2f} |", name, thousands(lights), q["seconds"].get<double>());
      double best_other = kInf, cache = kNaN;
      auto rmse = [&](const char* s) { return q["rmse"].contains(s) ? q["rmse"][s].get<double>() : kNaN; };
      for (const char* s : {"uniform", "power", "bvh", "importance", "importance-bvh", "cache"}) {
        const double v = rmse(s);
        row += fmt::format(" {} |", sig(v));
        if (std::string(s) == "cache") cache = v;
        else if (std::isfinite(v)) best_other = std::min(best_other, v);
      }
      row += fmt::format(" {} | {} | {} |\n", sig(rmse("uniform") / cache), sig(rmse("bvh") / cache), sig(best_other / cache));
      quality[integrator] += row;
    }
  }
  // Several seeds: per sampler the median and worst RMSE at equal time and the worst pixel's share
  std::map<std::string, std::string> seeded;  // per integrator
  for (const json& sc : suite["scenes"]) {
    const std::string name = sc["name"];
    if (!results.contains(name) || !results[name].contains("seeds")) continue;
    const json& r = results[name];
    for (const auto& [integrator, q] : r["seeds"].items()) {
      if (q["count"].get<int>() < 2) continue;
      const json& per = q["samplers"];
      std::vector<std::string> names;
      for (const char* s : {"uniform", "power", "bvh", "importance", "importance-bvh", "cache"})
        if (per.contains(s)) names.push_back(s);
      if (!seeded.count(integrator)) {
        std::string head = fmt::format(
            "RMSE against the master at equal time over several seeds, {}: per sampler the median and the worst RMSE "
            "of the seeds, and in brackets the median over the seeds of the worst pixel's share of the squared error "
            "(of the last pass); the ratios are of the medians, and `cache max / min` is the spread of the cache's "
            "RMSE over the seeds.\n\n| scene | seeds | time (s) |",
            integrator == "path" ? "path tracer" : integrator == "bdpt" ? "bidirectional path tracer" : integrator);
        for (const std::string& s : names) head += fmt::format(" {} |", s);
        head += " uniform / cache | bvh / cache | best other / cache | cache max / min |\n|---|---|---|";
        for (size_t i = 0; i < names.size() + 4; ++i) head += "---|";
        seeded[integrator] = head + "\n";
      }
      std::string row = fmt::format("| {} | {} | {:.1f} |", name, q["count"].get<int>(), q["seconds"].get<double>());
      std::map<std::string, double> med;
      for (const std::string& s : names) {
        const std::vector<double> v = per[s]["rmse"].get<std::vector<double>>();
        std::vector<double> share;
        for (const json& x : per[s]["worst_share"])
          if (x.is_number()) share.push_back(x.get<double>());
        med[s] = median_of(v);
        row += fmt::format(" {} / {} ({:.1f}%) |", sig(med[s]), sig(*std::max_element(v.begin(), v.end())), 100 * median_of(share));
      }
      auto m = [&](const char* s) { return med.count(s) ? med[s] : kNaN; };
      double best_other = kInf;
      for (const auto& [s, v] : med)
        if (s != "cache" && std::isfinite(v)) best_other = std::min(best_other, v);
      double spread = kNaN;
      if (per.contains("cache")) {
        const std::vector<double> v = per["cache"]["rmse"].get<std::vector<double>>();
        spread = *std::max_element(v.begin(), v.end()) / *std::min_element(v.begin(), v.end());
      }
      row += fmt::format(" {} | {} | {} | {} |\n", sig(m("uniform") / m("cache")), sig(m("bvh") / m("cache")),
                         sig(best_other / m("cache")), sig(spread));
      seeded[integrator] += row;
    }
  }
  std::string reach =
      "Light-sampler shadow rays that reach the light they were aimed at, samples per second at 160x120 (3 s "
      "path-tracer runs, the cache's learning pass and build included), and the cache itself.\n\n"
      "| scene | reach uniform | reach bvh | reach importance-bvh | reach cache | samples/s uniform | bvh | importance-bvh | "
      "cache | cache / bvh | cells | bytes / cell | cache build (s) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& sc : suite["scenes"]) {
    const std::string name = sc["name"];
    if (!results.contains(name) || !results[name].contains("reach")) continue;
    const json& r = results[name];
    auto pct = [&](const char* s) { return r["reach"].contains(s) ? fmt::format("{:.1f}%", 100 * r["reach"][s].get<double>()) : std::string("-"); };
    auto sps = [&](const char* s) { return r["sampler_speed"].contains(s) ? r["sampler_speed"][s].get<double>() : kNaN; };
    const json c = r.value("cache", json::object());
    reach += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.0f} | {:.3f} |\n", name, pct("uniform"), pct("bvh"),
                         pct("importance-bvh"), pct("cache"), thousands(sps("uniform")), thousands(sps("bvh")),
                         thousands(sps("importance-bvh")), thousands(sps("cache")), sig(sps("cache") / sps("bvh")),
                         thousands(c.value("cells", 0.0)), c.value("bytes_per_cell", 0.0), c.value("build_seconds", 0.0));
  }
  auto has_scale = [&](const char* n) {
    return results.contains(n) && results[n].contains("lights") && results[n].contains("peak_memory_bytes");
  };
  if (has_scale("soda") && has_scale("soda-dark")) {
    const json &a = results["soda"], &b = results["soda-dark"];
    const double dl = a["lights"].get<double>() - b["lights"].get<double>();
    const double dm = a["peak_memory_bytes"].get<double>() - b["peak_memory_bytes"].get<double>();
    scale += fmt::format("\nMemory per light: soda and soda-dark have the same geometry; soda-dark has {} fewer lights "
                         "(its rooms' lights are off) and peaks {:.0f} MB lower: {:.0f} bytes per light, all light "
                         "structures included (light list, light BVH, view-importance estimate, sampler tables).\n",
                         thousands(dl), dm / 1e6, dl > 0 ? dm / dl : 0.0);
  }
  if (o.update) {
    std::string doc = slurp(o.doc);
    doc = replace_block(doc, "scale", scale);
    doc = replace_block(doc, "reach", reach);
    for (const auto& [integrator, table] : quality) doc = replace_block(doc, "quality-" + integrator, table);
    for (const auto& [integrator, table] : seeded) doc = replace_block(doc, "seeds-" + integrator, table);
    std::ofstream(o.doc) << doc;
    fmt::print("rewrote the suite tables of {}\n", o.doc.string());
  }
  std::fputs(scale.c_str(), stdout);
  std::fputs(reach.c_str(), stdout);
  for (const auto& [integrator, table] : quality) std::fputs(table.c_str(), stdout);
  for (const auto& [integrator, table] : seeded) std::fputs(table.c_str(), stdout);
  return 0;
}
