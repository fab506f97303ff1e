#include "integrators/igi/vpl.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <queue>

#include "accel/accel.h"
#include "core/error.h"
#include "core/fpmode.h"
#include "core/sampling.h"
#include "integrators/integrator.h"
#include "lights/emission.h"
#include "lights/lightbvh.h"
#include "lights/lightsamplers.h"
#include "scene/interaction.h"

namespace candela {

Vec3f vpl_intensity(const Scene& scene, const Vpl& vpl, const Vec3f& w) {
  if (vpl.on_light()) {
    Vec3f I = light_le(scene, vpl.light, vpl.n, w);
    if (!is_black(vpl.n)) I *= std::max(0.0f, dot(vpl.n, w));  // area light: radiance x cosine x area (in alpha)
    return I * vpl.alpha * vpl.weight;
  }
  return vpl.bsdf->f(vpl.wi, w) * (absdot(vpl.ns, w) * vpl.weight) * vpl.alpha;
}

std::vector<uint32_t> LightClusters::cluster_of(size_t light_count) const {
  std::vector<uint32_t> of(light_count, 0xffffffffu);
  for (size_t c = 0; c < size(); ++c)
    for (uint32_t l : cluster(c)) of[l] = uint32_t(c);
  return of;
}

LightClusters per_light_clusters(size_t light_count) {
  LightClusters c;
  c.lights.resize(light_count);
  c.first.resize(light_count + 1);
  for (size_t i = 0; i < light_count; ++i) {
    c.lights[i] = uint32_t(i);
    c.first[i + 1] = uint32_t(i + 1);
  }
  return c;
}

LightClusters bvh_cut_clusters(const Scene& scene, size_t count) {
  const BVHLightSampler tree(scene);
  const auto nodes = tree.nodes();
  LightClusters out;
  std::vector<uint8_t> in_tree(scene.lights.size(), 0);
  if (!nodes.empty()) {
    // Split the node with the largest box first (index order breaks ties), until `count` nodes.
    auto extent = [&](uint32_t i) { return length(nodes[i].bounds.bounds.diagonal()); };
    auto cmp = [&](uint32_t a, uint32_t b) {
      float ea = extent(a), eb = extent(b);
      return ea != eb ? ea < eb : a > b;
    };
    std::priority_queue<uint32_t, std::vector<uint32_t>, decltype(cmp)> open(cmp);
    std::vector<uint32_t> done;
    open.push(0);
    while (!open.empty() && open.size() + done.size() < count) {
      uint32_t i = open.top();
      open.pop();
      if (nodes[i].is_leaf()) {
        done.push_back(i);
        continue;
      }
      open.push(i + 1);
      open.push(nodes[i].second_child());
    }
    while (!open.empty()) {
      done.push_back(open.top());
      open.pop();
    }
    std::sort(done.begin(), done.end());  // depth-first order: clusters in tree order
    for (uint32_t root : done) {
      std::vector<uint32_t> stack{root};
      while (!stack.empty()) {
        uint32_t i = stack.back();
        stack.pop_back();
        if (nodes[i].is_leaf()) {
          out.lights.push_back(nodes[i].light());
          in_tree[nodes[i].light()] = 1;
        } else {
          stack.push_back(nodes[i].second_child());
          stack.push_back(i + 1);
        }
      }
      out.first.push_back(uint32_t(out.lights.size()));
    }
  }
  for (uint32_t l = 0; l < scene.lights.size(); ++l)
    if (!in_tree[l]) {
      out.lights.push_back(l);
      out.first.push_back(uint32_t(out.lights.size()));
    }
  return out;
}

std::vector<uint32_t> error_diffused_counts(std::span<const double> p, uint32_t budget, double u) {
  std::vector<uint32_t> counts(p.size(), 0);
  double total = 0;
  for (double v : p) total += v > 0 ? v : 0.0;
  if (!(total > 0) || budget == 0) return counts;
  u = std::clamp(u, 0.0, std::nextafter(1.0, 0.0));
  double c = 0;
  int64_t prev = 0, assigned = 0;
  size_t last = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    if (!(p[i] > 0)) continue;
    c += double(budget) * p[i] / total;
    const int64_t cur = std::min<int64_t>(int64_t(std::floor(c + u)), budget);
    counts[i] = uint32_t(cur - prev);
    assigned += cur - prev;
    prev = cur;
    last = i;
  }
  // Rounding in the running sum may leave the total one short; the last light takes it.
  if (assigned < int64_t(budget)) counts[last] += uint32_t(int64_t(budget) - assigned);
  return counts;
}

