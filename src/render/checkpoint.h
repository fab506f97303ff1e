// Checkpoints (--checkpoint, --resume): the film, BDPT's splats, the counters, the passes and the
// guide's training sums after a whole pass, in one file written atomically, ending with the CRC-32
// (zlib) of every byte before it, so that a damaged file is refused rather than resumed into wrong
// pixels. `key` names what the image depends on (scene and options); a file of another render is
// refused with one line naming the file.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "integrators/guide/guide.h"
#include "render/wire.h"

namespace candela {

struct Checkpoint {
  uint32_t done = 0, passes = 0, pass_size = 1;  // samples per pixel done, passes, the next pass's size
  double seconds = 0;                            // render time so far
  Bytes film;                                    // Film::tile_bytes of the whole image
  std::vector<uint64_t> splats;                  // SplatFilm::raw (empty without splats)
  std::vector<uint64_t> counters;                // flatten(RayCounters)
  std::vector<GuideCredit::Entry> guide;         // the guide's training sums so far (empty without guiding)
};

void write_checkpoint(const std::string& path, const std::string& key, int width, int height, const Checkpoint& c);
// Throws UserError naming `path` when the file is missing, damaged, older, or of another render or size.
Checkpoint read_checkpoint(const std::string& path, const std::string& key, int width, int height);

}  // namespace candela
