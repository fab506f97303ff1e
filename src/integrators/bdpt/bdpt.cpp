#include "integrators/bdpt/bdpt.h"

#include <algorithm>
#include <optional>

#include "core/sampling.h"
#include "lights/emission.h"
#include "lights/lights.h"
#include "materials/bsdf.h"
#include "scene/interaction.h"

namespace candela {

namespace {

constexpr uint32_t kNoLight = 0xffffffffu;

// Sampler dimensions. 0 is the pixel position (for_each_camera_ray). 1..3 start the light subpath
// (emitter choice, point, direction). Then surface vertex b of either subpath owns a block of six slots
// at 4 + 6 b: the camera vertex uses the first four (light choice and light point for s = 1, BSDF
// direction, Russian roulette), the light vertex the last two (BSDF direction, Russian roulette). A
// dimension always means the same thing whatever the other subpath did.
constexpr uint32_t kDimEmitter = 1, kDimEmitterPoint = 2, kDimEmitterDir = 3;
constexpr uint32_t kFirstBlock = 4, kBlockSize = 6;
constexpr uint32_t camera_dim(int vertex, uint32_t k) { return kFirstBlock + kBlockSize * uint32_t(vertex) + k; }
constexpr uint32_t light_dim(int vertex, uint32_t k) { return kFirstBlock + kBlockSize * uint32_t(vertex) + 4 + k; }

enum class VertexType : uint8_t { Camera, Light, Surface };
enum class TransportMode : uint8_t { Radiance, Importance };

// A subpath vertex (pbrt-v4's Vertex). Densities are per unit area at this vertex: pdf_fwd as sampled by
// its own subpath, pdf_rev as the other direction would sample it (Veach 1997, sec. 10.2).
struct Vertex {
  VertexType type = VertexType::Surface;
  Vec3f p;
  Vec3f ng;    // unit front-face geometric normal on surfaces and area lights; zero at the eye and point/spot
  Vec3f ns;    // unit shading normal (surfaces)
  Vec3f wo;    // unit direction towards the previous vertex of the subpath (surfaces)
  Vec3f beta;  // subpath throughput up to and including this vertex's sampling density
  float pdf_fwd = 0, pdf_rev = 0;
  bool delta = false;        // specular scattering happened here
  bool delta_light = false;  // a light vertex with a delta position (point, spot)
  uint32_t light = kNoLight;  // light index (Light type), or the area light of an emissive surface
  std::optional<BSDF> bsdf;   // surfaces only

  bool on_surface() const { return !is_black(ng); }
  bool is_emitter() const { return light != kNoLight; }
  // Can a connection end here? Not at specular surfaces (pbrt-v4's IsConnectible).
  bool connectible() const { return type != VertexType::Surface || !bsdf->is_specular(); }
};

// Solid-angle density `pdf` of the direction from `from` to `to`, as an area density at `to`
// (pbrt-v4's Vertex::ConvertDensity). 0 when the points coincide.
float convert_density(float pdf, const Vertex& from, const Vertex& to) {
  Vec3f w = to.p - from.p;
  float d2 = length_squared(w);
  if (!(d2 > 0)) return 0.0f;
  float inv = 1 / d2;
  if (to.on_surface()) pdf *= absdot(to.ng, w * std::sqrt(inv));
  return pdf * inv;
}

// Shading-normal correction of the adjoint BSDF for importance transport (Veach 1997, sec. 5.3;
// pbrt-v3's CorrectShadingNormal): wo towards the light side, wi towards the camera side.
float shading_correction(const Vertex& v, const Vec3f& wo, const Vec3f& wi) {
  float num = absdot(wo, v.ns) * absdot(wi, v.ng), den = absdot(wo, v.ng) * absdot(wi, v.ns);
  return den > 0 ? num / den : 0.0f;
}

// Visibility ray between two vertices (accel/accel.h: segment_ray), as the path tracer's shadow rays.
Ray connection_ray(const Vertex& a, const Vertex& b) { return segment_ray(a.p, a.ng, b.p, b.ng); }

// Extension ray leaving surface point p (geometric normal ng) in direction w.
Ray spawn_ray(const Vec3f& p, const Vec3f& ng, const Vec3f& w) {
  Ray r;
  r.o = is_black(ng) ? p : offset_ray_origin(p, face_forward(ng, w));
  r.d = w;
  r.tmin = 0;
  r.tmax = kInfinity;
  return r;
}

double remap0(float f) { return f != 0 ? double(f) : 1.0; }

}  // namespace

struct BDPTIntegrator::Workspace::Impl {
  std::vector<Vertex> camera, light;
  // MIS scratch (one entry per vertex of the full path).
  std::vector<const Vertex*> path;
  std::vector<float> pl, pc;
  std::vector<char> delta;
  std::vector<double> ratio;
};

BDPTIntegrator::Workspace::Workspace() : impl_(std::make_unique<Impl>()) {}
BDPTIntegrator::Workspace::~Workspace() = default;

namespace {

// The subpath walks, the connections and the MIS weights, sharing the read-only render context.
class PathBuilder {
 public:
  PathBuilder(const RenderContext& ctx, const CameraImportance& camera, MISHeuristic heuristic,
              BDPTIntegrator::Workspace::Impl& ws, Sampler& sampler, RayCounters& counters)
      : ctx_(ctx), scene_(ctx.scene), camera_(camera), heuristic_(heuristic), ws_(ws), sampler_(sampler),
        counters_(counters) {}