std::vector<uint32_t> dithered_counts(std::span<const double> p, uint32_t budget, uint64_t seed,
                                      std::span<const uint32_t> previous, bool as_is) {
  const bool hysteresis = previous.size() == p.size();
  std::vector<uint32_t> counts(p.size(), 0);
  double total = 0;
  for (double v : p) total += v > 0 ? v : 0.0;
  if (!(total > 0) || budget == 0) return counts;
  if (as_is) total = 1;
  std::vector<double> x(p.size(), 0.0);
  for (size_t i = 0; i < p.size(); ++i)
    if (p[i] > 0) x[i] = double(budget) * p[i] / total;

  // Every light: dithered rounding from its own offset, floor(x + u). A light below one path then gets
  // its path with probability exactly x over the offset (its weight 1 / x needs that), and keeps or
  // loses it only when its own share crosses its own threshold 1 - u: the other lights' shares do not
  // move it, as the running sum of systematic sampling did (the corridor's flicker: 66 lights below
  // one path, 32 paths hopping between neighbours in the list at every change of the estimate).
  // Lights of one path or more also keep last frame's count while it is still within one of x
  // (hysteresis; any count of at least one is unbiased for them).
  // No count is moved to make the sum exact: the total is the budget in expectation, within a few paths
  // (about the square root of the lights below one path), and stays put while the shares do.
  for (size_t i = 0; i < p.size(); ++i) {
    if (!(x[i] > 0)) continue;
    const double u = double(hash_values(seed, 0xd17eull, i) >> 11) * 0x1p-53;
    counts[i] = uint32_t(std::floor(x[i] + u));
    if (hysteresis && x[i] >= 1 && previous[i] >= 1 && std::abs(double(previous[i]) - x[i]) < 1) counts[i] = previous[i];
  }
  return counts;
}

