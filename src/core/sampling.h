// Random numbers and warps.
//
// Every random number in Candela is a pure function of (seed, pixel, sample index, dimension): the
// image does not depend on thread count, tile size or tile order, and one sample can be replayed alone.
// The sequence is a padded, Owen-scrambled 2D Sobol sequence with shuffled sample indices
// (Burley 2020, "Practical Hash-based Owen Scrambling"): each dimension pair gets its own shuffle and
// scramble, so every pair of dimensions is a (0, m, 2)-net for power-of-two sample counts.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "core/math.h"

namespace candela {

// 64-bit mixing (SplitMix64 finaliser): a fixed bijection with good avalanche.
constexpr uint64_t mix64(uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ull;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebull;
  x ^= x >> 31;
  return x;
}
constexpr uint64_t hash_combine(uint64_t h, uint64_t v) { return mix64(h ^ (v + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2))); }
template <typename... Ts>
constexpr uint64_t hash_values(uint64_t first, Ts... rest) {
  uint64_t h = mix64(first);
  ((h = hash_combine(h, static_cast<uint64_t>(rest))), ...);
  return h;
}

constexpr uint32_t reverse_bits32(uint32_t v) {
  v = ((v >> 1) & 0x55555555u) | ((v & 0x55555555u) << 1);
  v = ((v >> 2) & 0x33333333u) | ((v & 0x33333333u) << 2);
  v = ((v >> 4) & 0x0F0F0F0Fu) | ((v & 0x0F0F0F0Fu) << 4);
  v = ((v >> 8) & 0x00FF00FFu) | ((v & 0x00FF00FFu) << 8);
  return (v >> 16) | (v << 16);
}

// Laine & Karras 2011 hash-based permutation, as improved by Burley 2020: each output bit depends only on
// the input bits at or below it.
constexpr uint32_t laine_karras_permutation(uint32_t x, uint32_t seed) {
  x += seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return x;
}

// Nested uniform (Owen) scramble of a 32-bit fixed-point value: each bit is flipped by a hash of the
// bits above it (Burley 2020).
constexpr uint32_t owen_scramble(uint32_t x, uint32_t seed) {
  return reverse_bits32(laine_karras_permutation(reverse_bits32(x), seed));
}

// First two dimensions of the Sobol sequence as 32-bit fixed point. Dimension 0 is the van der Corput
// sequence (bit reversal); dimension 1 is XOR-linear in the index bits and is evaluated byte by byte
// from a table of its generator matrix.
constexpr uint32_t sobol_dim0(uint32_t i) { return reverse_bits32(i); }
constexpr uint32_t sobol_dim1_reference(uint32_t i) {
  uint32_t r = 0;
  for (uint32_t v = 1u << 31; i; i >>= 1, v ^= v >> 1)
    if (i & 1) r ^= v;
  return r;
}
struct SobolDim1Table {
  uint32_t t[4][256] = {};
  constexpr SobolDim1Table() {
    for (int b = 0; b < 4; ++b)
      for (uint32_t v = 0; v < 256; ++v) t[b][v] = sobol_dim1_reference(v << (8 * b));
  }
};
inline constexpr SobolDim1Table kSobolDim1{};
constexpr uint32_t sobol_dim1(uint32_t i) {
  return kSobolDim1.t[0][i & 0xff] ^ kSobolDim1.t[1][(i >> 8) & 0xff] ^ kSobolDim1.t[2][(i >> 16) & 0xff] ^
         kSobolDim1.t[3][i >> 24];
}
inline float fixed_to_float(uint32_t x) { return std::min(float(x) * 0x1p-32f, kOneMinusEpsilon); }

// Low-discrepancy sample stream for one (seed, pixel, sample index). Dimensions are consumed in order:
// each get1d() or get2d() call uses the next dimension slot. Cheap to construct; holds no tables.
class Sampler {
 public:
  Sampler(uint64_t seed, uint32_t px, uint32_t py, uint32_t sample_index, uint32_t first_dimension = 0)
      : pixel_hash_(hash_values(seed, px, py)), index_(sample_index), dimension_(first_dimension) {}