  // Camera subpath: the eye, then up to max_vertices surface vertices (pbrt-v4's GenerateCameraSubpath).
  void camera_subpath(const Ray& ray, const Hit& first_hit, int64_t max_vertices) {
    std::vector<Vertex>& path = ws_.camera;
    path.clear();
    Vertex eye;
    eye.type = VertexType::Camera;
    eye.p = camera_.eye;
    eye.beta = Vec3f(1.0f);  // We cos / (pdf_pos pdf_dir) = 1 for a pinhole
    path.push_back(eye);
    // Density of the camera ray's direction, without the inside-the-image test (the ray came from a
    // film point, so it is inside up to rounding).
    float c = dot(ray.d, camera_.forward);
    float pdf_dir = 1.0f / (camera_.film_area * c * c * c);
    random_walk(ray, &first_hit, Vec3f(1.0f), pdf_dir, max_vertices, TransportMode::Radiance, path);
  }

  // Light subpath: a point on a light chosen by sample_emitter, then up to max_vertices surface vertices
  // (pbrt-v4's GenerateLightSubpath). Leaves the subpath empty when no emission could be sampled.
  void light_subpath(int64_t max_vertices) {
    std::vector<Vertex>& path = ws_.light;
    path.clear();
    sampler_.set_dimension(kDimEmitter);
    const float u_light = sampler_.get1d();
    sampler_.set_dimension(kDimEmitterPoint);
    const Vec2f u_pos = sampler_.get2d();
    sampler_.set_dimension(kDimEmitterDir);
    const Vec2f u_dir = sampler_.get2d();
    auto chosen = ctx_.light_sampler.sample_emitter(u_light);
    if (!chosen || !(chosen->pmf > 0)) return;
    auto les = sample_le(scene_, chosen->light, u_pos, u_dir);
    if (!les) return;
    Vertex v;
    v.type = VertexType::Light;
    v.p = les->o;
    v.ng = les->n_light;
    v.light = chosen->light;
    v.delta_light = les->delta_position;
    v.pdf_fwd = chosen->pmf * les->pdf_pos;
    v.beta = les->Le / v.pdf_fwd;
    path.push_back(v);
    float cos_light = les->delta_position ? 1.0f : absdot(les->n_light, les->d);
    Vec3f beta = les->Le * (cos_light / (chosen->pmf * les->pdf_pos * les->pdf_dir));
    if (max_vertices <= 0) return;
    random_walk(spawn_ray(les->o, les->n_light, les->d), nullptr, beta, les->pdf_dir, max_vertices,
                TransportMode::Importance, path);
  }

