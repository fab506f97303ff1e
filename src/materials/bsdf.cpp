#include "materials/bsdf.h"

#include "core/sampling.h"

namespace candela {

Vec3f lookup_texture(const Texture& tex, Vec2f uv) {
  if (tex.width <= 0 || tex.height <= 0) return Vec3f(1.0f);
  // v = 1 is the top row (row 0).
  float x = uv.x * float(tex.width) - 0.5f, y = (1 - uv.y) * float(tex.height) - 0.5f;
  float fx = std::floor(x), fy = std::floor(y);
  float tx = x - fx, ty = y - fy;
  auto wrap = [](long i, int n) { long m = i % n; return int(m < 0 ? m + n : m); };
  long ix = long(fx), iy = long(fy);
  auto at = [&](long i, long j) { return tex.texels[size_t(wrap(j, tex.height)) * size_t(tex.width) + size_t(wrap(i, tex.width))]; };
  return (1 - tx) * (1 - ty) * at(ix, iy) + tx * (1 - ty) * at(ix + 1, iy) + (1 - tx) * ty * at(ix, iy + 1) +
         tx * ty * at(ix + 1, iy + 1);
}

BSDF::BSDF(const Scene& scene, const SurfacePoint& sp) {
  const Material& m = scene.materials[sp.material];
  type_ = m.type;
  color_ = m.base_color;
  if (m.base_color_texture >= 0) color_ *= lookup_texture(scene.textures[size_t(m.base_color_texture)], sp.uv);
  alpha_ = std::max(sqr(m.roughness), 1e-4f);
  frame_ = Frame(sp.ns);
  ng_ = sp.ng;
}

BSDF::BSDF(MaterialType type, const Vec3f& color, float roughness, const Vec3f& n)
    : type_(type), color_(color), alpha_(std::max(sqr(roughness), 1e-4f)), frame_(n), ng_(n) {}

float ggx_d(const Vec3f& wm, float alpha) {
  float cos2 = wm.z * wm.z;
  if (cos2 <= 0 || wm.z <= 0) return 0.0f;
  float a2 = alpha * alpha;
  // 1 + cos^2 (a^2 - 1) written as sin^2 + cos^2 a^2: no cancellation for small alpha.
  float denom = (wm.x * wm.x + wm.y * wm.y) + cos2 * a2;
  return a2 / (kPi * denom * denom);
}

float ggx_lambda(const Vec3f& w, float alpha) {
  float cos2 = w.z * w.z;
  if (cos2 <= 0) return kInfinity;
  float tan2 = std::max(0.0f, 1 - cos2) / cos2;
  return 0.5f * (std::sqrt(1 + alpha * alpha * tan2) - 1);
}

float ggx_g1(const Vec3f& w, float alpha) { return 1.0f / (1.0f + ggx_lambda(w, alpha)); }

Vec3f ggx_sample_visible_normal(const Vec3f& wo, float alpha, Vec2f u) {
  // Heitz 2018, "Sampling the GGX Distribution of Visible Normals".
  Vec3f vh = normalize(Vec3f(alpha * wo.x, alpha * wo.y, wo.z));
  float lensq = vh.x * vh.x + vh.y * vh.y;
  Vec3f t1 = lensq > 0 ? Vec3f(-vh.y, vh.x, 0) / std::sqrt(lensq) : Vec3f(1, 0, 0);
  Vec3f t2 = cross(vh, t1);
  float r = std::sqrt(u.x);
  float phi = 2 * kPi * u.y;
  float p1 = r * std::cos(phi), p2 = r * std::sin(phi);
  float s = 0.5f * (1 + vh.z);
  p2 = (1 - s) * safe_sqrt(1 - p1 * p1) + s * p2;
  Vec3f nh = p1 * t1 + p2 * t2 + safe_sqrt(1 - p1 * p1 - p2 * p2) * vh;
  return normalize(Vec3f(alpha * nh.x, alpha * nh.y, std::max(1e-6f, nh.z)));
}

namespace {

Vec3f schlick(const Vec3f& f0, float cos_theta) {
  float m = clamp(1 - cos_theta, 0.0f, 1.0f);
  float m5 = (m * m) * (m * m) * m;
  return f0 + (Vec3f(1.0f) - f0) * m5;
}

}  // namespace

bool BSDF::local(const Vec3f& wo, const Vec3f& wi, Vec3f& lo, Vec3f& li) const {
  // Reflection only: wo and wi must lie on the same side of the geometric surface (no light leaks
  // through shading normals).
  float go = dot(wo, ng_), gi = dot(wi, ng_);
  if (go * gi <= 0) return false;
  lo = frame_.to_local(wo);
  li = frame_.to_local(wi);
  if (go < 0) {  // two-sided: the back is a front too
    lo.z = -lo.z;
    li.z = -li.z;
  }
  return lo.z > 0 && li.z > 0;
}

Vec3f BSDF::f(const Vec3f& wo, const Vec3f& wi) const {
  Vec3f lo, li;
  if (type_ == MaterialType::Mirror || !local(wo, wi, lo, li)) return Vec3f(0.0f);
  if (type_ == MaterialType::Diffuse) return color_ * kInvPi;
  Vec3f wm = normalize(lo + li);
  float d = ggx_d(wm, alpha_);
  float g = 1.0f / (1.0f + ggx_lambda(lo, alpha_) + ggx_lambda(li, alpha_));  // height-correlated Smith
  return schlick(color_, dot(li, wm)) * (d * g / (4 * lo.z * li.z));
}

float BSDF::pdf(const Vec3f& wo, const Vec3f& wi) const {
  Vec3f lo, li;
  if (type_ == MaterialType::Mirror || !local(wo, wi, lo, li)) return 0.0f;
  if (type_ == MaterialType::Diffuse) return cosine_hemisphere_pdf(li.z);
  Vec3f wm = normalize(lo + li);
  // Visible-normal density of wm, times the reflection Jacobian 1 / (4 |wo.wm|).
  return ggx_g1(lo, alpha_) * ggx_d(wm, alpha_) / (4 * lo.z);
}

std::optional<BSDFSample> BSDF::sample(const Vec3f& wo, Vec2f u) const {
  float go = dot(wo, ng_);
  if (go == 0) return std::nullopt;
  Vec3f lo = frame_.to_local(wo);
  float side = go < 0 ? -1.0f : 1.0f;
  lo.z *= side;
  if (lo.z <= 0) return std::nullopt;  // shading normal disagrees with the geometry at this wo
  Vec3f li;
  BSDFSample s;
  if (type_ == MaterialType::Diffuse) {
    li = sample_cosine_hemisphere(u);
  } else if (type_ == MaterialType::Mirror) {
    li = {-lo.x, -lo.y, lo.z};
    s.specular = true;
  } else {
    Vec3f wm = ggx_sample_visible_normal(lo, alpha_, u);
    li = reflect(lo, wm);
  }
  if (li.z <= 0) return std::nullopt;
  Vec3f wi = frame_.to_world(Vec3f(li.x, li.y, li.z * side));
  if (dot(wi, ng_) * go <= 0) return std::nullopt;  // would leave through the geometric surface
  s.wi = wi;
  if (s.specular) {
    s.pdf = 1;
    s.f = color_ / li.z;  // f * cos / pdf = color
    return s;
  }
  s.f = f(wo, wi);
  s.pdf = pdf(wo, wi);
  if (!(s.pdf > 0)) return std::nullopt;
  return s;
}

}  // namespace candela
