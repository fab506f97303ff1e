// load_scene: picks the importer from the file extension; and the small helpers all importers share
// (see import.h).
#include <array>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <system_error>
#include <utility>

#include "core/error.h"
#include "scene/import.h"
#include "scene/loaders.h"

namespace candela {

namespace importers {

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

void require_regular_file(const std::filesystem::path& path) {
  std::error_code ec;
  auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw_user_error("{}: no such file", path.string());
  if (std::filesystem::is_directory(status)) throw_user_error("{}: is a directory, not a scene file", path.string());
  if (!std::filesystem::is_regular_file(status)) throw_user_error("{}: is not a regular file", path.string());
}

std::string read_text_file(const std::filesystem::path& path) {
  require_regular_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_user_error("{}: cannot be opened for reading", path.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw_user_error("{}: read error", path.string());
  return std::move(ss).str();
}

float srgb8_to_linear(uint8_t v) {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) {
      double c = i / 255.0;
      t[size_t(i)] = float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
    return t;
  }();
  return table[v];
}

std::string one_line(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    if (c == '\r') continue;
    if (c == '\n') out += "; ";
    else out += c;
  }
  while (!out.empty() && (out.back() == ' ' || out.back() == ';')) out.pop_back();
  return out;
}

// Warnings of a load in progress wait until it succeeds: when it fails, its one error line is all the
// user sees (a warning printed first would push the cause off that line).
namespace {
thread_local int g_loading = 0;
thread_local std::vector<std::string> g_pending;
}  // namespace

void warn(const std::string& what) {
  if (g_loading > 0) g_pending.push_back(what);
  else std::fprintf(stderr, "candela: warning: %s\n", what.c_str());
}

void transform_mesh(Mesh& mesh, const Transform& xf, const std::string& file) {
  const bool flip = xf.det3() < 0;
  for (Vec3f& p : mesh.positions) p = xf.point(p);
  for (Vec3f& n : mesh.normals) {
    // Transform::normal is the cofactor matrix, det * inverse transpose: undo the sign of det.
    Vec3f t = xf.normal(n);
    if (flip) t = -t;
    float len = length(t);
    if (!(len > 0) || !std::isfinite(len)) {
      // A zero (or broken) normal cannot shade: fall back to geometric normals for the whole mesh.
      warn(fmt::format("{}: mesh '{}': zero-length vertex normal, using geometric normals", file, mesh.name));
      mesh.normals.clear();
      break;
    }
    n = t / len;
  }
  if (flip)
    for (size_t i = 0; i + 2 < mesh.indices.size(); i += 3) std::swap(mesh.indices[i + 1], mesh.indices[i + 2]);
}

}  // namespace importers

namespace {
Scene load_scene_file(const std::string& path);
}  // namespace

Scene load_scene(const std::string& path) {
  struct Loading {
    Loading() { ++importers::g_loading; }
    ~Loading() {
      if (--importers::g_loading == 0) importers::g_pending.clear();
    }
  } loading;
  Scene scene = load_scene_file(path);
  if (importers::g_loading == 1) {
    for (const std::string& w : importers::g_pending) std::fprintf(stderr, "candela: warning: %s\n", w.c_str());
    importers::g_pending.clear();
  }
  return scene;
}

namespace {

Scene load_scene_file(const std::string& path) {
  static constexpr std::string_view kBuiltin = "builtin:";
  if (path.compare(0, kBuiltin.size(), kBuiltin) == 0) return builtin_scene(path.substr(kBuiltin.size()));

  const std::filesystem::path p(path);
  importers::require_regular_file(p);
  const std::string ext = importers::lower_extension(p);
  if (ext == ".obj") return load_obj(p);
  if (ext == ".gltf" || ext == ".glb") return load_gltf(p);
  if (ext == ".json") return load_json_scene(p);
  if (ext.empty()) throw_user_error("{}: no file extension (expected .obj, .gltf, .glb or .json)", path);
  throw_user_error("{}: unknown scene format '{}' (expected .obj, .gltf, .glb or .json)", path, ext);
}

}  // namespace

}  // namespace candela
