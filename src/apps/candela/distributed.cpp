#include "apps/candela/distributed.h"

#include <filesystem>
#include <fstream>
#include <set>

#include <fmt/format.h>

#include "core/error.h"
#include "core/sampling.h"
#include "scene/scene.h"
#include <cstring>

namespace candela {

namespace {

MpiSession* g_session = nullptr;
std::vector<std::string> g_args;

uint64_t hash_bytes(uint64_t h, const void* data, size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    uint64_t v;
    std::memcpy(&v, p + i, 8);
    h = hash_combine(h, v);
  }
  uint64_t tail = 0;
  for (size_t k = 0; i + k < n; ++k) tail |= uint64_t(p[i + k]) << (8 * k);
  return hash_combine(hash_combine(h, tail), n);
}

template <typename T>
uint64_t hash_vector(uint64_t h, const std::vector<T>& v) {
  return hash_bytes(h, v.data(), v.size() * sizeof(T));
}

// A file's bytes folded into h, read in 1 MB pieces
uint64_t hash_file(uint64_t h, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> buf(1 << 20);
  while (in) {
    in.read(buf.data(), std::streamsize(buf.size()));
    h = hash_bytes(h, buf.data(), size_t(in.gcount()));
  }
  return h;
}

// This very executable's bytes: "the same build" means the same binary.
std::string build_fingerprint() { return fmt::format("{:016x}", hash_file(0xb11d, "/proc/self/exe")); }

}  // namespace

std::string scene_fingerprint(const Scene& scene) {
  uint64_t h = 0x5ce7e;
  for (const Mesh& m : scene.meshes) {
    h = hash_vector(h, m.positions);
    h = hash_vector(h, m.normals);
    h = hash_vector(h, m.uvs);
    h = hash_vector(h, m.indices);
    h = hash_combine(h, m.material);
  }
  for (const Material& m : scene.materials) {
    const float v[8] = {float(m.type), m.base_color.x, m.base_color.y, m.base_color.z, m.roughness, m.emission.x, m.emission.y, m.emission.z};
    h = hash_bytes(h, v, sizeof(v));
  }
  for (const Light& l : scene.lights) {
    const float p = light_power(scene, l);
    h = hash_bytes(h, &p, sizeof(p));
  }
  for (const CameraDesc& c : scene.cameras) h = hash_bytes(h, c.name.data(), c.name.size());
  return fmt::format("{:016x}:{}:{}", h, scene.meshes.size(), scene.lights.size());
}

void set_mpi_session(MpiSession* session) { g_session = session; }
MpiSession* mpi_session() { return g_session; }
TileFarm* distributed_farm() { return g_session && g_session->size() > 1 ? &g_session->farm() : nullptr; }
bool is_worker() { return g_session && g_session->rank() > 0; }

void set_command_line(int argc, char** argv) { g_args.assign(argv + 1, argv + argc); }
const std::vector<std::string>& command_line() { return g_args; }

void check_ranks_agree(const Scene& scene, const std::vector<std::string>& args) {
  if (!distributed_farm()) return;
  // The command line, and the contents of every file it names (the scene, --edits, --view,
  // --importance-in ...): each rank reads its own copy
  std::string key;
  uint64_t files = 0xf11e5;
  for (const std::string& a : args) {
    key += a + '\x1f';
    const std::string path = a.find('=') != std::string::npos && a.rfind("--", 0) == 0 ? a.substr(a.find('=') + 1) : a;
    std::error_code ec;
    if (!path.empty() && std::filesystem::is_regular_file(path, ec)) files = hash_file(files, path);
  }
  for (const auto& [what, k] : {std::pair<const char*, std::string>{"the candela binary", build_fingerprint()},
                                {"the scene's contents", scene_fingerprint(scene)},
                                {"the command line", key},
                                {"the contents of the files the command line names", fmt::format("{:016x}", files)}}) {
    const std::string m = g_session->mismatch(what, k);
    if (!m.empty()) throw UserError(m);
  }
}

std::string render_checkpoint_key(const Scene& scene, const std::vector<std::string>& args) {
  // Options that take a value and do not change the image (where outputs go, how long, how many threads)
  static const std::set<std::string> skip_value = {"-o", "--output", "--stats", "--time", "--spp", "--threads",
                                                   "--checkpoint", "--checkpoint-every", "--resume",
                                                   "--mpi-timeout", "--exposure"};
  static const std::set<std::string> skip_flag = {"--no-progress"};
  std::string key;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    const std::string name = a.substr(0, a.find('='));
    if (skip_flag.count(name)) continue;
    if (skip_value.count(name)) {
      if (a.find('=') == std::string::npos) ++i;  // the value is the next argument
      continue;
    }
    key += a + '\x1f';
  }
  return key + scene_fingerprint(scene);
}

}  // namespace candela
