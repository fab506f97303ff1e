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

// A light's generation-0 VPL from u1, u2 into v (a direction or a portal point for a light at
// infinity, a point on the light otherwise); false when the light gives none there.
bool light_vpl(const Scene& scene, uint32_t light, Vec2f u1, Vec2f u2, PortalPmf portal_pmf, Vpl& v) {
  if (is_infinite_light(scene.lights[light])) {
    auto g0 = sample_infinite_vpl(scene, light, u1, u2, portal_pmf);
    if (!g0) return false;
    v.infinite = true;
    v.at_portal = g0->at_portal;
    v.portal = g0->portal;
    v.p = g0->p;
    v.wi = g0->wi;
    v.alpha = Vec3f(1.0f);
    return true;
  }
  auto les = sample_le(scene, light, u1, u2);
  if (!les) return false;
  v.p = les->o;
  v.n = les->n_light;
  v.alpha = Vec3f(1.0f / les->pdf_pos);
  return true;
}

// A light path from a light at infinity: its generation-0 VPL (a direction, or a point on a portal;
// left out when `emit_light` is false), then, when the ray from the disc or the portal enters the
// scene, its bounces.
uint64_t trace_infinite_vpl_path(const Scene& scene, const Accel& accel, uint32_t light, Vpl v0, PortalPmf portal_pmf,
                                 Sampler& rng, int max_depth, bool emit_light, std::vector<Vpl>& out) {
  // Generation 0 (the direct light) from its own sample, then the path from another
  const Vec2f u_vpl = rng.get2d(), u_vpl_dir = rng.get2d(), u_pos = rng.get2d(), u_dir = rng.get2d();
  Vpl g0 = v0;
  if (emit_light && light_vpl(scene, light, u_vpl, u_vpl_dir, portal_pmf, g0)) out.push_back(g0);
  auto s = sample_infinite_le(scene, light, u_pos, u_dir, portal_pmf);
  if (!s || max_depth < 2 || is_black(s->Le)) return 0;
  uint64_t rays = 0;
  const std::optional<Ray> ray = infinite_emission_ray(scene, accel, *s, rays);
  if (!ray) return rays;
  return rays + trace_bounces(scene, accel, *ray, Vec3f(0.0f), &*s, portal_pmf, light, v0, rng, max_depth, out);
}

// One light path: the VPLs it leaves (its light's own one only when `emit_light`), appended to `out`;
// returns the rays traced.
uint64_t trace_vpl_path(const Scene& scene, const Accel& accel, uint32_t light, float weight, uint32_t cluster,
                        uint32_t path, PortalPmf portal_pmf, Sampler& rng, int max_depth, bool emit_light,
                        std::vector<Vpl>& out) {
  Vpl v0;
  v0.weight = weight;
  v0.light = light;
  v0.cluster = cluster;
  v0.path = path;
  v0.generation = 0;
  if (is_infinite_light(scene.lights[light]))
    return trace_infinite_vpl_path(scene, accel, light, v0, portal_pmf, rng, max_depth, emit_light, out);
  const Vec2f u_pos = rng.get2d(), u_dir = rng.get2d();
  auto les = sample_le(scene, light, u_pos, u_dir);
  if (!les) return 0;
  v0.p = les->o;
  v0.n = les->n_light;
  v0.alpha = Vec3f(1.0f / les->pdf_pos);
  if (emit_light) out.push_back(v0);
  if (max_depth < 2) return 0;
  const float cos_light = les->delta_position ? 1.0f : absdot(les->n_light, les->d);
  const Vec3f beta = les->Le * (cos_light / (les->pdf_pos * les->pdf_dir));
  return trace_bounces(scene, accel, spawn(les->o, les->n_light, les->d), beta, nullptr, {}, light, v0, rng, max_depth, out);
}

// The light inside cluster `members` (of more than one), drawn from u in proportion to wt among the
// lights with wt > 0, and its probability there (0: none has any).
template <class Weight>
std::pair<uint32_t, double> pick_in_cluster(std::span<const uint32_t> members, float u, const Weight& wt) {
  uint32_t light = members[0];
  double sum = 0;
  for (uint32_t l : members) sum += wt(l);
  double target = double(u) * sum, acc = 0;
  for (uint32_t l : members) {
    if (!(wt(l) > 0)) continue;
    light = l;
    acc += wt(l);
    if (acc > target) break;
  }
  return {light, sum > 0 ? wt(light) / sum : 0.0};
}

}  // namespace

