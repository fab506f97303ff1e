// The bidirectional path tracer's pieces (bdpt.h), shared by its two files: the subpath vertex, the
// density conversions, and PathBuilder, which walks both subpaths of one pixel sample, connects them
// and weights every strategy (path_builder.cpp). Internal to integrators/bdpt.
#pragma once

#include <optional>
#include <vector>

#include "accel/accel.h"
#include "core/sampling.h"
#include "integrators/bdpt/bdpt.h"
#include "lights/emission.h"
#include "lights/lights.h"
#include "materials/bsdf.h"
#include "scene/interaction.h"

namespace candela {
namespace bdpt {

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
//
// A vertex on a light at infinity (sun, environment) is a direction `dir`. As in pbrt-v4 its own
// density is a solid-angle density of that direction at its neighbour x_1 (no area conversion), and
// x_1's density from it is the emitted line's density per unit area perpendicular to the line and unit
// solid angle (lights/emission.h: infinite_ray_pdf, disc and portals together) times |cos| at x_1; the
// emitter's pmf stands alone as its "positional" density. The products of the MIS weights then have
// the same measure for every strategy.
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
  bool infinite = false;      // a light vertex at infinity: dir is what it is (p only aims shadow rays)
  Vec3f dir;                  // at infinity: the unit direction from the scene towards the light
  std::optional<BSDF> bsdf;   // surfaces only

  bool on_surface() const { return !is_black(ng); }
  bool is_emitter() const { return light != kNoLight; }
  // Can a connection end here? Not at specular surfaces (pbrt-v4's IsConnectible).
  bool connectible() const { return type != VertexType::Surface || !bsdf->is_specular(); }
};

// Unit direction w from `from` to `to` and their squared distance d2 (1 when either is at infinity,
// where the direction is all there is). False when the points coincide.
inline bool direction(const Vertex& from, const Vertex& to, Vec3f& w, float& d2) {
  if (to.infinite || from.infinite) {
    w = to.infinite ? to.dir : -from.dir;
    d2 = 1;
    return true;
  }
  w = to.p - from.p;
  d2 = length_squared(w);
  if (!(d2 > 0)) return false;
  w /= std::sqrt(d2);
  return true;
}

// Solid-angle density `pdf` of the direction from `from` to `to`, as an area density at `to`
// (pbrt-v4's Vertex::ConvertDensity). 0 when the points coincide. Towards a vertex at infinity the
// density stays a solid-angle one; from it, `pdf` is the line's density per perpendicular area, which
// only takes the cosine at `to`.
inline float convert_density(float pdf, const Vertex& from, const Vertex& to) {
  if (to.infinite) return pdf;
  Vec3f w;
  float d2;
  if (!direction(from, to, w, d2)) return 0.0f;
  if (to.on_surface()) pdf *= absdot(to.ng, w);
  return from.infinite ? pdf : pdf / d2;
}

// Shading-normal correction of the adjoint BSDF for importance transport (Veach 1997, sec. 5.3;
// pbrt-v3's CorrectShadingNormal): wo towards the light side, wi towards the camera side.
inline float shading_correction(const Vertex& v, const Vec3f& wo, const Vec3f& wi) {
  float num = absdot(wo, v.ns) * absdot(wi, v.ng), den = absdot(wo, v.ng) * absdot(wi, v.ns);
  return den > 0 ? num / den : 0.0f;
}

// Visibility ray between two vertices (accel/accel.h: segment_ray), as the path tracer's shadow rays.
inline Ray connection_ray(const Vertex& a, const Vertex& b) { return segment_ray(a.p, a.ng, b.p, b.ng); }

// Extension ray leaving surface point p (geometric normal ng) in direction w.
inline Ray spawn_ray(const Vec3f& p, const Vec3f& ng, const Vec3f& w) {
  Ray r;
  r.o = is_black(ng) ? p : offset_ray_origin(p, face_forward(ng, w));
  r.d = w;
  r.tmin = 0;
  r.tmax = kInfinity;
  return r;
}

inline double remap0(float f) { return f != 0 ? double(f) : 1.0; }

}  // namespace bdpt

struct BDPTIntegrator::Workspace::Impl {
  std::vector<bdpt::Vertex> camera, light;
  // MIS scratch (one entry per vertex of the full path).
  std::vector<const bdpt::Vertex*> path;
  std::vector<float> pl, pc;
  std::vector<char> delta;
  std::vector<double> ratio;
};

namespace bdpt {

// The subpath walks, the connections and the MIS weights, sharing the read-only render context.
class PathBuilder {
 public:
  PathBuilder(const RenderContext& ctx, const CameraImportance& camera, MISHeuristic heuristic, PortalPmf portal_pmf,
              BDPTIntegrator::Workspace::Impl& ws, Sampler& sampler, RayCounters& counters)
      : ctx_(ctx), scene_(ctx.scene), camera_(camera), heuristic_(heuristic), portal_pmf_(portal_pmf), ws_(ws),
        sampler_(sampler), counters_(counters) {}

