// export_pbrt: a Scene as a pbrt-v4 scene (see pbrt.h and docs/EXPORT.md).
#include "export/pbrt.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <unordered_map>

#include "core/error.h"
#include "core/files.h"
#include "film/image.h"

namespace candela {

namespace {

namespace fs = std::filesystem;

// Enough digits that every float reads back as itself.
std::string num(float v) { return fmt::format("{:.9g}", v); }
std::string rgb(const Vec3f& c) { return fmt::format("[ {} {} {} ]", num(c.x), num(c.y), num(c.z)); }

// A name that is safe inside a pbrt comment (one line).
std::string comment_text(const std::string& s) {
  std::string out = s.substr(0, 200);
  std::replace_if(out.begin(), out.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
  return out;
}

// ---- Binary PLY (little-endian), as pbrt-v4's plymesh reads it: vertex x y z [nx ny nz] [u v],
// faces as a uchar count and int indices ("vertex_indices") ----
class PlyWriter {
 public:
  std::string bytes(const std::vector<Vec3f>& p, const std::vector<Vec3f>& n, const std::vector<Vec2f>& uv,
                    const std::vector<uint32_t>& indices) {
    std::string header = fmt::format("ply\nformat binary_little_endian 1.0\ncomment written by candela export pbrt\n"
                                     "element vertex {}\nproperty float x\nproperty float y\nproperty float z\n",
                                     p.size());
    if (!n.empty()) header += "property float nx\nproperty float ny\nproperty float nz\n";
    if (!uv.empty()) header += "property float u\nproperty float v\n";
    header += fmt::format("element face {}\nproperty list uchar int vertex_indices\nend_header\n", indices.size() / 3);
    out_ = std::move(header);
    out_.reserve(out_.size() + p.size() * 32 + indices.size() / 3 * 13);
    for (size_t i = 0; i < p.size(); ++i) {
      put(p[i].x), put(p[i].y), put(p[i].z);
      if (!n.empty()) put(n[i].x), put(n[i].y), put(n[i].z);
      if (!uv.empty()) put(uv[i].x), put(uv[i].y);
    }
    for (size_t t = 0; t + 2 < indices.size(); t += 3) {
      out_.push_back(char(3));
      for (int k = 0; k < 3; ++k) put_u32(indices[t + size_t(k)]);
    }
    return std::move(out_);
  }

 private:
  void put_u32(uint32_t u) {
    for (int b = 0; b < 4; ++b) out_.push_back(char((u >> (8 * b)) & 0xffu));
  }
  void put(float v) { put_u32(std::bit_cast<uint32_t>(v)); }
  std::string out_;
};

class PbrtWriter {
 public:
  PbrtWriter(const Scene& scene, const PbrtExportSettings& settings, const fs::path& file)
      : scene_(scene), s_(settings), file_(file) {
    stem_ = file.stem().string();
    folder_ = file.parent_path() / stem_;
  }

  PbrtExportSummary run() {
    check_settings();
    std::error_code ec;
    fs::create_directories(folder_, ec);
    if (ec) throw_user_error("{}: cannot create the folder for its meshes: {}", folder_.string(), ec.message());

    std::string text;
    text += fmt::format("# pbrt-v4 scene written by `candela export pbrt` from {}\n", comment_text(scene_.source));
    text += fmt::format("# {} triangles in {} meshes, {} lights; conventions of ../shared/scenes/README.md (docs/EXPORT.md)\n\n",
                        scene_.triangle_count(), scene_.meshes.size(), scene_.lights.size());
    text += camera_and_settings();
    text += "WorldBegin\n\n";
    text += materials();
    text += lights();
    text += shapes();
    summary_.files.push_back(file_);
    write_file_atomic(file_, text);
    return summary_;
  }

 private:
  const Scene& scene_;
  const PbrtExportSettings& s_;
  fs::path file_, folder_;
  std::string stem_;
  PbrtExportSummary summary_;
  size_t clamped_ = 0;

  void check_settings() const {
    if (s_.width < 1 || s_.height < 1) throw_user_error("{}: image size {}x{} is empty", file_.string(), s_.width, s_.height);
    if (s_.spp < 1) throw_user_error("{}: spp {} must be at least 1", file_.string(), s_.spp);
    if (s_.max_depth < 0) throw_user_error("{}: maxdepth {} must not be negative", file_.string(), s_.max_depth);
    if (s_.integrator != "path" && s_.integrator != "bdpt")
      throw_user_error("{}: integrator '{}' is not one pbrt-v4 and Candela share (path, bdpt)", file_.string(), s_.integrator);
    if (s_.light_sampler != "bvh" && s_.light_sampler != "power" && s_.light_sampler != "uniform")
      throw_user_error("{}: light sampler '{}' is not one of pbrt-v4's (bvh, power, uniform)", file_.string(), s_.light_sampler);
  }

  // Relative to the .pbrt, which pbrt-v4 resolves against the .pbrt's folder.
  std::string relative(const std::string& name) const { return stem_ + "/" + name; }

  void write(const std::string& name, std::string_view bytes) {
    const fs::path p = folder_ / name;
    write_file_atomic(p, bytes);
    summary_.files.push_back(p);
  }

  Vec3f clamp_reflectance(const Vec3f& c, float hi) {
    const Vec3f r(clamp(c.x, 0.0f, hi), clamp(c.y, 0.0f, hi), clamp(c.z, 0.0f, hi));
    if (!(r == c)) ++clamped_;
    return r;
  }

  // ---- Camera, film, sampler, integrator ----
  std::string camera_and_settings() {
    const CameraDesc& c = s_.camera;
    const Vec3f forward = normalize(c.target - c.eye);
    const Vec3f at = c.eye + forward;
    // pbrt's `fov` spans the shorter image axis; Candela's is vertical
    const double half = 0.5 * double(c.vfov_degrees) * 3.14159265358979323846 / 180.0;
    const double fov = s_.width >= s_.height ? double(c.vfov_degrees)
                                             : 2.0 * std::atan(std::tan(half) * s_.width / s_.height) * 180.0 / 3.14159265358979323846;
    summary_.fov_degrees = float(fov);
    std::string t;
    t += fmt::format("# camera '{}', vertical field of view {} degrees\n", comment_text(c.name), num(c.vfov_degrees));
    t += "# pbrt's camera space is left-handed: the x flip keeps the image from being mirrored\n";
    t += "Scale -1 1 1\n";
    t += fmt::format("LookAt {} {} {}  {} {} {}  {} {} {}\n", num(c.eye.x), num(c.eye.y), num(c.eye.z), num(at.x), num(at.y),
                     num(at.z), num(c.up.x), num(c.up.y), num(c.up.z));
    t += fmt::format("Camera \"perspective\" \"float fov\" [ {} ]\n", num(float(fov)));
    t += fmt::format("Film \"rgb\" \"integer xresolution\" [ {} ] \"integer yresolution\" [ {} ] \"string filename\" [ \"{}\" ]\n",
                     s_.width, s_.height, s_.image);
    t += "PixelFilter \"box\" \"float xradius\" [ 0.5 ] \"float yradius\" [ 0.5 ]\n";
    t += fmt::format("Sampler \"zsobol\" \"integer pixelsamples\" [ {} ]\n", s_.spp);
    if (s_.integrator == "path")
      t += fmt::format("Integrator \"path\" \"integer maxdepth\" [ {} ] \"string lightsampler\" [ \"{}\" ] \"bool regularize\" [ false ]\n",
                       s_.max_depth, s_.light_sampler);
    else
      t += fmt::format("Integrator \"bdpt\" \"integer maxdepth\" [ {} ] \"string lightsampler\" [ \"{}\" ] \"bool regularize\" [ false ]\n",
                       s_.max_depth, s_.light_sampler);
    return t + "\n";
  }

  // ---- Materials (and the base-colour textures they use) ----
  std::string materials() {
    std::string t;
    for (size_t i = 0; i < scene_.materials.size(); ++i) {
      const Material& m = scene_.materials[i];
      const bool metal = m.type != MaterialType::Diffuse;
      const float hi = metal ? 0.9999f : 1.0f;  // a conductor's fitted k is infinite at reflectance 1
      std::string reflectance;
      if (m.base_color_texture >= 0) {
        // The material's factor multiplied into the texels: pbrt-v4's "scale" texture takes a float only
        const Texture& tex = scene_.textures[size_t(m.base_color_texture)];
        Image img(tex.width, tex.height);
        size_t clamped_before = clamped_;
        for (size_t k = 0; k < img.pixels.size(); ++k) {
          Vec3f c = tex.texels[k] * m.base_color;
          const Vec3f r(clamp(c.x, 0.0f, hi), clamp(c.y, 0.0f, hi), clamp(c.z, 0.0f, hi));
          if (!(r == c) && clamped_ == clamped_before) ++clamped_;
          img.pixels[k] = r;
        }
        const std::string name = fmt::format("texture_{:03}.pfm", i);
        const fs::path p = folder_ / name;
        write_image(p, img);
        summary_.files.push_back(p);
        ++summary_.textures;
        t += fmt::format("Texture \"t{}\" \"spectrum\" \"imagemap\" \"string filename\" [ \"{}\" ]\n", i, relative(name));
        reflectance = fmt::format("\"texture reflectance\" [ \"t{}\" ]", i);
      } else {
        reflectance = fmt::format("\"rgb reflectance\" {}", rgb(clamp_reflectance(m.base_color, hi)));
      }
      t += fmt::format("# material {}: '{}'\n", i, comment_text(m.name));
      switch (m.type) {
        case MaterialType::Diffuse:
          t += fmt::format("MakeNamedMaterial \"m{}\" \"string type\" [ \"diffuse\" ] {}\n", i, reflectance);
          break;
        case MaterialType::Glossy:
        case MaterialType::Mirror: {
          // GGX alpha as Candela's BSDF has it (perceptual roughness squared, at least 1e-4); pbrt-v4
          // treats alpha below 1e-3 as smooth
          const float alpha = m.type == MaterialType::Mirror ? 0.0f : std::max(sqr(m.roughness), 1e-4f);
          t += fmt::format("MakeNamedMaterial \"m{}\" \"string type\" [ \"conductor\" ] {} \"float roughness\" [ {} ] "
                           "\"bool remaproughness\" [ false ]\n",
                           i, reflectance, num(alpha));
          break;
        }
      }
    }
    if (clamped_)
      summary_.notes.push_back(fmt::format("{} materials have reflectances outside [0, 1] (clamped: pbrt-v4's RGB albedos "
                                           "must lie in [0, 1], a conductor's below 1)", clamped_));
    return t + "\n";
  }

  // ---- Point, spot, distant and constant environment lights (area lights come with their shapes) ----
  std::string lights() {
    std::string t;
    constexpr double kDegrees = 180.0 / 3.14159265358979323846;
    for (size_t i = 0; i < scene_.lights.size(); ++i) {
      const Light& l = scene_.lights[i];
      if (const auto* p = std::get_if<PointLight>(&l)) {
        t += fmt::format("# light {}\nAttributeBegin\n  LightSource \"point\" \"point3 from\" [ {} {} {} ] \"rgb I\" {}\nAttributeEnd\n",
                         i, num(p->position.x), num(p->position.y), num(p->position.z), rgb(p->intensity));
        ++summary_.point_lights;
      } else if (const auto* s = std::get_if<SpotLight>(&l)) {
        const Vec3f to = s->position + s->direction;
        const double outer = std::acos(std::clamp(double(s->cos_outer), -1.0, 1.0)) * kDegrees;
        const double inner = std::acos(std::clamp(double(s->cos_inner), -1.0, 1.0)) * kDegrees;
        t += fmt::format("# light {}\nAttributeBegin\n  LightSource \"spot\" \"point3 from\" [ {} {} {} ] \"point3 to\" [ {} {} {} ] "
                         "\"rgb I\" {} \"float coneangle\" [ {} ] \"float conedelta\" [ {} ]\nAttributeEnd\n",
                         i, num(s->position.x), num(s->position.y), num(s->position.z), num(to.x), num(to.y), num(to.z),
                         rgb(s->intensity), num(float(outer)), num(float(std::max(0.0, outer - inner))));
        ++summary_.spot_lights;
      } else if (const auto* d = std::get_if<DistantLight>(&l)) {
        // pbrt-v4's distant light: L is the irradiance it gives a surface facing it; no disc
        t += fmt::format("# light {}\nAttributeBegin\n  LightSource \"distant\" \"point3 from\" [ {} {} {} ] \"point3 to\" [ 0 0 0 ] "
                         "\"rgb L\" {}\nAttributeEnd\n",
                         i, num(d->direction.x), num(d->direction.y), num(d->direction.z), rgb(d->irradiance));
        if (!d->delta())
          summary_.notes.push_back(fmt::format("light {}: the sun's disc is exported as a delta direction (pbrt-v4's distant "
                                               "light has no angular size): shadow edges are hard there", i));
        ++summary_.distant_lights;
      } else if (const auto* e = std::get_if<InfiniteLight>(&l)) {
        const Environment& env = scene_.environments[e->environment];
        if (env.is_constant()) {
          t += fmt::format("# light {}\nAttributeBegin\n  LightSource \"infinite\" \"rgb L\" {}\nAttributeEnd\n", i,
                           rgb(env.constant * env.scale * e->scale));
          ++summary_.infinite_lights;
        } else {
          summary_.notes.push_back(fmt::format("light {}: the environment map '{}' is not exported (pbrt-v4 wants an "
                                               "equal-area square image; the conversion is not written yet)", i, env.name));
        }
      }
    }
    return t + "\n";
  }

  // ---- Shapes: non-emissive meshes whole, emissive ones one shape per area light ----
  std::string shapes() {
    std::string t;
    PlyWriter ply;
    for (size_t mi = 0; mi < scene_.meshes.size(); ++mi) {
      const Mesh& mesh = scene_.meshes[mi];
      if (mesh.triangle_count() == 0 || scene_.materials[mesh.material].is_emissive()) continue;
      const std::string name = fmt::format("mesh_{:05}.ply", mi);
      write(name, ply.bytes(mesh.positions, mesh.normals, mesh.uvs, mesh.indices));
      t += fmt::format("# mesh {}: '{}', {} triangles\nAttributeBegin\n  NamedMaterial \"m{}\"\n  Shape \"plymesh\" \"string filename\" [ \"{}\" ]\nAttributeEnd\n",
                       mi, comment_text(mesh.name), mesh.triangle_count(), mesh.material, relative(name));
      ++summary_.shapes;
      summary_.triangles += mesh.triangle_count();
    }
    for (size_t li = 0; li < scene_.lights.size(); ++li) {
      const auto* a = std::get_if<AreaLight>(&scene_.lights[li]);
      if (!a) continue;
      const Mesh& mesh = scene_.meshes[a->mesh];
      // The light's triangles with their vertices renumbered
      std::vector<Vec3f> p;
      std::vector<Vec2f> uv;
      std::vector<uint32_t> indices;
      std::unordered_map<uint32_t, uint32_t> remap;
      for (uint32_t k = 0; k < a->count; ++k) {
        const uint32_t tri = scene_.area_triangles[a->first + k];
        for (int v = 0; v < 3; ++v) {
          const uint32_t old = mesh.indices[3 * size_t(tri) + size_t(v)];
          auto [it, inserted] = remap.try_emplace(old, uint32_t(p.size()));
          if (inserted) {
            p.push_back(mesh.positions[old]);
            if (!mesh.uvs.empty()) uv.push_back(mesh.uvs[old]);
          }
          indices.push_back(it->second);
        }
      }
      const std::string name = fmt::format("light_{:05}.ply", li);
      write(name, ply.bytes(p, {}, uv, indices));
      t += fmt::format("# light {}: area light of mesh {} ('{}'), {} triangles, {} m^2\nAttributeBegin\n  NamedMaterial \"m{}\"\n"
                       "  AreaLightSource \"diffuse\" \"rgb L\" {}\n  Shape \"plymesh\" \"string filename\" [ \"{}\" ]\nAttributeEnd\n",
                       li, a->mesh, comment_text(mesh.name), a->count, num(a->area), mesh.material, rgb(a->radiance), relative(name));
      ++summary_.shapes;
      ++summary_.area_lights;
      summary_.triangles += a->count;
    }
    return t;
  }
};

}  // namespace

PbrtExportSummary export_pbrt(const Scene& scene, const PbrtExportSettings& settings, const fs::path& pbrt_file) {
  return PbrtWriter(scene, settings, pbrt_file).run();
}

}  // namespace candela