  // Unweighted contribution of strategy (s, t) (pbrt-v4's ConnectBDPT before the MIS weight); the
  // sampled endpoint of s = 1 and t = 1 goes to `sampled`, the film position of t = 1 to `raster`.
  // Zero when the strategy does not apply to these subpaths or the connection is blocked.
  Vec3f connect(int s, int t, Vertex& sampled, Vec2f& raster) {
    const std::vector<Vertex>& C = ws_.camera;
    const std::vector<Vertex>& L = ws_.light;
    Vec3f contrib(0.0f);
    if (s == 0) {
      // The camera subpath is a whole path: its end must be on an emitter
      const Vertex& pt = C[size_t(t - 1)];
      if (pt.type != VertexType::Surface || !pt.is_emitter()) return contrib;
      return pt.beta * area_emission(scene_, pt.light, pt.ng, pt.wo);
    }
    if (t == 1) {
      // Connect the light subpath's end to the eye
      const Vertex& qs = L[size_t(s - 1)];
      if (qs.type != VertexType::Surface || !qs.connectible()) return contrib;
      auto cs = sample_camera_wi(camera_, qs.p);
      if (!cs) return contrib;
      sampled = Vertex();
      sampled.type = VertexType::Camera;
      sampled.p = camera_.eye;
      sampled.beta = Vec3f(cs->We / cs->pdf);
      contrib = qs.beta * f(qs, sampled, TransportMode::Importance) * sampled.beta * absdot(cs->wi, qs.ns);
      if (is_black(contrib)) return contrib;
      ++counters_.shadow_rays;
      if (ctx_.accel.occluded(connection_ray(qs, sampled))) return Vec3f(0.0f);
      raster = cs->raster;
      return contrib;
    }
    if (s == 1) {
      // Next-event estimation: a light from the light sampler, a point on it from sample_li
      const Vertex& pt = C[size_t(t - 1)];
      if (!pt.connectible()) return contrib;
      sampler_.set_dimension(camera_dim(t - 2, 0));
      const float u_light = sampler_.get1d();
      sampler_.set_dimension(camera_dim(t - 2, 1));
      const Vec2f u_point = sampler_.get2d();
      LightSampleContext lctx{pt.p, pt.ng};
      auto chosen = ctx_.light_sampler.sample(u_light, lctx);
      if (!chosen || !(chosen->pmf > 0)) return contrib;
      if (chosen->light < counters_.light_selected.size()) ++counters_.light_selected[chosen->light];
      auto ls = sample_li(scene_, chosen->light, lctx, u_point);
      if (!ls || is_black(ls->L) || !(ls->pdf > 0)) return contrib;
      sampled = Vertex();
      sampled.type = VertexType::Light;
      sampled.p = ls->p_light;
      sampled.ng = ls->delta ? Vec3f(0.0f) : ls->n_light;
      sampled.light = chosen->light;
      sampled.delta_light = ls->delta;
      sampled.beta = ls->L / (ls->pdf * chosen->pmf);
      contrib = pt.beta * f(pt, sampled, TransportMode::Radiance) * sampled.beta * absdot(ls->wi, pt.ns);
      if (is_black(contrib)) return contrib;
      ++counters_.shadow_rays;
      ++counters_.nee_rays;
      if (ctx_.accel.occluded(connection_ray(pt, sampled))) return Vec3f(0.0f);
      ++counters_.nee_rays_unoccluded;
      return contrib;
    }
    // Join the two subpath ends
    const Vertex& qs = L[size_t(s - 1)];
    const Vertex& pt = C[size_t(t - 1)];
    if (!qs.connectible() || !pt.connectible()) return contrib;
    contrib = qs.beta * f(qs, pt, TransportMode::Importance) * f(pt, qs, TransportMode::Radiance) * pt.beta;
    if (is_black(contrib)) return contrib;
    Vec3f d = qs.p - pt.p;
    float d2 = length_squared(d);
    if (!(d2 > 0)) return Vec3f(0.0f);
    d /= std::sqrt(d2);
    contrib *= absdot(qs.ns, d) * absdot(pt.ns, d) / d2;
    if (is_black(contrib)) return contrib;
    ++counters_.shadow_rays;
    if (ctx_.accel.occluded(connection_ray(pt, qs))) return Vec3f(0.0f);
    return contrib;
  }