  // Camera subpath: the eye, then up to max_vertices surface vertices (pbrt-v4's GenerateCameraSubpath).
  void camera_subpath(const Ray& ray, const Hit& first_hit, int64_t max_vertices);

  // Light subpath: a point on a light chosen by sample_emitter, then up to max_vertices surface vertices
  // (pbrt-v4's GenerateLightSubpath). Leaves the subpath empty when no emission could be sampled.
  void light_subpath(int64_t max_vertices);

  // A light subpath from a light at infinity: the vertex at infinity, then the walk from the emitted
  // ray's first hit, whose throughput is Le / (pmf * the line's density): the line may come from the
  // disc beyond the scene or through any portal it crosses (sample_infinite_le; unbiased for the mix).
  // A ray from a portal that does not see the sky behind it carries nothing: the subpath ends.
  void infinite_light_subpath(const SampledLight& chosen, Vec2f u_pos, Vec2f u_dir, int64_t max_vertices);

  // The density of the line reaching x from a light at infinity along unit direction d (of the light's
  // travel), per unit area perpendicular to it and unit solid angle: the disc and every portal the line
  // crosses inwards before x (the caller knows the line reaches x from the sky unblocked).
  float line_density(uint32_t light, const Vec3f& x, const Vec3f& d) const {
    return infinite_ray_pdf(scene_, light, x, d, 0.0f, portal_pmf_);
  }

  bool is_delta_infinite(uint32_t light) const {
    const auto* sun = std::get_if<DistantLight>(&scene_.lights[light]);
    return sun && sun->delta();
  }

  // Sets the camera subpath's vertex at infinity (its last, when the path escaped) to light `light`.
  void set_infinite_end(uint32_t light) {
    Vertex& v = ws_.camera.back();
    v.light = light;
    v.delta_light = is_delta_infinite(light);
  }

  // Unweighted contribution of strategy (s, t) (pbrt-v4's ConnectBDPT before the MIS weight); the
  // sampled endpoint of s = 1 and t = 1 goes to `sampled`, the film position of t = 1 to `raster`.
  // Zero when the strategy does not apply to these subpaths or the connection is blocked.
  Vec3f connect(int s, int t, Vertex& sampled, Vec2f& raster);

  // The subpaths that strategy (s, n - s) would have sampled for the fixed full path `full` (x_0 ..
  // x_{n-1}, light to eye; x_0 a Light vertex with pdf_fwd = pmf_emitter * pdf_pos, the others surface
  // vertices with their BSDFs, x_{n-1} the eye), with the densities the walks set: pdf_fwd from the
  // subpath's predecessor, pdf_rev from the successor (random_walk's prev.pdf_rev), and the sampled
  // end point of s = 1 (the light sampler's point) or t = 1 (the eye). Then mis_weight(s, t).
  float fixed_path_weight(const std::vector<Vertex>& full, int s, Vertex& sampled);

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
  float mis_weight(int s, int t, const Vertex& sampled);

 private:
  // BSDF value at surface vertex v for light flowing between v's previous vertex and `next` (pbrt-v4's
  // Vertex::f), with the adjoint correction for importance transport.
  Vec3f f(const Vertex& v, const Vertex& next, TransportMode mode) const;

  // Area density at `next` of sampling it from `cur`, whose predecessor is `prev` (pbrt-v4's Vertex::PDF):
  // camera ray density at the eye, emission density at a light, BSDF density at a surface.
  float pdf(const Vertex& cur, const Vertex* prev, const Vertex& next) const;

  // Area density at `next` of the emission direction of light vertex (or emissive surface) `v`
  // (pbrt-v4's Vertex::PDFLight).
  float pdf_light(const Vertex& v, const Vertex& next) const;

  // Extends `path` from its last vertex along `ray` (pbrt-v4's RandomWalk): up to max_vertices surface
  // vertices, BSDF sampling, Russian roulette after the second vertex on the BSDF throughput. pdf_dir is
  // the solid-angle density of the first ray's direction. Sets pdf_fwd of each new vertex and pdf_rev
  // of its predecessor.
  void random_walk(Ray ray, const Hit* first_hit, Vec3f beta, float pdf_dir, int64_t max_vertices, TransportMode mode,
                   std::vector<Vertex>& path);

  const RenderContext& ctx_;
  const Scene& scene_;
  const CameraImportance& camera_;
  MISHeuristic heuristic_;
  PortalPmf portal_pmf_;  // how emission from lights at infinity chooses its portal (lights/emission.h)
  BDPTIntegrator::Workspace::Impl& ws_;
  Sampler& sampler_;
  RayCounters& counters_;
};

}  // namespace bdpt
}  // namespace candela