  // The first coordinate of the dimension slot get2d() would use (same value, half the work).
  float get1d() {
    uint64_t h = hash_combine(pixel_hash_, dimension_++);
    uint32_t i = shuffled_index(uint32_t(h));
    return fixed_to_float(reverse_bits32(laine_karras_permutation(i, uint32_t(h >> 32))));
  }
  Vec2f get2d() {
    uint64_t h = hash_combine(pixel_hash_, dimension_++);
    uint32_t i = shuffled_index(uint32_t(h));
    // owen_scramble(sobol_dim0(i)) without the two bit reversals that cancel.
    return {fixed_to_float(reverse_bits32(laine_karras_permutation(i, uint32_t(h >> 32)))),
            fixed_to_float(owen_scramble(sobol_dim1(i), uint32_t(mix64(h))))};
  }
  uint32_t dimension() const { return dimension_; }
  void set_dimension(uint32_t d) { dimension_ = d; }

 private:
  // Owen-scrambling the index shuffles the sequence while keeping each aligned power-of-two block of
  // indices a block (Burley 2020, sec. 4). Keeping the low 24 bits keeps that for up to 2^24 samples per
  // pixel.
  uint32_t shuffled_index(uint32_t seed) const { return owen_scramble(index_, seed) & 0xffffffu; }

  uint64_t pixel_hash_;
  uint32_t index_;
  uint32_t dimension_;
};

// ---- Warps. Each sample_* has a *_pdf twin with the same measure. ----

// Cosine-weighted hemisphere around +z (Malley's method on the concentric disk). pdf: solid angle.
Vec3f sample_cosine_hemisphere(Vec2f u);
inline float cosine_hemisphere_pdf(float cos_theta) { return std::max(cos_theta, 0.0f) * kInvPi; }

Vec2f sample_concentric_disk(Vec2f u);

// Uniform direction in the cone of directions within angle acos(cos_max) of +z. pdf: uniform_cone_pdf.
Vec3f sample_uniform_cone(Vec2f u, float cos_max);
inline float uniform_cone_pdf(float cos_max) { return 1.0f / (2 * kPi * (1 - cos_max)); }

// Uniform on the unit sphere. pdf: 1 / (4 pi) per steradian.
Vec3f sample_uniform_sphere(Vec2f u);

// Uniform point on a triangle, as barycentrics (b0, b1); b2 = 1 - b0 - b1. pdf: 1 / area.
Vec2f sample_uniform_triangle(Vec2f u);

// Power heuristic with exponent 2 (Veach 1997), for one sample from each of two strategies.
inline float power_heuristic(float pdf_a, float pdf_b) {
  float a = pdf_a * pdf_a, b = pdf_b * pdf_b;
  if (std::isinf(a)) return 1.0f;
  return (a + b) > 0 ? a / (a + b) : 0.0f;
}

// Walker/Vose alias table over n weights: O(1) sampling with the exact discrete pmf.
class AliasTable {
 public:
  AliasTable() = default;
  // Weights must be finite and non-negative with a positive sum; otherwise the table is empty.
  explicit AliasTable(std::span<const float> weights);

  struct Sample {
    uint32_t index;
    float pmf;
  };
  // u in [0, 1). Empty when the table is empty. `u_remapped`, when given, receives a value uniform in
  // [0, 1) given the index returned (what u had left after choosing it), as pbrt-v4's AliasTable does.
  std::optional<Sample> sample(float u, float* u_remapped = nullptr) const;
  float pmf(uint32_t index) const { return index < bins_.size() ? bins_[index].p : 0.0f; }
  size_t size() const { return bins_.size(); }

 private:
  struct Bin {
    float q = 0;     // probability of keeping this bin's own index
    float p = 0;     // pmf of this index
    uint32_t alias = 0;
  };
  std::vector<Bin> bins_;
};

// Piecewise-constant 1D distribution with a CDF (for choosing a triangle by area inside one light).
struct Distribution1D {
  std::vector<float> cdf;  // cdf[0] = 0, cdf[n] = 1
  float total = 0;
  Distribution1D() = default;
  explicit Distribution1D(std::span<const float> weights);
  // Returns the index and remaps u to [0, 1) within the chosen cell.
  uint32_t sample(float u, float* u_remapped = nullptr) const;
  float pmf(uint32_t i) const { return cdf[i + 1] - cdf[i]; }
  size_t size() const { return cdf.empty() ? 0 : cdf.size() - 1; }
};

}  // namespace candela
