#include "scene/daylight.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <vector>

namespace candela {

void bake_sky(Environment& env, const SkyModel& sky, int width, float ground, const Vec3f& sun_e) {
  env.width = width, env.height = width / 2;
  env.texels.assign(size_t(env.width) * size_t(env.height), Vec3f(0.0f));
  const int horizon = env.height / 2;
  double e[3] = {0, 0, 0};  // the sky's horizontal irradiance, by the texels' solid angles
  for (int y = 0; y < horizon; ++y) {
    const double t0 = kPiD * y / env.height, t1 = kPiD * (y + 1) / env.height;
    const double cos_weight = 0.5 * (std::sin(t1) * std::sin(t1) - std::sin(t0) * std::sin(t0)) * 2 * kPiD / env.width;
    for (int x = 0; x < env.width; ++x) {
      const Vec3f L = preetham_sky_radiance(
          sky, environment_direction(env, (float(x) + 0.5f) / float(env.width), (float(y) + 0.5f) / float(env.height)));
      env.texels[size_t(y) * size_t(env.width) + size_t(x)] = L;
      for (int c = 0; c < 3; ++c) e[c] += double(L[c]) * cos_weight;
    }
  }
  const float sun_up = std::max(0.0f, sky.sun_dir.y / std::max(1e-30f, length(sky.sun_dir)));
  const Vec3f sky_e(static_cast<float>(e[0]), static_cast<float>(e[1]), static_cast<float>(e[2]));
  const Vec3f ground_L = (sky_e + sun_e * sun_up) * (ground * kInvPi);
  for (size_t i = size_t(horizon) * size_t(env.width); i < env.texels.size(); ++i) env.texels[i] = ground_L;
}

void build_environment_distribution(Environment& env) {
  std::vector<float> w(env.texels.size());
  for (int y = 0; y < env.height; ++y) {
    const float sin_theta = std::sin(kPi * (float(y) + 0.5f) / float(env.height));
    for (int x = 0; x < env.width; ++x) {
      const size_t i = size_t(y) * size_t(env.width) + size_t(x);
      w[i] = luminance(env.texels[i]) * sin_theta;
    }
  }
  env.distribution = AliasTable(w);
}

std::string set_time_of_day(Scene& scene, double local_hours) {
  if (!scene.daylight) return "the scene's sun is not placed by date and time (JSON \"sun\" with latitude, date, time)";
  if (!(local_hours >= 0 && local_hours <= 24)) return fmt::format("time of day {} is outside [0, 24] hours", local_hours);
  Daylight& d = *scene.daylight;
  auto* sun = d.sun < scene.lights.size() ? std::get_if<DistantLight>(&scene.lights[d.sun]) : nullptr;
  if (!sun) return "the scene's daylight has no sun";
  SunPlace place = d.place;
  place.local_hours = local_hours;
  if (const std::string problem = sun_place_problem(place); !problem.empty()) return problem;
  const Vec3f dir = sun_direction(place);
  const SkyModel sky{dir, d.turbidity};
  if (const std::string problem = sky_problem(sky); !problem.empty()) return problem;
  d.place = place;
  sun->direction = dir;
  if (d.irradiance_from_sky) sun->irradiance = preetham_sun_irradiance_sky_units(sky);
  if (d.sky < scene.environments.size()) {
    Environment& env = scene.environments[d.sky];
    bake_sky(env, sky, d.sky_width, d.ground_albedo, sun->irradiance);
    build_environment_distribution(env);
  }
  return "";
}

std::optional<double> parse_clock(const std::string& text) {
  int h = 0, m = 0, sec = 0;
  char tail = 0;
  const int n = std::sscanf(text.c_str(), "%d:%d:%d%c", &h, &m, &sec, &tail);
  if ((n != 2 && n != 3) || h < 0 || h > 24 || m < 0 || m > 59 || sec < 0 || sec > 59 || (h == 24 && (m > 0 || sec > 0)))
    return std::nullopt;
  return double(h) + double(m) / 60.0 + double(sec) / 3600.0;
}

std::string clock_text(double local_hours) {
  const int minutes = int(std::lround(local_hours * 60.0));
  return fmt::format("{:02d}:{:02d}", minutes / 60, minutes % 60);
}

}  // namespace candela
