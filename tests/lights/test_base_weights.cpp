// Tests of base_light_weights (lights/lightsamplers.h), the half-power, half-uniform base distribution
// of the estimation pass, the importance samplers' floor and the frame loop: bit for bit against the
// formulas it replaced (all lights on, as create_light_sampler and estimation_light_sampler computed it;
// with an enabled mask, as FrameRenderer::base_weights did). Exact checks only (fixed seeds).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "lights/lightsamplers.h"
#include "scene/loaders.h"

namespace candela {
namespace {

// All lights on: the driver's and the estimation sampler's own expression.
std::vector<float> direct_all_on(const std::vector<float>& power) {
  std::vector<float> base(power.size());
  double total = 0;
  for (float p : power) total += double(p);
  for (size_t i = 0; i < base.size(); ++i)
    base[i] = float(0.5 * (total > 0 ? double(power[i]) / total : 0.0) + 0.5 / double(base.size()));
  return base;
}

// With a mask: the frame loop's expression (powers of lights that are off read as 0).
std::vector<float> direct_masked(const std::vector<float>& light_power, const std::vector<uint8_t>& enabled) {
  const size_t n = light_power.size();
  std::vector<double> power(n, 0.0);
  for (size_t i = 0; i < n; ++i)
    if (enabled[i]) power[i] = double(light_power[i]);
  double total = 0;
  size_t on = 0;
  for (size_t i = 0; i < n; ++i) {
    total += power[i];
    on += enabled[i] ? 1 : 0;
  }
  std::vector<float> w(n, 0.0f);
  for (size_t i = 0; i < n; ++i)
    if (enabled[i]) w[i] = float(0.5 * (total > 0 ? power[i] / total : 0.0) + 0.5 / double(std::max<size_t>(on, 1)));
  return w;
}

// Bit for bit (EXPECT_EQ on floats would take -0 for +0).
void expect_bits(const std::vector<float>& got, const std::vector<float>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    uint32_t a = 0, b = 0;
    std::memcpy(&a, &got[i], 4);
    std::memcpy(&b, &want[i], 4);
    EXPECT_EQ(a, b) << "light " << i << ": " << got[i] << " against " << want[i];
  }
}

// Powers over many magnitudes, some zero, so that the double sum's rounding order matters.
std::vector<float> random_powers(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> exponent(-8.0f, 8.0f);
  std::vector<float> p(n);
  for (size_t i = 0; i < n; ++i) p[i] = rng() % 7 == 0 ? 0.0f : std::exp2(exponent(rng)) * (1 + float(rng() % 1000) / 7.0f);
  return p;
}

TEST(BaseLightWeights, AllOnMatchesDirectFormula) {
  for (size_t n : {size_t(0), size_t(1), size_t(2), size_t(17), size_t(1000), size_t(4099)}) {
    const std::vector<float> power = random_powers(n, uint32_t(n) + 1);
    SCOPED_TRACE(n);
    expect_bits(base_light_weights(power), direct_all_on(power));
    // An all-ones mask is the same as no mask
    expect_bits(base_light_weights(power, std::vector<uint8_t>(n, 1)), direct_all_on(power));
  }
}

TEST(BaseLightWeights, ZeroPowerIsUniform) {
  const std::vector<float> power(5, 0.0f);
  const std::vector<float> w = base_light_weights(power);
  expect_bits(w, direct_all_on(power));
  for (float x : w) EXPECT_EQ(x, float(0.5 / 5.0));
}

TEST(BaseLightWeights, MaskMatchesFrameLoopFormula) {
  std::mt19937 rng(11);
  for (size_t n : {size_t(1), size_t(3), size_t(64), size_t(2500)}) {
    const std::vector<float> power = random_powers(n, uint32_t(n) * 3 + 5);
    for (uint32_t off : {0u, 1u, 2u, 5u, 10u}) {  // none off, all off, then one in `off` off
      std::vector<uint8_t> enabled(n);
      for (size_t i = 0; i < n; ++i) {
        const bool on = off == 0 || (off > 1 && rng() % off != 0);
        enabled[i] = on ? uint8_t(1 + rng() % 3) : uint8_t(0);  // any nonzero flag means on
      }
      SCOPED_TRACE(testing::Message() << n << " lights, off " << off);
      const std::vector<float> w = base_light_weights(power, enabled);
      expect_bits(w, direct_masked(power, enabled));
      for (size_t i = 0; i < n; ++i)
        if (!enabled[i]) {
          EXPECT_EQ(w[i], 0.0f);
        }
    }
  }
}

TEST(BaseLightWeights, MaskIgnoresPowerOfLightsThatAreOff) {
  // A light that is off adds nothing, whatever its power reads (even inf or NaN)
  const std::vector<float> power = {1.0f, std::numeric_limits<float>::infinity(), 3.0f, std::nanf("")};
  const std::vector<uint8_t> enabled = {1, 0, 1, 0};
  const std::vector<float> w = base_light_weights(power, enabled);
  expect_bits(w, direct_masked(power, enabled));
  expect_bits(w, {float(0.5 * 0.25 + 0.25), 0.0f, float(0.5 * 0.75 + 0.25), 0.0f});
}

TEST(BaseLightWeights, SceneLights) {
  // The built-in scenes' own powers, as the samplers read them
  for (const char* name : {"default", "furnace"}) {
    const Scene scene = builtin_scene(name);
    const std::vector<float> power = scene_light_powers(scene);
    ASSERT_EQ(power.size(), scene.lights.size());
    for (size_t i = 0; i < power.size(); ++i) EXPECT_EQ(power[i], light_power(scene, scene.lights[i]));
    expect_bits(base_light_weights(power), direct_all_on(power));
    std::vector<uint8_t> enabled(power.size(), 1);
    if (!enabled.empty()) enabled[0] = 0;
    expect_bits(base_light_weights(power, enabled), direct_masked(power, enabled));
  }
}

}  // namespace
}  // namespace candela
