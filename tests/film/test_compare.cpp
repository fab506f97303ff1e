// Image metrics against straightforward recomputation, and the false-colour error map.
#include "film/compare.h"

#include "core/error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace candela {
namespace {

// All channel values of an image, flattened, as doubles.
std::vector<double> values(const Image& img) {
  std::vector<double> v;
  for (const Vec3f& p : img.pixels) v.insert(v.end(), {double(p.x), double(p.y), double(p.z)});
  return v;
}

Image make(int w, int h, std::vector<Vec3f> px) {
  Image img(w, h);
  img.pixels = std::move(px);
  return img;
}

TEST(Compare, HandComputedOnePixel) {
  // a = (1, 1, 1), b = (0, 0, 0): every difference is 1, every b^2 + 1e-2 is 1e-2.
  ImageComparison r = compare_images(Image(1, 1, Vec3f(1)), Image(1, 1, Vec3f(0)));
  EXPECT_DOUBLE_EQ(r.rmse, 1.0);
  EXPECT_DOUBLE_EQ(r.relmse, 100.0);
  EXPECT_DOUBLE_EQ(r.mean_a, 1.0);
  EXPECT_DOUBLE_EQ(r.mean_b, 0.0);
  EXPECT_DOUBLE_EQ(r.max_abs_error, 1.0);
  EXPECT_EQ(r.width, 1);
  EXPECT_EQ(r.height, 1);
}

TEST(Compare, MatchesDirectFormulas) {
  Image a = make(3, 2, {{1, 2, 3}, {0, 0, 0.5f}, {0.25f, -1, 4}, {9, 8, 7}, {0, 0, 0}, {0.1f, 0.2f, 0.3f}});
  Image b = make(3, 2, {{1, 1, 1}, {0.1f, 0, 0}, {0.5f, 0.5f, 0.5f},  //
                        {9, 8, 6}, {2, 0, 0}, {0.3f, 0.2f, 0.1f}});
  ImageComparison r = compare_images(a, b);

  // The definitions of compare.h, one value at a time
  std::vector<double> va = values(a), vb = values(b);
  const double n = double(va.size());
  double se = 0, rel = 0, sa = 0, sb = 0, mx = 0;
  for (std::size_t i = 0; i < va.size(); ++i) {
    se += (va[i] - vb[i]) * (va[i] - vb[i]);
    rel += (va[i] - vb[i]) * (va[i] - vb[i]) / (vb[i] * vb[i] + 0.01);
    sa += va[i];
    sb += vb[i];
    mx = std::max(mx, std::abs(va[i] - vb[i]));
  }
  EXPECT_NEAR(r.rmse, std::sqrt(se / n), 1e-12);
  EXPECT_NEAR(r.relmse, rel / n, 1e-12);
  EXPECT_NEAR(r.mean_a, sa / n, 1e-12);
  EXPECT_NEAR(r.mean_b, sb / n, 1e-12);
  EXPECT_DOUBLE_EQ(r.max_abs_error, 3.5);  // |4 - 0.5|
  EXPECT_DOUBLE_EQ(r.max_abs_error, mx);
  EXPECT_EQ(r.width, 3);
  EXPECT_EQ(r.height, 2);

  // relMSE divides by the second argument: swapping changes it, RMSE stays.
  ImageComparison s = compare_images(b, a);
  EXPECT_DOUBLE_EQ(s.rmse, r.rmse);
  EXPECT_NE(s.relmse, r.relmse);
}

TEST(Compare, IdenticalImagesHaveZeroError) {
  Image a = make(2, 1, {{1, 2, 3}, {4, 5, 6}});
  ImageComparison r = compare_images(a, a);
  EXPECT_EQ(r.rmse, 0);
  EXPECT_EQ(r.relmse, 0);
  EXPECT_EQ(r.max_abs_error, 0);
  EXPECT_DOUBLE_EQ(r.mean_a, 3.5);
}

TEST(Compare, NanPropagates) {
  Image a(2, 2, Vec3f(1)), b(2, 2, Vec3f(1));
  a.at(1, 1).y = std::nanf("");
  ImageComparison r = compare_images(a, b);
  EXPECT_TRUE(std::isnan(r.rmse));
  EXPECT_TRUE(std::isnan(r.max_abs_error));
}

TEST(Compare, SizeMismatch) {
  try {
    compare_images(Image(2, 1), Image(1, 2));
    FAIL() << "no exception";
  } catch (const UserError& e) {
    EXPECT_STREQ(e.what(), "image sizes differ: 2x1 vs 1x2");
  }
  EXPECT_THROW(error_false_colour(Image(2, 1), Image(2, 2)), UserError);
}

// ---------------------------------------------------------------------------------------------------
// False colour

Vec3f linear(Vec3f srgb) { return {srgb_to_linear(srgb.x), srgb_to_linear(srgb.y), srgb_to_linear(srgb.z)}; }

// Colours computed from errors that went through float averaging may differ in the last bits.
void expect_colour(const Vec3f& got, const Vec3f& want) {
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], 1e-5f) << "channel " << c;
}