  // The subpaths that strategy (s, n - s) would have sampled for the fixed full path `full` (x_0 ..
  // x_{n-1}, light to eye; x_0 a Light vertex with pdf_fwd = pmf_emitter * pdf_pos, the others surface
  // vertices with their BSDFs, x_{n-1} the eye), with the densities the walks set: pdf_fwd from the
  // subpath's predecessor, pdf_rev from the successor (random_walk's prev.pdf_rev), and the sampled
  // end point of s = 1 (the light sampler's point) or t = 1 (the eye). Then mis_weight(s, t).
  float fixed_path_weight(const std::vector<Vertex>& full, int s, Vertex& sampled) {
    const int n = int(full.size()), t = n - s;
    std::vector<Vertex>& L = ws_.light;
    std::vector<Vertex>& C = ws_.camera;
    L.clear();
    C.clear();
    // Light subpath x_0 .. x_{s-1}
    for (int j = 0; j < s; ++j) {
      Vertex v = full[size_t(j)];
      if (j > 0) {
        v.wo = normalize(full[size_t(j - 1)].p - v.p);
        v.pdf_fwd = j == 1 ? pdf_light(L[0], v) : pdf(L[size_t(j - 1)], &L[size_t(j - 2)], v);
      }
      L.push_back(std::move(v));
    }
    // pdf_rev of x_j from x_{j+1} (which came from x_{j+2}), set once x_{j+1} sampled a direction
    for (int j = 0; j + 2 < s; ++j) L[size_t(j)].pdf_rev = pdf(L[size_t(j + 1)], &L[size_t(j + 2)], L[size_t(j)]);
    // Camera subpath x_{n-1} (the eye) .. x_s
    for (int k = 0; k < t; ++k) {
      Vertex v = full[size_t(n - 1 - k)];
      if (k > 0) {
        if (n - 1 - k == 0) {
          // the camera subpath hits the light (s = 0): an emissive surface vertex
          v.type = VertexType::Surface;
        }
        v.wo = normalize(C[size_t(k - 1)].p - v.p);
        v.pdf_fwd = k == 1 ? pdf(C[0], nullptr, v) : pdf(C[size_t(k - 1)], &C[size_t(k - 2)], v);
      }
      C.push_back(std::move(v));
    }
    for (int k = 0; k + 2 < t; ++k) C[size_t(k)].pdf_rev = pdf(C[size_t(k + 1)], &C[size_t(k + 2)], C[size_t(k)]);
    // The sampled end points
    sampled = Vertex();
    if (s == 1) {
      sampled = full[0];
      sampled.pdf_fwd = sampled.pdf_rev = 0;
    } else if (t == 1) {
      sampled = full[size_t(n - 1)];
      sampled.pdf_fwd = sampled.pdf_rev = 0;
    }
    return mis_weight(s, t, sampled);
  }

