#include "integrators/igi/vpl_accept.h"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>

#include "accel/accel.h"
#include "core/fpmode.h"
#include "core/sampling.h"
#include "integrators/igi/igi.h"
#include "scene/interaction.h"

namespace candela {

std::vector<ViewPoint> view_points(const Scene& scene, const Accel& accel, const Camera& camera, int width, int height,
                                   int count, uint64_t seed, int max_depth) {
  std::vector<ViewPoint> out;
  if (count <= 0 || width <= 0 || height <= 0) return out;
  // A grid of about `count` cells of the film's aspect
  const int gx = std::max(1, int(std::lround(std::sqrt(double(count) * width / height))));
  const int gy = std::max(1, (count + gx - 1) / gx);
  out.reserve(size_t(gx * gy));
  for (int j = 0; j < gy; ++j)
    for (int i = 0; i < gx; ++i) {
      Sampler rng(hash_values(seed, 0x71e3ull, uint64_t(i), uint64_t(j)), 0, 0, 0);
      const Vec2f u = rng.get2d();
      Ray ray = camera.generate_ray((float(i) + u.x) * float(width) / float(gx), (float(j) + u.y) * float(height) / float(gy));
      Vec3f T(1.0f);
      for (int depth = 0; depth < max_depth; ++depth) {
        const Hit hit = accel.intersect(ray);
        if (!hit.valid()) break;
        SurfacePoint sp = surface_point(scene, hit.mesh, hit.triangle, hit.u, hit.v);
        const Vec3f wo = normalize(-ray.d);
        BSDF bsdf(scene, sp);
        if (bsdf.is_specular()) {
          if (!follow_mirror(bsdf, sp, wo, T, ray)) break;
          continue;
        }
        out.push_back(ViewPoint{sp.p, sp.ng, sp.ns, wo, T, depth, bsdf});
        break;
      }
    }
  return out;
}

double view_contribution(const Scene& scene, const Accel& accel, const std::vector<ViewPoint>& points, const Vpl& v,
                         float clamp_distance, int max_depth, uint64_t* shadow_rays) {
  const bool delta_light = v.on_light() && is_black(v.n);
  const float clamp2 = clamp_distance * clamp_distance;
  auto side = [](const Vec3f& p, const Vec3f& n) { return is_black(n) ? p : offset_ray_origin(p, n); };
  const Vec3f end_front = side(v.p, v.n), end_back = side(v.p, -v.n);
  RayPacket<16> packet;
  float contrib[16];
  bool blocked[16];
  int n = 0;
  double sum = 0;
  auto flush = [&] {
    accel.occluded<16>(packet, blocked);
    if (shadow_rays) *shadow_rays += uint64_t(n);
    for (int i = 0; i < n; ++i)
      if (!blocked[i]) sum += double(contrib[i]);
    for (int i = 0; i < 16; ++i) packet.active[i] = false;
    n = 0;
  };
  for (const ViewPoint& q : points) {
    if (q.depth + int(v.generation) + 1 > max_depth) continue;
    const Vec3f d = v.p - q.p;
    const float d2 = length_squared(d);
    if (!(d2 > 0)) continue;
    const Vec3f wi = d / std::sqrt(d2);
    const Vec3f f = q.bsdf->f(q.wo, wi) * absdot(wi, q.ns);
    if (is_black(f)) continue;
    const Vec3f I = vpl_intensity(scene, v, -wi);
    if (is_black(I)) continue;
    const float c = luminance(q.throughput * f * I) / (delta_light ? d2 : std::max(d2, clamp2));
    if (!(c > 0) || !std::isfinite(c)) continue;
    Ray& r = packet.rays[n];
    r.o = offset_ray_origin(q.p, face_forward(q.ng, d));
    r.d = (dot(v.n, -d) < 0 ? end_back : end_front) - r.o;
    r.tmin = 0.0f;
    r.tmax = 1.0f - 1e-4f;
    packet.active[n] = true;
    contrib[n] = c;
    if (++n == 16) flush();
  }
  if (n > 0) flush();
  return sum;
}

namespace {

// The chances a_k = clamp(phi_k / phi*, a_min, 1) of VPLs that add phi_k to the view, phi* such that
// they sum to `target` (bisection on its logarithm). The sum falls as phi* grows, from the number of
// VPLs any view point sees (plus a_min for each of the others) to a_min times the count at top / a_min.
// A held phi* (> 0) is kept while its sum stays within `hold` of the target. Returns the phi* used.
double acceptance(const std::vector<double>& phi, double target, double amin, double held, double hold,
                  std::vector<double>& a) {
  a.assign(phi.size(), 1.0);
  double top = 0;
  for (double x : phi) top = std::max(top, x);
  if (!(top > 0)) {
    for (double& x : a) x = std::clamp(target / double(phi.size()), amin, 1.0);  // none seen: all alike
    return 0;
  }
  auto expected = [&](double t) {
    double e = 0;
    for (double x : phi) e += std::clamp(x / t, amin, 1.0);
    return e;
  };
  if (held > 0 && std::abs(expected(held) - target) <= hold * target) {
    for (size_t k = 0; k < phi.size(); ++k) a[k] = std::clamp(phi[k] / held, amin, 1.0);
    return held;
  }
  double lo = top, hi = top / amin;
  if (expected(hi) < target) {
    for (int it = 0; it < 40 && expected(lo) < target; ++it) lo *= 1e-3;
    for (int it = 0; it < 60 && expected(lo) >= target; ++it) {
      const double mid = std::sqrt(lo * hi);
      (expected(mid) > target ? lo : hi) = mid;
    }
    if (expected(lo) < target) hi = lo;  // (fewer seen than the target: all of them kept)
  }
  for (size_t k = 0; k < phi.size(); ++k) a[k] = std::clamp(phi[k] / hi, amin, 1.0);
  return hi;
}

}  // namespace

AcceptStats accept_vpls(const Scene& scene, const Accel& accel, const std::vector<ViewPoint>& points, VplFrame& frame,
                        const AcceptSettings& s) {
  AcceptStats st;
  // (the direct budget's light VPLs, VplSettings::direct, were not multiplied by k: kept as they are)
  st.candidates = frame.vpl_count;
  for (const auto& list : frame.sets)
    for (const Vpl& v : list) st.candidates -= v.direct ? 1 : 0;
  const uint32_t k_paths = std::max(1u, s.paths_per_path);
  // The VPLs on lights and surfaces, measured at the view's points (one task per VPL: the sums are deterministic)
  std::vector<const Vpl*> measured;
  for (const auto& list : frame.sets)
    for (const Vpl& v : list)
      if (!v.infinite && !v.direct) measured.push_back(&v);
  std::vector<double> phi(measured.size(), 0.0);
  std::vector<uint64_t> rays(measured.size(), 0);
  if (!points.empty())
    tbb::parallel_for(size_t(0), measured.size(), [&](size_t k) {
      enable_flush_to_zero();
      phi[k] = view_contribution(scene, accel, points, *measured[k], s.clamp_distance, s.max_depth, &rays[k]);
    });
  for (uint64_t r : rays) st.shadow_rays += r;
  const double amin = std::clamp(s.min_accept, 1e-6, 1.0) / double(k_paths);  // (a_min / k: see AcceptSettings)
  // phi* held while the kept count it gives stays within 10% of the target: one more light's paths then
  // change no other VPL's chance (solving it afresh moved every chance a little, and at a still office
  // a light that became active flipped VPLs all over the frame: 0.7% flicker against 0.0%)
  std::vector<double> a(measured.size(), 1.0 / double(k_paths));
  if (!points.empty())
    st.threshold = acceptance(phi, double(measured.size()) / double(k_paths), amin, s.held_threshold, 0.1, a);
  // Keep or drop, in place: a VPL on its own number u < a. The sun's and the sky's first VPLs (a
  // direction, or a point on a portal) are not measured: path i's is kept when (i + j) mod k = 0, j
  // hashed from the cluster, each with chance 1/k (weight times k), exactly one of the k paths of a
  // whole path, the same one every frame.
  size_t b = 0;
  frame.vpl_count = 0;
  for (auto& list : frame.sets) {
    size_t w = 0;
    for (size_t i = 0; i < list.size(); ++i) {
      Vpl& v = list[i];
      bool keep = true;  // (the direct budget's)
      if (v.direct) {
        // kept
      } else if (v.infinite) {
        const uint64_t j = hash_values(s.seed, 0xacc0ull, s.refinement, v.cluster) % k_paths;
        keep = (uint64_t(v.path) + j) % k_paths == 0;
        if (keep) v.weight *= float(k_paths);
      } else {
        const double u =
            double(hash_values(s.seed, 0xacc7ull, s.refinement, v.cluster, v.path, v.generation) >> 11) * 0x1p-53;
        keep = u < a[b];
        if (keep) v.weight = float(double(v.weight) / a[b]);
        ++b;
      }
      if (!keep) continue;
      if (w != i) list[w] = std::move(v);
      ++w;
    }
    list.erase(list.begin() + std::ptrdiff_t(w), list.end());
    frame.vpl_count += list.size();
  }
  st.kept = frame.vpl_count;
  return st;
}

}  // namespace candela