TEST(Compare, ViridisMatchesTable) {
  // matplotlib's _viridis_data entries 0, 128 and 255
  const struct {
    float t;
    Vec3f rgb;
  } table[] = {{0.0f, {0.267004f, 0.004874f, 0.329415f}},
               {128.0f / 255, {0.127568f, 0.566949f, 0.550556f}},
               {1.0f, {0.993248f, 0.906157f, 0.143936f}}};
  for (const auto& e : table)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(viridis(e.t)[c], e.rgb[c], 0.015f) << "t = " << e.t;
  EXPECT_EQ(viridis(-1), viridis(0));
  EXPECT_EQ(viridis(2), viridis(1));
}

TEST(Compare, FalseColourIsMonotoneInError) {
  // Errors 0, 0.1, ..., 1.0 along a row, and 5 (beyond max_error) at the end.
  const int n = 12;
  Image a(n, 1), b(n, 1);
  for (int i = 0; i < n; ++i) a.at(i, 0) = Vec3f(i < n - 1 ? 0.1f * float(i) : 5.0f);
  Image fc = error_false_colour(a, b, 1.0f);
  ASSERT_EQ(fc.width, n);
  ASSERT_EQ(fc.height, 1);
  for (int i = 1; i < n - 1; ++i) {
    EXPECT_GT(luminance(fc.at(i, 0)), luminance(fc.at(i - 1, 0))) << i;
    EXPECT_NE(fc.at(i, 0), fc.at(i - 1, 0));
  }
  expect_colour(fc.at(0, 0), linear(viridis(0)));
  expect_colour(fc.at(n - 2, 0), linear(viridis(1)));
  expect_colour(fc.at(n - 1, 0), linear(viridis(1)));  // clamped
  EXPECT_GT(length(fc.at(0, 0) - fc.at(n - 2, 0)), 0.5f);  // the ends are far apart
}

TEST(Compare, FalseColourUsesMeanChannelError) {
  Image a(2, 1), b(2, 1);
  a.at(0, 0) = {3, 0, 0};   // mean |error| 1
  a.at(1, 0) = {1, 1, 1};   // mean |error| 1
  Image fc = error_false_colour(a, b, 2.0f);
  EXPECT_EQ(fc.at(0, 0), fc.at(1, 0));
  expect_colour(fc.at(0, 0), linear(viridis(0.5f)));
}

TEST(Compare, FalseColourAutoScaleIs99thPercentile) {
  // 100 pixels with errors 0..99 except one outlier of 1e6: the sorted value at floor(0.99 * 99) = 98 is
  // the scale, so the outlier does not wash the map out.
  Image a(10, 10), b(10, 10);
  for (int i = 0; i < 99; ++i) a.pixels[std::size_t(i)] = Vec3f(float(i));
  a.pixels[99] = Vec3f(1e6f);
  Image fc = error_false_colour(a, b);
  expect_colour(fc.pixels[98], linear(viridis(1)));
  expect_colour(fc.pixels[49], linear(viridis(49.0f / 98.0f)));
  expect_colour(fc.pixels[0], linear(viridis(0)));

  // Identical images: everything is the bottom colour.
  Image same = error_false_colour(a, a);
  for (const Vec3f& p : same.pixels) EXPECT_EQ(p, linear(viridis(0)));

  // Non-finite errors show as the top colour and do not disturb the scale.
  a.pixels[5].x = std::nanf("");
  Image with_nan = error_false_colour(a, b);
  expect_colour(with_nan.pixels[5], linear(viridis(1)));
  expect_colour(with_nan.pixels[98], linear(viridis(1)));
}

}  // namespace
}  // namespace candela
