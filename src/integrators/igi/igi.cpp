#include "integrators/igi/igi.h"

#include <chrono>
#include <cmath>
#include <optional>

#include "core/sampling.h"
#include "integrators/path/path.h"
#include "lights/emission.h"
#include "lights/lights.h"
#include "materials/bsdf.h"
#include "scene/interaction.h"

namespace candela {

void GBuffer::resize(const TileRect& window) {
  x0 = window.x0;
  y0 = window.y0;
  width = window.width();
  height = window.height();
  const size_t n = size_t(width) * size_t(height);
  depth.assign(n, kInfinity);
  position.assign(n, Vec3f(0.0f));
  normal.assign(n, Vec3f(0.0f));
  material.assign(n, kInvalidId);
  albedo.assign(n, Vec3f(0.0f));
  irradiance.assign(n, Vec3f(0.0f));
  emission.assign(n, Vec3f(0.0f));
}

namespace {

// A pixel's shading point: the first non-specular surface along its camera ray (after mirrors).
struct ShadePoint {
  size_t pixel;
  Vec3f p, ng, ns, wo;
  Vec3f throughput;  // of the mirror chain before it
  int depth;         // mirror bounces before it
  std::optional<BSDF> bsdf;
  Vec3f L;           // VPL light gathered
  Vec3f o_front, o_back;  // shadow rays' origins, offset to either side (segment_ray's, computed once)

