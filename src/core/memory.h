// Memory use of this process, for statistics and benchmarks.
#pragma once

#include <cstdint>

namespace candela {

// Peak resident set size of the process so far, in bytes (getrusage's ru_maxrss).
uint64_t peak_memory_bytes();

}  // namespace candela
