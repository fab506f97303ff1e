// Floating-point mode of rendering threads: flush-to-zero and denormals-are-zero (Embree's tutorials
// set both on every rendering thread), so results do not depend on what a thread did before.
#pragma once

#include <pmmintrin.h>
#include <xmmintrin.h>

namespace candela {

inline void enable_flush_to_zero() {
  _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

}  // namespace candela