  // Where a shadow ray in direction d starts (offset_ray_origin(p, face_forward(ng, d)), as segment_ray)
  const Vec3f& origin_towards(const Vec3f& d) const { return dot(ng, d) < 0 ? o_back : o_front; }
};

// Either side's offset of a point with normal n (the point itself without a normal).
Vec3f offset_side(const Vec3f& p, const Vec3f& n) { return is_black(n) ? p : offset_ray_origin(p, n); }

bool in_estimate_subset(uint64_t seed, int x, int y, double fraction) {
  if (fraction >= 1) return true;
  return double(hash_values(seed, x, y, 0x5e7ull) >> 11) * 0x1p-53 < fraction;
}

Vec3f demodulate(const Vec3f& L, const Vec3f& albedo) {
  return {albedo.x > 0 ? L.x / albedo.x : 0.0f, albedo.y > 0 ? L.y / albedo.y : 0.0f,
          albedo.z > 0 ? L.z / albedo.z : 0.0f};
}

// The pixel's G-buffer and shading point: follows its camera ray cs through mirrors (tracing the
// reflected ray) to the first non-specular surface, adding the emission seen on the way, and adds that
// surface, when there is one, to `points` and its index to its interleave set's list in by_set.
inline void trace_to_shade_point(const RenderContext& ctx, const IgiShadeSettings& s, const CameraSample& cs,
                                 GBuffer& gb, std::vector<ShadePoint>& points,
                                 std::vector<std::vector<uint32_t>>& by_set, RayCounters& counters) {
  const Scene& scene = ctx.scene;
  const size_t idx = gb.index(cs.x, cs.y);
  gb.depth[idx] = kInfinity;
  gb.normal[idx] = Vec3f(0.0f);
  gb.material[idx] = kInvalidId;
  gb.albedo[idx] = Vec3f(0.0f);
  gb.irradiance[idx] = Vec3f(0.0f);
  Vec3f emission(0.0f);
  Ray ray = cs.ray;
  Hit hit = cs.hit;
  Vec3f T(1.0f);
  float dist = 0;
  for (int depth = 0;; ++depth) {
    if (!hit.valid()) {
      // The sky and the sun seen directly or through mirrors
      const Vec3f w = normalize(ray.d);
      for (uint32_t l : scene.infinite_lights) emission += T * infinite_le(scene, l, w);
      break;
    }
    dist += hit.t * length(ray.d);
    SurfacePoint sp = surface_point(scene, hit.mesh, hit.triangle, hit.u, hit.v);
    const Vec3f wo = normalize(-ray.d);
    if (sp.is_emitter()) emission += T * area_emission(scene, sp.light, sp.ng, wo);
    if (depth >= s.max_depth) break;
    BSDF bsdf(scene, sp);
    if (bsdf.is_specular()) {
      // Mirrors: follow the reflected ray
      if (!follow_mirror(bsdf, sp, wo, T, ray)) break;
      ++counters.bounce_rays;
      hit = ctx.accel.intersect(ray);
      continue;
    }
    gb.depth[idx] = dist;
    gb.position[idx] = sp.p;
    gb.normal[idx] = sp.ns;
    gb.material[idx] = sp.material;
    gb.albedo[idx] = T * bsdf.color();
    const int set = interleave_set(cs.x, cs.y, s.interleave, s.set_offset);
    by_set[size_t(set)].push_back(uint32_t(points.size()));
    points.push_back(ShadePoint{idx, sp.p, sp.ng, sp.ns, wo, T, depth, bsdf, Vec3f(0.0f), offset_side(sp.p, sp.ng),
                                offset_side(sp.p, -sp.ng)});
    break;
  }
  gb.emission[idx] = is_finite(emission) ? emission : Vec3f(0.0f);
}

// A generation-0 VPL of a light at infinity, at the points of its set: the direction towards the
// light (its own, or through its portal point from the portal's inner side), the radiance along it
// over the density of the two strategies at that point (emission.h: infinite_le_pdf_at; a delta
// sun's weight is 1), a shadow ray that must leave the scene.
template <typename Flush>
inline void add_infinite_vpl(const RenderContext& ctx, const Vpl& v, PortalPmf portal_pmf, const IgiShadeSettings& s,
                             const std::vector<uint32_t>& list, std::vector<ShadePoint>& points, RayPacket<16>& packet,
                             Vec3f* contrib, uint32_t* owner, int& n, Flush& flush, RayCounters& counters) {
  const Scene& scene = ctx.scene;
  const auto* sun = std::get_if<DistantLight>(&scene.lights[v.light]);
  const bool delta = sun && sun->delta();
  // An environment's weight sums over the portals each point's direction crosses: the portals this
  // set's points can cross at all, found once (the same weights bit for bit, without the others)
  thread_local std::vector<uint32_t> portals;
  const bool culled = !sun && !scene.portals.empty();
  if (culled) {
    Vec3f lo(kInfinity), hi(-kInfinity);
    for (uint32_t pi : list) lo = vmin(lo, points[pi].p), hi = vmax(hi, points[pi].p);
    portal_candidates(scene, lo, hi, v.at_portal, v.p, v.wi, portals);
  }
  for (uint32_t pi : list) {
    const ShadePoint& sp = points[pi];
    if (sp.depth + 1 > s.max_depth) continue;
    Vec3f wi = v.wi;
    if (v.at_portal) {
      const Vec3f d = v.p - sp.p;
      const float len = length(d);
      if (!(len > 0)) continue;
      wi = d / len;
      if (!(dot(wi, scene.portals[v.portal].n) < 0)) continue;  // seen from the portal's outer side
    }
    const Vec3f f = sp.bsdf->f(sp.wo, wi) * absdot(wi, sp.ns);
    if (is_black(f)) continue;
    Vec3f L;
    if (delta) {
      L = sun->irradiance;
    } else {
      const float pdf = culled ? infinite_le_pdf_at(scene, v.light, sp.p, wi, portal_pmf, portals)
                               : infinite_le_pdf_at(scene, v.light, sp.p, wi, portal_pmf);
      if (!(pdf > 0)) continue;
      L = infinite_le(scene, v.light, wi) / pdf;
    }
    const Vec3f c = sp.throughput * f * L * v.weight;
    if (is_black(c)) continue;
    if (!is_finite(c)) {
      ++counters.nonfinite;
      continue;
    }
    Ray r;
    r.o = sp.origin_towards(wi);
    r.d = wi;
    packet.rays[n] = r;
    packet.active[n] = true;
    contrib[n] = c;
    owner[n] = pi;
    if (++n == 16) flush();
  }
  if (n > 0) flush();
}

// The VPL light of every shading point, into its L: for each set, each of its VPLs, shadow rays from
// the set's pixels (by_set) in packets of 16.
inline void add_vpl_light(const RenderContext& ctx, const VplFrame& vpls, const IgiShadeSettings& s,
                          const std::vector<std::vector<uint32_t>>& by_set, std::vector<ShadePoint>& points,
                          RayCounters& counters) {
  const int K = s.interleave;
  const float clamp2 = s.clamp_distance * s.clamp_distance;
  RayPacket<16> packet;
  Vec3f contrib[16];
  uint32_t owner[16];
  bool blocked[16];
  int n = 0;
  auto flush = [&] {
    ctx.accel.occluded<16>(packet, blocked);
    counters.shadow_rays += uint64_t(n);
    for (int i = 0; i < n; ++i)
      if (!blocked[i]) points[owner[i]].L += contrib[i];
    for (int i = 0; i < 16; ++i) packet.active[i] = false;
    n = 0;
  };
  for (int set = 0; set < K * K; ++set) {
    const auto& list = by_set[size_t(set)];
    if (list.empty() || size_t(set) >= vpls.sets.size()) continue;
    for (const Vpl& v : vpls.sets[size_t(set)]) {
      if (v.infinite) {
        add_infinite_vpl(ctx, v, vpls.portal_pmf, s, list, points, packet, contrib, owner, n, flush, counters);
        continue;
      }
      const bool delta_light = v.on_light() && is_black(v.n);
      // The shadow rays' ends, offset to either side of the VPL once (segment_ray's ends)
      const Vec3f end_front = offset_side(v.p, v.n), end_back = offset_side(v.p, -v.n);
      for (uint32_t pi : list) {
        const ShadePoint& sp = points[pi];
        if (sp.depth + int(v.generation) + 1 > s.max_depth) continue;
        const Vec3f d = v.p - sp.p;
        const float d2 = length_squared(d);
        if (!(d2 > 0)) continue;
        const Vec3f wi = d / std::sqrt(d2);
        const Vec3f f = sp.bsdf->f(sp.wo, wi) * absdot(wi, sp.ns);
        if (is_black(f)) continue;
        const Vec3f I = vpl_intensity(ctx.scene, v, -wi);
        if (is_black(I)) continue;
        // The 1/d^2 singularity of VPLs: clamped below (not for point and spot lights, whose 1/d^2 is real)
        const float denom = delta_light ? d2 : std::max(d2, clamp2);
        const Vec3f c = sp.throughput * f * I / denom;
        if (!is_finite(c)) {
          ++counters.nonfinite;
          continue;
        }
        // segment_ray(sp.p, sp.ng, v.p, v.n) with both offsets precomputed: the same ray, bit for bit
        Ray& r = packet.rays[n];
        r.o = sp.origin_towards(d);
        r.d = (dot(v.n, -d) < 0 ? end_back : end_front) - r.o;
        r.tmin = 0.0f;
        r.tmax = 1.0f - 1e-4f;
        packet.active[n] = true;
        contrib[n] = c;
        owner[n] = pi;
        if (++n == 16) flush();
      }
      if (n > 0) flush();
    }
  }
}

}  // namespace

void igi_shade_tile(const RenderContext& ctx, const VplFrame& vpls, const IgiShadeSettings& s, const TileRect& tile,
                    GBuffer& gb, const RenderContext* est_ctx, TileCredit* credit, RayCounters& counters,
                    RayCounters& est_counters, double& est_seconds) {
  const int K = s.interleave;
  thread_local std::vector<ShadePoint> points;
  thread_local std::vector<std::vector<uint32_t>> by_set;
  points.clear();
  by_set.resize(size_t(K * K));
  for (auto& l : by_set) l.clear();
  std::optional<PathIntegrator> est_path;
  if (est_ctx && credit && s.estimate_fraction > 0) est_path.emplace(*est_ctx);

  // Camera rays (packets), mirror chains, G-buffer
  for_each_camera_ray(ctx, tile, s.sample_index, [&](const CameraSample& cs) {
    ++counters.camera_rays;
    ++counters.samples;
    // The estimate, from the same primary hit (Wald et al. 2003, sec. 5.3: no extra camera rays)
    const TileRect& et = s.estimate_tile;
    const bool in_tile = cs.x >= et.x0 && cs.x < et.x1 && cs.y >= et.y0 && cs.y < et.y1;
    if (est_path && in_tile && in_estimate_subset(s.estimate_seed, cs.x, cs.y, s.estimate_fraction)) {
      const auto t0 = std::chrono::steady_clock::now();
      Sampler sampler(s.estimate_seed, uint32_t(cs.x), uint32_t(cs.y), 0, 1);
      credit->add_path();
      ++est_counters.samples;
      est_path->li(cs.ray, cs.hit, sampler, est_counters, credit);
      est_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    trace_to_shade_point(ctx, s, cs, gb, points, by_set, counters);
  });

  // VPL light: for each set, each of its VPLs, shadow rays from the set's pixels in packets of 16
  add_vpl_light(ctx, vpls, s, by_set, points, counters);
  for (const ShadePoint& sp : points) gb.irradiance[sp.pixel] = demodulate(sp.L, gb.albedo[sp.pixel]);
}

TileRect filter_apron(const TileRect& t, int n, int width, int height) {
  const int r = n / 2;
  return TileRect{std::max(0, t.x0 - r), std::max(0, t.y0 - r), std::min(width, t.x1 + r), std::min(height, t.y1 + r)};
}

void discontinuity_filter(const GBuffer& gb, const FilterSettings& fs, const TileRect& rect, Image& out, FilterExtras* extras) {
  const int r = fs.n / 2;
  const int bx0 = gb.x0, by0 = gb.y0, bx1 = gb.x0 + gb.width - 1, by1 = gb.y0 + gb.height - 1;
  for (int y = rect.y0; y < rect.y1; ++y)
    for (int x = rect.x0; x < rect.x1; ++x) {
      const size_t i = gb.index(x, y);
      const size_t o = size_t(y) * size_t(out.width) + size_t(x);
      if (gb.material[i] == kInvalidId) {
        out.at(x, y) = gb.emission[i];
        if (extras) extras->mean[o] = extras->lo[o] = extras->hi[o] = Vec3f(0.0f);
        continue;
      }
      Vec3f sum(0.0f), lo(kInfinity), hi(-kInfinity);
      int count = 0;
      for (int yy = std::max(by0, y - r); yy <= std::min(by1, y + r); ++yy)
        for (int xx = std::max(bx0, x - r); xx <= std::min(bx1, x + r); ++xx) {
          const size_t j = gb.index(xx, yy);
          if (gb.material[j] != gb.material[i]) continue;
          if (dot(gb.normal[j], gb.normal[i]) < fs.normal_cos) continue;
          const bool near_depth =
              std::abs(gb.depth[j] - gb.depth[i]) <= fs.depth_tolerance * std::max(gb.depth[i], gb.depth[j]);
          if (!near_depth &&
              std::abs(dot(gb.normal[i], gb.position[j] - gb.position[i])) > fs.plane_tolerance * gb.depth[i])
            continue;
          sum += gb.irradiance[j];
          lo = vmin(lo, gb.irradiance[j]);
          hi = vmax(hi, gb.irradiance[j]);
          ++count;
        }
      const Vec3f mean = sum / float(count);
      out.at(x, y) = gb.emission[i] + gb.albedo[i] * mean;
      if (extras) {
        extras->mean[o] = mean;
        extras->lo[o] = lo;
        extras->hi[o] = hi;
      }
    }
}

}  // namespace candela
