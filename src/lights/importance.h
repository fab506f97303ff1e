// The view-importance estimate of Wald, Benthin & Slusallek 2003 (sec. 4, step 1) as plain data, and
// the light-selection weights built from it (step 2).
//
// A crude eye path tracer (integrators/estimate) credits each light with its unbiased contribution to
// the whole image, path throughput included. What it records per light are sums, so estimates of
// different tiles, frames or processes merge by adding (merge() adds in the order it is called, so
// merging per-tile estimates in tile order reproduces a whole-image estimate bit for bit).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/enum_names.h"

namespace candela {

struct LightImportance {
  uint64_t paths = 0;                 // estimation paths traced (the N of every mean below)
  std::vector<double> sum;            // per light: sum of credited contributions (luminance, W/m^2/sr x pixel)
  std::vector<double> sum_sq;         // per light: sum of squared credits (for the estimate's variance)
  std::vector<uint64_t> samples;      // per light: next-event selections (shadow rays aimed at it)
  std::vector<double> nee_visible;    // per light: next-event credit after the visibility test
  std::vector<double> nee_unoccluded; // per light: the same credit had nothing blocked the shadow ray

  LightImportance() = default;
  explicit LightImportance(size_t light_count)
      : sum(light_count, 0), sum_sq(light_count, 0), samples(light_count, 0), nee_visible(light_count, 0),
        nee_unoccluded(light_count, 0) {}
  size_t light_count() const { return sum.size(); }

  // A next-event sample of `light`: its contribution estimate (already divided by the selection and
  // sampling densities) with the visibility test applied, and without it.
  void add_nee(uint32_t light, double visible, double unoccluded) {
    sum[light] += visible;
    sum_sq[light] += visible * visible;
    ++samples[light];
    nee_visible[light] += visible;
    nee_unoccluded[light] += unoccluded;
  }
  // An emitter hit by a BSDF-sampled ray: its MIS-weighted contribution.
  void add_hit(uint32_t light, double contribution) {
    sum[light] += contribution;
    sum_sq[light] += contribution * contribution;
  }
  // Adds `other` (same light count) into this estimate.
  void merge(const LightImportance& other);

  double total() const;
  // Share of light l in the estimated image total (0 when nothing was credited).
  double share(uint32_t light) const;
  // Fraction of light l's unoccluded next-event contribution that got past the visibility test, or -1
  // when it was never sampled with a non-zero unoccluded contribution.
  double visibility(uint32_t light) const;

  // JSON file (--importance-out / --importance-in): the sums above plus per-light shares for reading.
  // Written atomically; load throws UserError naming the file for a malformed file or a light count
  // that does not match `expected_lights`.
  void save(const std::string& path) const;
  static LightImportance load(const std::string& path, size_t expected_lights);
};

enum class ImportanceMode {
  Unbiased,   // mixture with a base distribution: every light keeps a floor probability
  Threshold,  // the paper's choice: lights whose share falls below a threshold get zero
};

// What the importance-bvh tree weighs each light by (docs/IMPORTANCE.md): its power times its estimated
// visibility from this view (the BVH then adds distance and orientation), or its estimated share of the
// image (which already holds an average distance, so the BVH counts distance twice).
enum class ImportanceBVHWeights { Visibility, Share };

// --importance-mode's and --importance-bvh-weights' names.
template <>
struct EnumNames<ImportanceMode> {
  static constexpr std::array<EnumName<ImportanceMode>, 2> table{
      {{ImportanceMode::Unbiased, "unbiased"}, {ImportanceMode::Threshold, "threshold"}}};
};
template <>
struct EnumNames<ImportanceBVHWeights> {
  static constexpr std::array<EnumName<ImportanceBVHWeights>, 2> table{
      {{ImportanceBVHWeights::Visibility, "visibility"}, {ImportanceBVHWeights::Share, "share"}}};
};

struct ImportanceOptions {
  ImportanceMode mode = ImportanceMode::Unbiased;
  float floor = 0.3f;        // Unbiased: weight of the base distribution in the mixture (docs/BENCHMARKS.md)
  float threshold = 1e-3f;   // Threshold: minimum estimated share of the image for a light to stay on
  double paths_per_pixel = 1.0;  // estimation rate (fewer than one: a fixed, hashed subset of pixels)
  ImportanceBVHWeights bvh_weights = ImportanceBVHWeights::Visibility;
};

// Light-selection weights built from an estimate (step 2), with what was kept.
struct ImportanceWeights {
  std::vector<float> weights;  // per light, not normalised; 0 means never selected
  size_t active = 0;           // lights with a non-zero weight
  double cut_share = 0;        // Threshold: estimated share of the image carried by the lights set to zero
};

// "importance": weights proportional to each light's estimated share, mixed with (Unbiased) or cut by
// (Threshold) the options. `base` is the base distribution used for the floor and as the fallback when
// the estimate credited nothing at all (create_light_sampler passes half power, half uniform).
ImportanceWeights importance_weights(const LightImportance& est, std::span<const float> base,
                                     const ImportanceOptions& options);

// "importance-bvh": per-light power scaled by the estimated visibility from this view, for the light
// BVH, which adds distance and orientation from each shading point (see docs/IMPORTANCE.md for why).
ImportanceWeights visibility_weights(const LightImportance& est, std::span<const float> power,
                                     const ImportanceOptions& options);

}  // namespace candela