  // MIS weight of strategy (s, t) for the path it made (pbrt-v4's MISWeight, Veach 1997 sec. 10.2),
  // with the balance or power heuristic over every strategy that could have sampled the same path.
  //
  // The full path is x_0 (on a light) .. x_{n-1} (the eye), n = s + t; strategy i takes x_0..x_{i-1}
  // from the light side and x_i..x_{n-1} from the camera side, so its path density is
  //   p_i = a_i * prod_{j=1}^{i-1} pl(x_j) * prod_{j=i}^{n-2} pc(x_j)
  // with pl / pc the area densities of x_j when sampled from the light / camera side. The density of
  // the light end x_0 depends on the strategy: the s = 1 strategy samples it with the light sampler's
  // context-dependent pmf(ctx(x_1), light) (a_1), light subpaths with pmf_emitter(light) (a_i, i >= 2),
  // and the camera side hits it with pc(x_0) (a_0, times nothing from the light side). So the ratios
  // p_i / p_s are the usual telescoping products over x_1..x_{n-2} (pbrt's pdfRev / pdfFwd walk) times
  // a_i / a_s. The eye (t = 0) cannot be hit; s = 0 is impossible for delta lights; a strategy whose
  // connection touches a specular vertex is impossible, and the zero densities around specular vertices
  // are read as 1 (pbrt's remap0: the delta factors cancel between the strategies that remain).
  float mis_weight(int s, int t, const Vertex& sampled) {
    const int n = s + t;
    if (n == 2) return 1.0f;  // only (0, 2): the camera sees an emitter
    const std::vector<Vertex>& C = ws_.camera;
    const std::vector<Vertex>& L = ws_.light;
    auto& path = ws_.path;
    auto& pl = ws_.pl;
    auto& pc = ws_.pc;
    auto& delta = ws_.delta;
    auto& ratio = ws_.ratio;
    path.assign(size_t(n), nullptr);
    pl.assign(size_t(n), 0.0f);
    pc.assign(size_t(n), 0.0f);
    delta.assign(size_t(n), 0);
    ratio.assign(size_t(n), 0.0);

    // The full path with the current densities
    for (int j = 0; j < n; ++j) {
      const Vertex* v;
      if (j < s) {
        v = (s == 1 && j == 0) ? &sampled : &L[size_t(j)];
        pl[size_t(j)] = v->pdf_fwd;
        pc[size_t(j)] = v->pdf_rev;
      } else {
        int k = n - 1 - j;
        v = (t == 1 && k == 0) ? &sampled : &C[size_t(k)];
        pc[size_t(j)] = v->pdf_fwd;
        pl[size_t(j)] = v->pdf_rev;
      }
      path[size_t(j)] = v;
      delta[size_t(j)] = v->delta;
    }

    // Densities at the connection, which neither subpath knew (pbrt's ScopedAssignments)
    const Vertex* qs = s > 0 ? path[size_t(s - 1)] : nullptr;
    const Vertex* qs_minus = s > 1 ? path[size_t(s - 2)] : nullptr;
    const Vertex* pt = path[size_t(s)];
    const Vertex* pt_minus = t > 1 ? path[size_t(s + 1)] : nullptr;
    if (qs) pl[size_t(s)] = pdf(*qs, qs_minus, *pt);
    if (pt_minus) pl[size_t(s + 1)] = qs ? pdf(*pt, qs, *pt_minus) : pdf_light(*pt, *pt_minus);
    if (qs) pc[size_t(s - 1)] = pdf(*pt, pt_minus, *qs);
    if (qs_minus) pc[size_t(s - 2)] = pdf(*qs, pt, *qs_minus);
    if (qs) delta[size_t(s - 1)] = 0;
    delta[size_t(s)] = 0;

    // Densities of the light end x_0 for strategies 0, 1 and >= 2
    const Vertex& x0 = *path[0];
    const Vertex& x1 = *path[1];
    const float pdf_pos = pdf_le(scene_, x0.light, x0.p, x0.ng, Vec3f(0.0f)).pdf_pos;
    const double a0 = remap0(pc[0]);
    const double a1 = double(ctx_.light_sampler.pmf(LightSampleContext{x1.p, x1.ng}, x0.light)) * double(pdf_pos);
    const double a2 = double(ctx_.light_sampler.pmf_emitter(x0.light)) * double(pdf_pos);
    auto a = [&](int i) { return i == 0 ? a0 : (i == 1 ? a1 : a2); };
    const double a_s = a(s);
    if (!(a_s > 0)) return 0.0f;

    // Telescoping ratios Q_i / Q_{max(s,1)} over x_1..x_{n-2}
    const int s1 = std::max(s, 1);
    ratio[size_t(s1)] = 1;
    for (int i = s1 + 1; i <= n - 1; ++i)
      ratio[size_t(i)] = ratio[size_t(i - 1)] * remap0(pl[size_t(i - 1)]) / remap0(pc[size_t(i - 1)]);
    for (int i = s1 - 1; i >= 1; --i)
      ratio[size_t(i)] = ratio[size_t(i + 1)] * remap0(pc[size_t(i)]) / remap0(pl[size_t(i)]);
    ratio[0] = ratio[1];

    // Sum over the strategies that could have made this path (t >= 1, no delta at the connection)
    double sum = 0;
    for (int i = 0; i <= n - 1; ++i) {
      bool possible = i == 0 ? !x0.delta_light : (!delta[size_t(i - 1)] && !delta[size_t(i)]);
      if (!possible && i != s) continue;
      double r = a(i) * ratio[size_t(i)] / a_s;
      sum += heuristic_ == MISHeuristic::Power ? r * r : r;
    }
    float w = float(1.0 / sum);
    return std::isfinite(w) ? w : 0.0f;
  }

