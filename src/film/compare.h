// Image error metrics for render tests and for the `compare` tooling.
#pragma once

#include "film/image.h"

namespace candela {

// Error of a test image a against a reference b. With N = 3 * width * height values a_i, b_i (every
// channel of every pixel, all weighted equally), computed in double precision:
//   rmse          = sqrt( sum_i (a_i - b_i)^2 / N )
//   relmse        = sum_i (a_i - b_i)^2 / (b_i^2 + 1e-2) / N     (b = the reference, the second argument)
//   mean_a/mean_b = sum_i a_i / N,  sum_i b_i / N
//   max_abs_error = max_i |a_i - b_i|
//   mean_abs_error = sum_i |a_i - b_i| / N
//   worst_pixel_share = the largest pixel's share of the squared error (a pixel's squared error is the sum
//     over its three channels), and worst_10_share the ten largest pixels' together (0 when there is no
//     error): fireflies hold much of the error in few pixels, Monte Carlo noise spreads it thinly.
// Non-finite values are not filtered: a NaN or Inf in either image makes the metrics NaN or Inf.
// Images with no pixels give all-zero metrics.
struct ImageComparison {
  double rmse = 0, relmse = 0, mean_a = 0, mean_b = 0, max_abs_error = 0, mean_abs_error = 0;
  double worst_pixel_share = 0, worst_10_share = 0;
  int worst_x = 0, worst_y = 0;  // the worst pixel
  int width = 0, height = 0;
};

// Throws UserError "image sizes differ: WxH vs WxH" (a's size first) unless a and b have the same size.
ImageComparison compare_images(const Image& a, const Image& b);

// A false-colour picture of the per-pixel absolute error e = (|a.r-b.r| + |a.g-b.g| + |a.b-b.b|) / 3,
// same size as the inputs, for writing as PNG. e / max_error, clamped to [0, 1], is mapped through the
// viridis colour map (dark purple = 0, yellow = max_error and above; lightness rises monotonically);
// non-finite errors are shown as the top colour. max_error <= 0 selects it automatically: the 99th
// percentile of the finite errors (the sorted value at index floor(0.99 * (n - 1))), or their maximum
// when that is 0, or 1 when every error is 0. The colours are stored linear, so write_image(.png) with
// exposure 0 reproduces the viridis sRGB values. Throws UserError as compare_images for a size mismatch.
Image error_false_colour(const Image& a, const Image& b, float max_error = 0);

// The viridis colour map (matplotlib), as sRGB-encoded values in [0, 1], for t in [0, 1] (clamped);
// a degree-6 polynomial fit, within 0.015 of the 256-entry table.
Vec3f viridis(float t);

}  // namespace candela
