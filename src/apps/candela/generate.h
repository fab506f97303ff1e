// `candela generate building`: writes a procedural building (glTF + Candela JSON) from a preset and a
// seed (docs/BUILDINGS.md).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace CLI {
class App;
}

namespace candela {

struct GenerateArgs {
  std::string preset = "small";
  uint64_t seed = 1;
  std::string output;  // .json; default <preset>.json
  std::optional<int> storeys, wings, rooms_per_side;
  std::optional<float> lights_off;
  // Outer windows, portals, sun and sky (BuildingParams::daylight); the rest only go to the JSON.
  bool daylight = false;
  std::string date = "2026-06-21", time = "10:00";
  double latitude = 37.87, longitude = -122.26, utc_offset = -7, turbidity = 3;
};

// Adds `generate` with its `building` subcommand to `app`; returns the `building` subcommand.
CLI::App* add_generate_command(CLI::App& app, GenerateArgs& args);
int run_generate(const GenerateArgs& args);

}  // namespace candela
