#include "apps/candela/generate.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "apps/candela/cli_common.h"
#include "core/error.h"
#include "generate/building.h"

namespace candela {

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
  fmt::print("  generated in {:.2f} s, written in {:.2f} s ({}: {:.1f} MB)\n", gen_s, write_s, glb.filename().string(),
             double(std::filesystem::file_size(glb)) / 1e6);
  return 0;
}

}  // namespace candela