 private:
  // BSDF value at surface vertex v for light flowing between v's previous vertex and `next` (pbrt-v4's
  // Vertex::f), with the adjoint correction for importance transport.
  Vec3f f(const Vertex& v, const Vertex& next, TransportMode mode) const {
    Vec3f wi = next.p - v.p;
    float d2 = length_squared(wi);
    if (!(d2 > 0) || v.type != VertexType::Surface) return Vec3f(0.0f);
    wi /= std::sqrt(d2);
    Vec3f value = v.bsdf->f(v.wo, wi);
    if (mode == TransportMode::Importance) value *= shading_correction(v, v.wo, wi);
    return value;
  }

  // Area density at `next` of sampling it from `cur`, whose predecessor is `prev` (pbrt-v4's Vertex::PDF):
  // camera ray density at the eye, emission density at a light, BSDF density at a surface.
  float pdf(const Vertex& cur, const Vertex* prev, const Vertex& next) const {
    if (cur.type == VertexType::Light) return pdf_light(cur, next);
    Vec3f wn = next.p - cur.p;
    if (!(length_squared(wn) > 0)) return 0.0f;
    wn = normalize(wn);
    float pdf_dir = 0;
    if (cur.type == VertexType::Camera) {
      pdf_dir = camera_.pdf_dir(wn);
    } else {
      if (!prev) return 0.0f;
      Vec3f wp = prev->p - cur.p;
      if (!(length_squared(wp) > 0)) return 0.0f;
      pdf_dir = cur.bsdf->pdf(normalize(wp), wn);
    }
    return convert_density(pdf_dir, cur, next);
  }

  // Area density at `next` of the emission direction of light vertex (or emissive surface) `v`
  // (pbrt-v4's Vertex::PDFLight).
  float pdf_light(const Vertex& v, const Vertex& next) const {
    Vec3f w = next.p - v.p;
    float d2 = length_squared(w);
    if (!(d2 > 0) || !v.is_emitter()) return 0.0f;
    w /= std::sqrt(d2);
    float density = pdf_le(scene_, v.light, v.p, v.ng, w).pdf_dir / d2;
    if (next.on_surface()) density *= absdot(next.ng, w);
    return density;
  }