VplFrame generate_vpls(const Scene& scene, const Accel& accel, const LightClusters& clusters, std::span<const double> p,
                       const VplSettings& s, std::span<const double> within) {
  CANDELA_CHECK(p.size() == scene.lights.size());
  CANDELA_CHECK(within.empty() || within.size() == p.size());
  CANDELA_CHECK(s.sets >= 1);
  const bool direct = s.direct > 0;
  CANDELA_CHECK(!direct || s.direct_p.size() == p.size());
  VplFrame frame;
  const size_t nc = clusters.size();
  frame.sets.resize(size_t(s.sets));
  frame.cluster_paths.assign(nc, 0);
  frame.light_paths.assign(scene.lights.size(), 0);
  frame.path_lights.resize(nc);
  frame.portal_pmf = s.portal_pmf;
  if (direct) {
    frame.cluster_direct.assign(nc, 0);
    frame.light_direct.assign(scene.lights.size(), 0);
  }
  if (s.max_depth < 1) return frame;

  // 1. Counts per cluster over all interleave sets together (pc: the clusters' shares)
  auto deal = [&](std::span<const double> w, uint32_t budget, std::span<const uint32_t> previous, uint64_t salt,
                  std::vector<double>& pc) {
    pc.assign(nc, 0.0);
    double total = 0;
    for (double v : w) total += v > 0 ? v : 0.0;
    if (!(total > 0) || budget == 0) return std::vector<uint32_t>(nc, 0);
    if (s.p_as_is && s.counts == VplCounts::Dithered) total = 1;
    for (size_t c = 0; c < nc; ++c)
      for (uint32_t l : clusters.cluster(c)) pc[c] += w[l] > 0 ? w[l] / total : 0.0;
    const double u0 = double(hash_values(s.seed, 0xc0a7ull ^ salt, s.refinement) >> 11) * 0x1p-53;
    return s.counts == VplCounts::ErrorDiffusion
               ? error_diffused_counts(pc, budget, u0)
               : dithered_counts(pc, budget, hash_values(s.seed, s.refinement) ^ salt, previous, s.p_as_is);
  };
  std::vector<double> pc, pd;
  const uint32_t copies = std::max(1u, s.copies);
  std::vector<uint32_t> previous(s.previous_counts.begin(), s.previous_counts.end());
  for (uint32_t& n : previous) n /= copies;
  frame.cluster_paths = deal(p, s.paths, previous, 0, pc);
  for (uint32_t& n : frame.cluster_paths) n *= copies;
  if (direct) frame.cluster_direct = deal(s.direct_p, s.direct, s.direct_previous_counts, 0xd1ec7ull, pd);

  // 2. The paths, then the direct budget's light VPLs, each from its own seed.
  struct Key {
    uint32_t cluster, index;
    bool direct;
  };
  std::vector<Key> keys;
  for (size_t c = 0; c < nc; ++c)
    for (uint32_t k = 0; k < frame.cluster_paths[c]; ++k) keys.push_back({uint32_t(c), k, false});
  if (direct)
    for (size_t c = 0; c < nc; ++c)
      for (uint32_t k = 0; k < frame.cluster_direct[c]; ++k) keys.push_back({uint32_t(c), k, true});
  std::vector<std::vector<Vpl>> per_key(keys.size());
  std::vector<uint32_t> start_light(keys.size(), 0);
  std::vector<uint64_t> rays(keys.size(), 0);
  const double K = double(s.sets);
  tbb::parallel_for(size_t(0), keys.size(), [&](size_t i) {
    enable_flush_to_zero();
    const Key key = keys[i];
    const uint32_t c = key.cluster, k = key.index;
    const std::span<const double> w = key.direct ? s.direct_p : p;
    Sampler rng(key.direct ? hash_values(s.seed, 0xd1ecull, c, k, s.refinement) : hash_values(s.seed, 0x1671ull, c, k, s.refinement),
                0, 0, 0);
    // The light inside the cluster, in proportion to `within` (or the share), among the lights with a share
    const float u_light = rng.get1d();
    const auto members = clusters.cluster(c);
    const auto [light, p_light] =
        members.size() == 1 ? std::pair<uint32_t, double>{members[0], w[members[0]] > 0 ? 1.0 : 0.0}
                            : pick_in_cluster(members, u_light, [&](uint32_t l) {
                                return w[l] > 0 ? (within.empty() ? w[l] : std::max(within[l], 0.0)) : 0.0;
                              });
    start_light[i] = light;
    if (!(p_light > 0)) return;
    // (n / m: the paths traced over their copies, the count dealt)
    const double B = double(key.direct ? s.direct : s.paths), ideal = B * (key.direct ? pd : pc)[c];
    const double m = key.direct ? 1.0 : double(copies);
    const uint32_t n = (key.direct ? frame.cluster_direct : frame.cluster_paths)[c];
    const float weight = float((ideal >= 1 ? K / double(n) : K / (ideal * m)) / p_light);
    if (!key.direct) {
      rays[i] = trace_vpl_path(scene, accel, light, weight, c, k, s.portal_pmf, rng, s.max_depth, !direct, per_key[i]);
      return;
    }
    Vpl v;
    v.weight = weight;
    v.light = light;
    v.cluster = c;
    v.path = k;
    v.direct = true;
    const Vec2f u1 = rng.get2d(), u2 = rng.get2d();
    if (light_vpl(scene, light, u1, u2, s.portal_pmf, v)) per_key[i].push_back(v);
  });

  // 3. Into the interleave sets: path k of cluster c goes to set (h_c + k) mod K, its light VPL k to
  // (h'_c + k) mod K.
  for (size_t i = 0; i < keys.size(); ++i) {
    const Key key = keys[i];
    const uint32_t c = key.cluster, k = key.index;
    const uint64_t h = hash_values(s.seed, key.direct ? 0x5e76ull : 0x5e75ull, c, s.refinement);
    const size_t set = size_t((h + k) % uint64_t(s.sets));
    for (Vpl& v : per_key[i]) frame.sets[set].push_back(std::move(v));
    frame.vpl_count += per_key[i].size();
    if (key.direct) {
      ++frame.light_direct[start_light[i]];
      continue;
    }
    frame.rays += rays[i] + 1;
    ++frame.light_paths[start_light[i]];
    frame.path_lights[c].push_back(start_light[i]);
  }
  return frame;
}

}  // namespace candela
