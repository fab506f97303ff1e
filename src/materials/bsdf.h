// BSDFs: Lambertian diffuse, GGX microfacet reflection, perfect mirror. All reflect only (no
// transmission) and are two-sided: the side wo lies on is the front.
//
// Conventions (Nori's bsdf.h): directions are unit vectors pointing away from the surface, in world
// space at the interface and in the local shading frame (z = shading normal) inside. f() is the BSDF
// value without the cosine; pdf() is a solid-angle density of wi; sample() returns f, wi, pdf and
// whether the lobe is a delta (then f and pdf carry the delta implicitly and f / pdf is the weight).
#pragma once

#include <optional>

#include "core/math.h"
#include "scene/interaction.h"
#include "scene/scene.h"

namespace candela {

struct BSDFSample {
  Vec3f f;
  Vec3f wi;
  float pdf = 0;
  bool specular = false;
};

class BSDF {
 public:
  // The BSDF of the material at surface point sp (texture looked up at sp.uv).
  BSDF(const Scene& scene, const SurfacePoint& sp);
  // Direct construction, for tests: a BSDF of `type` with reflectance `color` around normal n.
  BSDF(MaterialType type, const Vec3f& color, float roughness, const Vec3f& n);

  Vec3f f(const Vec3f& wo, const Vec3f& wi) const;
  float pdf(const Vec3f& wo, const Vec3f& wi) const;
  // u2 uniform in [0,1)^2. Empty when no direction can be sampled (wo below the geometric surface,
  // a grazing microfacet).
  std::optional<BSDFSample> sample(const Vec3f& wo, Vec2f u) const;

  bool is_specular() const { return type_ == MaterialType::Mirror; }
  MaterialType type() const { return type_; }
  const Vec3f& color() const { return color_; }

 private:
  // Local frame flipped so that wo is on its +z side; false when wo and the geometric normal disagree.
  bool local(const Vec3f& wo, const Vec3f& wi, Vec3f& lo, Vec3f& li) const;

  MaterialType type_;
  Vec3f color_;
  float alpha_ = 0.25f;  // GGX roughness (perceptual roughness squared)
  Frame frame_;
  Vec3f ng_;
};

// GGX (Trowbridge-Reitz) pieces, exposed for tests. Local frame, z = normal.
float ggx_d(const Vec3f& wm, float alpha);
float ggx_lambda(const Vec3f& w, float alpha);
float ggx_g1(const Vec3f& w, float alpha);
// Visible-normal sampling (Heitz 2018), wo in the upper hemisphere; density D_wo(wm) = G1 D |wo.wm| / wo.z.
Vec3f ggx_sample_visible_normal(const Vec3f& wo, float alpha, Vec2f u);

// Texture lookup with bilinear filtering and wrap-around (repeat) addressing; uv in the OBJ convention
// (v = 0 at the bottom of the image, v = 1 at its top row).
Vec3f lookup_texture(const Texture& tex, Vec2f uv);

}  // namespace candela