  // Extends `path` from its last vertex along `ray` (pbrt-v4's RandomWalk): up to max_vertices surface
  // vertices, BSDF sampling, Russian roulette after the second vertex on the BSDF throughput. pdf_dir is
  // the solid-angle density of the first ray's direction. Sets pdf_fwd of each new vertex and pdf_rev
  // of its predecessor.
  void random_walk(Ray ray, const Hit* first_hit, Vec3f beta, float pdf_dir, int64_t max_vertices, TransportMode mode,
                   std::vector<Vertex>& path) {
    const float beta_start = max_component(beta);
    float pdf_fwd = pdf_dir;
    for (int64_t bounces = 0;;) {
      Hit hit;
      if (bounces == 0 && first_hit) {
        hit = *first_hit;
      } else {
        ++counters_.bounce_rays;
        hit = ctx_.accel.intersect(ray);
      }
      if (!hit.valid()) break;  // no environment light: escaped rays end the subpath
      SurfacePoint sp = surface_point(scene_, hit.mesh, hit.triangle, hit.u, hit.v);
      Vertex v;
      v.type = VertexType::Surface;
      v.p = sp.p;
      v.ng = sp.ng;
      v.ns = sp.ns;
      v.wo = normalize(-ray.d);
      v.beta = beta;
      v.light = sp.light;
      v.bsdf.emplace(scene_, sp);
      v.pdf_fwd = convert_density(pdf_fwd, path.back(), v);
      path.push_back(std::move(v));
      Vertex& cur = path.back();
      Vertex& prev = path[path.size() - 2];
      const int index = int(bounces);  // surface vertex index in this subpath
      if (++bounces >= max_vertices) break;

      // Sample the next direction
      Vec2f u_bsdf;
      float u_rr;
      if (mode == TransportMode::Radiance) {
        sampler_.set_dimension(camera_dim(index, 2));
        u_bsdf = sampler_.get2d();
        u_rr = sampler_.get1d();
      } else {
        sampler_.set_dimension(light_dim(index, 0));
        u_bsdf = sampler_.get2d();
        u_rr = sampler_.get1d();
      }
      auto bs = cur.bsdf->sample(cur.wo, u_bsdf);
      if (!bs) break;
      pdf_fwd = bs->pdf;
      Vec3f factor = bs->f * (absdot(bs->wi, cur.ns) / bs->pdf);
      if (mode == TransportMode::Importance) factor *= shading_correction(cur, cur.wo, bs->wi);
      beta *= factor;
      float pdf_rev = cur.bsdf->pdf(bs->wi, cur.wo);
      if (bs->specular) {
        cur.delta = true;
        pdf_rev = pdf_fwd = 0;
      }
      prev.pdf_rev = convert_density(pdf_rev, cur, prev);

      // Russian roulette (as the path tracer: from the second vertex on, when the throughput since the
      // subpath's start has dropped below one). Unbiased; the MIS densities leave it out, which only
      // changes the weights, and they still sum to one over the strategies.
      float rr = beta_start > 0 ? max_component(beta) / beta_start : 0.0f;
      if (index >= 1 && rr < 1) {
        float q = std::max(0.0f, 1 - rr);
        if (u_rr < q) break;
        beta /= 1 - q;
      }
      if (is_black(beta) || !is_finite(beta)) break;
      ray = spawn_ray(cur.p, cur.ng, bs->wi);
    }
  }