namespace {

Ray spawn(const Vec3f& p, const Vec3f& n, const Vec3f& d) {
  Ray r;
  r.o = is_black(n) ? p : offset_ray_origin(p, face_forward(n, d));
  r.d = d;
  return r;
}

// The bounces of a light path from its first ray: BSDF sampling, Russian roulette as the path tracer
// (after the first bounce, when the throughput has fallen below its value at the first hit); every
// non-specular hit leaves a VPL (`base` holds the path's fields). `beta` is the ray's throughput; for
// a light at infinity (inf) it is set at the first hit, where the ray's density is known.
uint64_t trace_bounces(const Scene& scene, const Accel& accel, Ray ray, Vec3f beta, const InfiniteLeSample* inf,
                       PortalPmf portal_pmf, uint32_t light, const Vpl& base, Sampler& rng, int max_depth,
                       std::vector<Vpl>& out) {
  float beta_start = max_component(beta);
  uint64_t rays = 0;
  for (int g = 1; g < max_depth; ++g) {
    ++rays;
    Hit hit = accel.intersect(ray);
    if (!hit.valid()) break;
    if (g == 1 && inf) {
      const float pdf = infinite_ray_pdf(scene, light, inf->o, inf->d, hit.t * length(ray.d), portal_pmf);
      if (!(pdf > 0)) break;
      beta = inf->Le / pdf;
      beta_start = max_component(beta);
    }
    SurfacePoint sp = surface_point(scene, hit.mesh, hit.triangle, hit.u, hit.v);
    const Vec3f wo = normalize(-ray.d);
    BSDF bsdf(scene, sp);
    if (!bsdf.is_specular()) {
      Vpl v = base;
      v.p = sp.p;
      v.n = sp.ng;
      v.ns = sp.ns;
      v.wi = wo;
      v.alpha = beta;
      v.generation = uint8_t(g);
      v.infinite = v.at_portal = false;
      v.bsdf = bsdf;
      out.push_back(std::move(v));
    }
    if (g + 1 >= max_depth) break;
    const Vec2f u_bsdf = rng.get2d();
    const float u_rr = rng.get1d();
    auto bs = bsdf.sample(wo, u_bsdf);
    if (!bs) break;
    beta *= bs->f * (absdot(bs->wi, sp.ns) / bs->pdf);
    const float rr = beta_start > 0 ? max_component(beta) / beta_start : 0.0f;
    if (g >= 2 && rr < 1) {
      const float q = std::max(0.0f, 1 - rr);
      if (u_rr < q) break;
      beta /= 1 - q;
    }
    if (is_black(beta) || !is_finite(beta)) break;
    ray = spawn(sp.p, sp.ng, bs->wi);
  }
  return rays;
}

// A light path from a light at infinity: its generation-0 VPL (a direction, or a point on a portal),
// then, when the ray from the disc or the portal enters the scene, its bounces.
uint64_t trace_infinite_vpl_path(const Scene& scene, const Accel& accel, uint32_t light, Vpl v0, PortalPmf portal_pmf,
                                 Sampler& rng, int max_depth, std::vector<Vpl>& out) {
  // Generation 0 (the direct light) from its own sample, then the path from another
  const Vec2f u_vpl = rng.get2d(), u_vpl_dir = rng.get2d(), u_pos = rng.get2d(), u_dir = rng.get2d();
  if (auto g0 = sample_infinite_vpl(scene, light, u_vpl, u_vpl_dir, portal_pmf)) {
    v0.infinite = true;
    v0.at_portal = g0->at_portal;
    v0.portal = g0->portal;
    v0.p = g0->p;
    v0.wi = g0->wi;
    v0.alpha = Vec3f(1.0f);
    out.push_back(v0);
  }
  auto s = sample_infinite_le(scene, light, u_pos, u_dir, portal_pmf);
  if (!s || max_depth < 2 || is_black(s->Le)) return 0;
  uint64_t rays = 0;
  const std::optional<Ray> ray = infinite_emission_ray(scene, accel, *s, rays);
  if (!ray) return rays;
  return rays + trace_bounces(scene, accel, *ray, Vec3f(0.0f), &*s, portal_pmf, light, v0, rng, max_depth, out);
}

// One light path: the VPLs it leaves, appended to `out`; returns the rays traced.
uint64_t trace_vpl_path(const Scene& scene, const Accel& accel, uint32_t light, float weight, uint32_t cluster,
                        uint32_t path, PortalPmf portal_pmf, Sampler& rng, int max_depth, std::vector<Vpl>& out) {
  Vpl v0;
  v0.weight = weight;
  v0.light = light;
  v0.cluster = cluster;
  v0.path = path;
  v0.generation = 0;
  if (is_infinite_light(scene.lights[light]))
    return trace_infinite_vpl_path(scene, accel, light, v0, portal_pmf, rng, max_depth, out);
  const Vec2f u_pos = rng.get2d(), u_dir = rng.get2d();
  auto les = sample_le(scene, light, u_pos, u_dir);
  if (!les) return 0;
  v0.p = les->o;
  v0.n = les->n_light;
  v0.alpha = Vec3f(1.0f / les->pdf_pos);
  out.push_back(v0);
  if (max_depth < 2) return 0;
  const float cos_light = les->delta_position ? 1.0f : absdot(les->n_light, les->d);
  const Vec3f beta = les->Le * (cos_light / (les->pdf_pos * les->pdf_dir));
  return trace_bounces(scene, accel, spawn(les->o, les->n_light, les->d), beta, nullptr, {}, light, v0, rng, max_depth, out);
}

}  // namespace

