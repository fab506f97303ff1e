// Order statistics for measurements (frame times, rates).
#pragma once

#include <algorithm>
#include <vector>

namespace candela {

// The q-quantile (q in [0, 1]) of v by linear interpolation between order statistics; 0 for no values.
inline double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * double(v.size() - 1);
  const size_t i = size_t(pos);
  const double f = pos - double(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

}  // namespace candela