  const RenderContext& ctx_;
  const Scene& scene_;
  const CameraImportance& camera_;
  MISHeuristic heuristic_;
  BDPTIntegrator::Workspace::Impl& ws_;
  Sampler& sampler_;
  RayCounters& counters_;
};

}  // namespace

BDPTIntegrator::BDPTIntegrator(const RenderContext& ctx, BDPTSettings settings)
    : ctx_(ctx), bdpt_(settings), camera_(ctx.camera), splats_(ctx.camera.width(), ctx.camera.height()) {}

BDPTIntegrator::~BDPTIntegrator() = default;

void BDPTIntegrator::sample(const CameraSample& cs, uint32_t sample_index, Workspace& ws, BDPTSampleResult& out,
                            RayCounters& counters, bool record_strategies) const {
  out.L = Vec3f(0.0f);
  out.splats.clear();
  out.strategies.clear();
  out.finite = true;
  Sampler sampler(ctx_.settings.seed, uint32_t(cs.x), uint32_t(cs.y), sample_index, 1);
  PathBuilder builder(ctx_, camera_, bdpt_.heuristic, *ws.impl_, sampler, counters);

  // Both subpaths, as long as pbrt-v4 makes them: max_depth + 2 camera vertices (with the eye) and
  // max_depth + 1 light vertices (with the point on the light)
  const int64_t max_depth = std::max(0, ctx_.settings.max_depth);
  builder.camera_subpath(cs.ray, cs.hit, max_depth + 1);
  builder.light_subpath(max_depth);
  const int n_camera = int(ws.impl_->camera.size());
  const int n_light = int(ws.impl_->light.size());

  // Every strategy (s, t) with depth s + t - 2 <= max_depth. s = 1 samples its own light point, so it
  // runs even when the light subpath is empty.
  Vertex sampled;
  for (int t = 1; t <= n_camera; ++t) {
    for (int s = 0; s <= std::max(n_light, 1); ++s) {
      const int64_t depth = int64_t(s) + int64_t(t) - 2;
      if ((s == 1 && t == 1) || depth < 0 || depth > max_depth) continue;
      if (s > n_light && s != 1) continue;
      Vec2f raster;
      Vec3f L = builder.connect(s, t, sampled, raster);
      if (is_black(L)) continue;
      float w = builder.mis_weight(s, t, sampled);
      L *= w;
      if (!is_finite(L)) out.finite = false;
      if (record_strategies) out.strategies.push_back({s, t, L, w});
      if (t == 1) out.splats.push_back({raster, L});
      else out.L += L;
    }
  }
}

std::vector<float> BDPTIntegrator::path_mis_weights(uint32_t light, std::span<const SurfacePoint> points) const {
  Sampler sampler(ctx_.settings.seed, 0, 0, 0, 1);
  RayCounters counters(ctx_.scene.lights.size());
  Workspace ws;
  PathBuilder builder(ctx_, camera_, bdpt_.heuristic, *ws.impl_, sampler, counters);
  // The full path as vertices: x_0 on the light (as light_subpath makes it), the surfaces, the eye
  std::vector<Vertex> full;
  const int n = int(points.size()) + 1;
  for (int j = 0; j < n; ++j) {
    Vertex v;
    if (j == 0) {
      const SurfacePoint& sp = points[0];
      const bool delta = !std::holds_alternative<AreaLight>(ctx_.scene.lights[light]);
      v.type = VertexType::Light;
      v.p = sp.p;
      v.ng = delta ? Vec3f(0.0f) : sp.ng;
      v.ns = delta ? Vec3f(0.0f) : sp.ns;
      v.light = light;
      v.delta_light = delta;
      v.pdf_fwd = ctx_.light_sampler.pmf_emitter(light) * pdf_le(ctx_.scene, light, v.p, v.ng, Vec3f(0.0f)).pdf_pos;
      // For s = 0 the camera subpath reaches x_0 as an emissive surface, with its BSDF
      if (!delta) v.bsdf.emplace(ctx_.scene, sp);
    } else if (j == n - 1) {
      v.type = VertexType::Camera;
      v.p = camera_.eye;
    } else {
      const SurfacePoint& sp = points[size_t(j)];
      v.type = VertexType::Surface;
      v.p = sp.p;
      v.ng = sp.ng;
      v.ns = sp.ns;
      v.light = sp.light;
      v.bsdf.emplace(ctx_.scene, sp);
    }
    full.push_back(std::move(v));
  }
  std::vector<float> w(size_t(n), 0.0f);
  Vertex sampled;
  for (int s = 0; s < n; ++s) {
    if (s == 0 && full[0].delta_light) continue;
    w[size_t(s)] = builder.fixed_path_weight(full, s, sampled);
  }
  return w;
}

void BDPTIntegrator::render_tile(const TileRect& tile, uint32_t sample_begin, uint32_t sample_end, Film& film,
                                 RayCounters& counters) const {
  Workspace ws;
  BDPTSampleResult result;
  for (uint32_t s = sample_begin; s < sample_end; ++s) {
    for_each_camera_ray(ctx_, tile, s, [&](const CameraSample& cs) {
      ++counters.camera_rays;
      ++counters.samples;
      sample(cs, s, ws, result, counters);
      if (result.finite && is_finite(result.L)) {
        film.add_sample(cs.x, cs.y, result.L);
        for (const BDPTSplat& sp : result.splats) splats_.add(sp.raster.x, sp.raster.y, sp.L);
      } else {
        ++counters.nonfinite;
        film.add_dropped_sample(cs.x, cs.y);
      }
    });
  }
}

Image BDPTIntegrator::splat_image(uint64_t spp_total) const {
  return splats_.image(spp_total > 0 ? 1.0 / double(spp_total) : 0.0);
}

Image BDPTIntegrator::splat_image_for_samples(uint64_t pixel_samples) const {
  const double pixels = double(splats_.width()) * double(splats_.height());
  return splats_.image(pixel_samples > 0 ? pixels / double(pixel_samples) : 0.0);
}

}  // namespace candela