VplFrame generate_vpls(const Scene& scene, const Accel& accel, const LightClusters& clusters, std::span<const double> p,
                       const VplSettings& s, std::span<const double> within) {
  CANDELA_CHECK(p.size() == scene.lights.size());
  CANDELA_CHECK(within.empty() || within.size() == p.size());
  CANDELA_CHECK(s.sets >= 1);
  VplFrame frame;
  const size_t nc = clusters.size();
  frame.sets.resize(size_t(s.sets));
  frame.cluster_paths.assign(nc, 0);
  frame.light_paths.assign(scene.lights.size(), 0);
  frame.path_lights.resize(nc);
  frame.portal_pmf = s.portal_pmf;
  if (s.max_depth < 1 || s.paths == 0) return frame;

  // 1. Counts per cluster, by error diffusion over all interleave sets together.
  double total = 0;
  for (double v : p) total += v > 0 ? v : 0.0;
  if (!(total > 0)) return frame;
  if (s.p_as_is && s.counts == VplCounts::Dithered) total = 1;
  std::vector<double> pc(nc, 0.0);
  for (size_t c = 0; c < nc; ++c)
    for (uint32_t l : clusters.cluster(c)) pc[c] += p[l] > 0 ? p[l] / total : 0.0;
  const double u0 = double(hash_values(s.seed, 0xc0a7ull, s.refinement) >> 11) * 0x1p-53;
  frame.cluster_paths = s.counts == VplCounts::ErrorDiffusion ? error_diffused_counts(pc, s.paths, u0)
                                                              : dithered_counts(pc, s.paths, hash_values(s.seed, s.refinement),
                                                                                s.previous_counts, s.p_as_is);

  // 2. The paths, each from its own seed.
  struct PathKey {
    uint32_t cluster, index;
  };
  std::vector<PathKey> keys;
  keys.reserve(s.paths);
  for (size_t c = 0; c < nc; ++c)
    for (uint32_t k = 0; k < frame.cluster_paths[c]; ++k) keys.push_back({uint32_t(c), k});
  std::vector<std::vector<Vpl>> per_path(keys.size());
  std::vector<uint32_t> start_light(keys.size(), 0);
  std::vector<uint64_t> rays(keys.size(), 0);
  const double B = double(s.paths), K = double(s.sets);
  tbb::parallel_for(size_t(0), keys.size(), [&](size_t i) {
    enable_flush_to_zero();
    const uint32_t c = keys[i].cluster, k = keys[i].index;
    Sampler rng(hash_values(s.seed, 0x1671ull, c, k, s.refinement), 0, 0, 0);
    // The light inside the cluster, in proportion to `within` (or p), among the lights with p > 0
    const auto members = clusters.cluster(c);
    const float u_light = rng.get1d();
    auto wt = [&](uint32_t l) { return p[l] > 0 ? (within.empty() ? p[l] : std::max(within[l], 0.0)) : 0.0; };
    uint32_t light = members[0];
    double p_light = 1.0;  // P(light | cluster)
    if (members.size() > 1) {
      double sum = 0;
      for (uint32_t l : members) sum += wt(l);
      double target = double(u_light) * sum, acc = 0;
      for (uint32_t l : members) {
        if (!(wt(l) > 0)) continue;
        light = l;
        acc += wt(l);
        if (acc > target) break;
      }
      p_light = sum > 0 ? wt(light) / sum : 0.0;
    } else if (!(p[light] > 0)) {
      p_light = 0;
    }
    start_light[i] = light;
    if (!(p_light > 0)) return;
    const double ideal = B * pc[c];
    const double cluster_weight = ideal >= 1 ? K / double(frame.cluster_paths[c]) : K / ideal;
    const float weight = float(cluster_weight / p_light);
    rays[i] = trace_vpl_path(scene, accel, light, weight, c, k, s.portal_pmf, rng, s.max_depth, per_path[i]);
  });

  // 3. Into the interleave sets: path k of cluster c goes to set (h_c + k) mod K.
  for (size_t i = 0; i < keys.size(); ++i) {
    const uint32_t c = keys[i].cluster, k = keys[i].index;
    const size_t set = size_t((hash_values(s.seed, 0x5e75ull, c, s.refinement) + k) % uint64_t(s.sets));
    for (Vpl& v : per_path[i]) frame.sets[set].push_back(std::move(v));
    frame.vpl_count += per_path[i].size();
    frame.rays += rays[i] + 1;
    ++frame.light_paths[start_light[i]];
    frame.path_lights[c].push_back(start_light[i]);
  }
  return frame;
}

}  // namespace candela
