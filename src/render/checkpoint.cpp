#include "render/checkpoint.h"

#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <span>
#include <stdexcept>

#include "core/error.h"
#include "core/files.h"
#include "film/film.h"

namespace candela {

namespace {

// Format 3 holds the guide's training sums (2 added them, or the CRC, on two branches) and ends with
// the CRC-32 (zlib) of every byte before it: a damaged file is refused, not resumed into wrong pixels.
constexpr const char* kCheckpointMagic = "candela-checkpoint-3";

uint32_t crc32_of(std::span<const std::byte> bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  // zlib takes at most 4 GB per call
  for (size_t at = 0; at < bytes.size();) {
    const size_t n = std::min<size_t>(bytes.size() - at, 1u << 30);
    crc = crc32(crc, reinterpret_cast<const Bytef*>(bytes.data() + at), uInt(n));
    at += n;
  }
  return uint32_t(crc);
}

}  // namespace

void write_checkpoint(const std::string& path, const std::string& key, int width, int height, const Checkpoint& c) {
  WireWriter w;
  w.put_string(kCheckpointMagic);
  w.put_string(key);
  w.put(int32_t(width));
  w.put(int32_t(height));
  w.put(c.done);
  w.put(c.passes);
  w.put(c.pass_size);
  w.put(c.seconds);
  w.put_bytes(c.film);
  w.put_vector(c.splats);
  w.put_vector(c.counters);
  w.put_vector(c.guide);
  w.put(crc32_of(w.bytes()));
  const Bytes& b = w.bytes();
  write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(b.data()), b.size()));
}

Checkpoint read_checkpoint(const std::string& path, const std::string& key, int width, int height) {
  const std::string data = read_regular_file(path, "the --resume checkpoint");
  const auto bytes = std::as_bytes(std::span<const char>(data.data(), data.size()));
  try {
    std::string magic;
    try {
      magic = WireReader(bytes).get_string();
    } catch (const std::runtime_error&) {
    }
    if (magic == "candela-checkpoint-1")
      throw_user_error("{}: --resume: the checkpoint was written by an older Candela, without a checksum; render again", path);
    if (magic == "candela-checkpoint-2")
      throw_user_error("{}: --resume: the checkpoint was written by an older Candela (format 2); render again", path);
    if (magic != kCheckpointMagic) throw_user_error("{}: --resume: not a Candela checkpoint (format '{}')", path, kCheckpointMagic);
    // The checksum before anything else is believed
    if (bytes.size() < sizeof(uint32_t)) throw std::runtime_error("too short");
    const auto body = bytes.first(bytes.size() - sizeof(uint32_t));
    uint32_t stored = 0;
    std::memcpy(&stored, bytes.data() + body.size(), sizeof stored);
    if (crc32_of(body) != stored) throw_user_error("{}: --resume: the checkpoint is damaged (its checksum does not match)", path);
    WireReader r(body);
    r.get_string();
    if (r.get_string() != key)
      throw_user_error("{}: --resume: the checkpoint is of another render (scene, camera, size, seed or sampling options differ)", path);
    const int32_t w = r.get<int32_t>(), h = r.get<int32_t>();
    if (w != width || h != height) throw_user_error("{}: --resume: the checkpoint is {}x{}, the render {}x{}", path, w, h, width, height);
    Checkpoint c;
    c.done = r.get<uint32_t>();
    c.passes = r.get<uint32_t>();
    c.pass_size = r.get<uint32_t>();
    c.seconds = r.get<double>();
    const auto film = r.get_bytes();
    c.film.assign(film.begin(), film.end());
    c.splats = r.get_vector<uint64_t>();
    c.counters = r.get_vector<uint64_t>();
    c.guide = r.get_vector<GuideCredit::Entry>();
    if (!r.done() || c.film.size() != size_t(width) * size_t(height) * Film::kPixelBytes || c.pass_size == 0 || c.pass_size > 16)
      throw std::runtime_error("malformed");
    return c;
  } catch (const std::runtime_error& e) {
    if (dynamic_cast<const UserError*>(&e)) throw;
    throw_user_error("{}: --resume: the checkpoint is damaged ({})", path, e.what());
  }
}


}  // namespace candela
