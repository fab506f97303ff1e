#include "apps/candela/generate.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "apps/candela/cli_common.h"
#include "core/error.h"
#include "generate/building.h"

namespace candela {

namespace {

// --daylight and where and when its sun is (docs/BUILDINGS.md, "Daylight"); the others need --daylight.
void add_daylight_options(CLI::App& b, GenerateArgs& a) {
  auto* daylight = b.add_flag("--daylight", a.daylight,
                              "Windows in the outer walls (office block only), recorded as portals, and the JSON keys "
                              "sun, environment (sky) and portals");
  const CLI::Validator date(
      [](std::string& s) { return is_date(s) ? std::string() : fmt::format("'{}' is not a date YYYY-MM-DD (years 1900 to 2100)", s); },
      "YYYY-MM-DD");
  const CLI::Validator clock(
      [](std::string& s) { return is_clock_time(s) ? std::string() : fmt::format("'{}' is not a clock time HH:MM (00:00 to 23:59)", s); },
      "HH:MM");
  b.add_option("--date", a.date, "Local date of the sun")->check(date)->capture_default_str()->needs(daylight);
  b.add_option("--time", a.time, "Local clock time of the sun")->check(clock)->capture_default_str()->needs(daylight);
  b.add_option("--latitude", a.latitude, "Degrees, north positive")
      ->check(CLI::Range(-90.0, 90.0))->capture_default_str()->needs(daylight);
  b.add_option("--longitude", a.longitude, "Degrees, east positive")
      ->check(CLI::Range(-180.0, 180.0))->capture_default_str()->needs(daylight);
  b.add_option("--utc-offset", a.utc_offset, "Hours of local clock time ahead of UTC")
      ->check(CLI::Range(-12.0, 14.0))->capture_default_str()->needs(daylight);
  b.add_option("--turbidity", a.turbidity, "The sky's haze, 1 (very clear) to 10 (hazy)")
      ->check(CLI::Range(1.0, 10.0))->capture_default_str()->needs(daylight);
}

}  // namespace

CLI::App* add_generate_command(CLI::App& app, GenerateArgs& a) {
  auto* gen = app.add_subcommand("generate", "Generate a scene");
  gen->require_subcommand(1);
  auto* b = gen->add_subcommand("building", "A furnished office building: glTF (.glb) + Candela scene (.json)");
  b->add_option("--preset", a.preset, fmt::format("Preset: {}", fmt::join(building_presets(), ", ")))
      ->check(CLI::IsMember(building_presets()))
      ->capture_default_str();
  b->add_option("--seed", a.seed, "Seed: the same seed always gives the same files")->capture_default_str();
  b->add_option("-o,--output", a.output, "Scene file to write (.json; the .glb goes beside it) [PRESET.json]");
  b->add_option("--storeys", a.storeys, "Override the preset's storeys")->check(CLI::Range(1, 100));
  b->add_option("--wings", a.wings, "Override the preset's corridors per storey")->check(CLI::Range(1, 100));
  b->add_option("--rooms-per-side", a.rooms_per_side, "Override the preset's rooms on each side of a corridor")
      ->check(CLI::Range(1, 1000));
  b->add_option("--lights-off", a.lights_off, "Override the preset's share of rooms with every light off")
      ->check(CLI::Range(0.0f, 1.0f));
  add_daylight_options(*b, a);
  return b;
}

int run_generate(const GenerateArgs& a) {
  const std::string out = a.output.empty() ? a.preset + ".json" : a.output;
  check_output_file("-o", out, {".json"});
  BuildingParams p = building_preset(a.preset);
  if (p.hall && (a.storeys || a.wings || a.rooms_per_side || a.lights_off))
    throw_user_error("--storeys, --wings, --rooms-per-side and --lights-off do not apply to the '{}' preset (one hall)", a.preset);
  if (a.storeys) p.storeys = *a.storeys;
  if (a.wings) p.wings = *a.wings;
  if (a.rooms_per_side) p.rooms_per_side = *a.rooms_per_side;
  if (a.lights_off) p.lights_off_share = *a.lights_off;
  if (a.daylight && p.hall) throw_user_error("--daylight does not apply to the '{}' preset (one hall; outer windows are the office block's)", a.preset);
  p.daylight.enabled = a.daylight;
  p.daylight.date = a.date;
  p.daylight.time = a.time;
  p.daylight.latitude = a.latitude;
  p.daylight.longitude = a.longitude;
  p.daylight.utc_offset = a.utc_offset;
  p.daylight.turbidity = a.turbidity;

  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  Building b = generate_building(p, a.seed);
  const auto t1 = clock::now();
  const std::filesystem::path glb = write_building(b, out);
  const auto t2 = clock::now();
  size_t rooms = 0, rooms_off = 0, closed = 0;
  for (const Space& s : b.spaces)
    if (s.kind == SpaceKind::Room) ++rooms, rooms_off += s.lights_off, closed += s.door_closed;
  size_t points = 0, spots = 0;
  for (const Light& l : b.scene.lights) (std::holds_alternative<PointLight>(l) ? points : spots) += 1;
  const double gen_s = std::chrono::duration<double>(t1 - t0).count(), write_s = std::chrono::duration<double>(t2 - t1).count();
  fmt::print("{} (preset {}, seed {}): {} storeys, {} rooms ({} with lights off, {} with the door shut)\n", out, a.preset,
             a.seed, p.hall ? 1 : p.storeys, p.hall ? 1 : rooms, rooms_off, closed);
  fmt::print("  {} triangles, {} lights ({} ceiling panels, {} point, {} spot), {} cameras, {} camera paths\n",
             b.triangle_count(), b.light_count(), b.panel_lights, points, spots, b.scene.cameras.size(),
             b.scene.camera_paths.size());
  if (p.daylight.enabled)
    fmt::print("  daylight: {} outer windows (portals) in {} rooms; sun at {}, {} on {} {} (UTC{:+g}), sky turbidity {:g}\n",
               b.portals.size(), std::count_if(b.spaces.begin(), b.spaces.end(), [](const Space& s) { return s.outer_window; }),
               p.daylight.latitude, p.daylight.longitude, p.daylight.date, p.daylight.time, p.daylight.utc_offset,
               p.daylight.turbidity);
  fmt::print("  generated in {:.2f} s, written in {:.2f} s ({}: {:.1f} MB)\n", gen_s, write_s, glb.filename().string(),
             double(std::filesystem::file_size(glb)) / 1e6);
  return 0;
}

}  // namespace candela
