#include "integrators/bdpt/path_builder.h"

#include <algorithm>

namespace candela::bdpt {

void PathBuilder::camera_subpath(const Ray& ray, const Hit& first_hit, int64_t max_vertices) {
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

void PathBuilder::light_subpath(int64_t max_vertices) {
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
  if (is_infinite_light(scene_.lights[chosen->light])) return infinite_light_subpath(*chosen, u_pos, u_dir, max_vertices);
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

void PathBuilder::infinite_light_subpath(const SampledLight& chosen, Vec2f u_pos, Vec2f u_dir, int64_t max_vertices) {
  std::vector<Vertex>& path = ws_.light;
  auto les = sample_infinite_le(scene_, chosen.light, u_pos, u_dir, portal_pmf_);
  if (!les || is_black(les->Le)) return;
  const std::optional<Ray> emitted = infinite_emission_ray(scene_, ctx_.accel, *les, counters_.shadow_rays);
  if (!emitted) return;
  const Ray& ray = *emitted;
  Vertex v;
  v.type = VertexType::Light;
  v.infinite = true;
  v.dir = les->wi;
  v.p = les->o;
  v.light = chosen.light;
  v.delta_light = is_delta_infinite(chosen.light);
  v.pdf_fwd = chosen.pmf;
  v.beta = les->Le / chosen.pmf;
  path.push_back(v);
  if (max_vertices <= 0) return;
  ++counters_.bounce_rays;
  const Hit hit = ctx_.accel.intersect(ray);
  if (!hit.valid()) return;
  // The throughput takes the line's density from where it was sampled, so that its own portal always
  // counts (as in IGI; from x_1 rounding at the portal's edge could miss it: a weight 1e4 too large);
  // the MIS weights take it from x_1 for every strategy alike (pdf_light), so they still sum to one
  const Vec3f x1 = surface_point(scene_, hit.mesh, hit.triangle, hit.u, hit.v).p;
  const float pdf_ray = infinite_ray_pdf(scene_, chosen.light, les->o, les->d, hit.t * length(ray.d), portal_pmf_);
  const float pdf_line = line_density(chosen.light, x1, les->d);
  if (!(pdf_ray > 0) || !(pdf_line > 0)) return;
  random_walk(ray, &hit, les->Le / (chosen.pmf * pdf_ray), pdf_line, max_vertices, TransportMode::Importance, path);
}

Vec3f PathBuilder::connect(int s, int t, Vertex& sampled, Vec2f& raster) {
  const std::vector<Vertex>& C = ws_.camera;
  const std::vector<Vertex>& L = ws_.light;
  Vec3f contrib(0.0f);
  if (s == 0) {
    // The camera subpath is a whole path: its end must be on an emitter
    const Vertex& pt = C[size_t(t - 1)];
    if (pt.infinite) return pt.beta * infinite_le(scene_, pt.light, pt.dir);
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
    sampled.infinite = is_infinite_light(scene_.lights[chosen->light]);
    sampled.dir = ls->wi;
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

float PathBuilder::fixed_path_weight(const std::vector<Vertex>& full, int s, Vertex& sampled) {
  const int n = int(full.size()), t = n - s;
  std::vector<Vertex>& L = ws_.light;
  std::vector<Vertex>& C = ws_.camera;
  L.clear();
  C.clear();
  // Light subpath x_0 .. x_{s-1}
  for (int j = 0; j < s; ++j) {
    Vertex v = full[size_t(j)];
    if (j > 0) {
      float d2;
      direction(v, full[size_t(j - 1)], v.wo, d2);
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
      if (n - 1 - k == 0 && !v.infinite) {
        // the camera subpath hits the light (s = 0): an emissive surface vertex
        v.type = VertexType::Surface;
      }
      float d2;
      direction(v, C[size_t(k - 1)], v.wo, d2);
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

float PathBuilder::mis_weight(int s, int t, const Vertex& sampled) {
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
  const LightSampleContext ctx1{x1.p, x1.ng};
  // At infinity the s = 1 density is sample_li's of the direction (1 for a delta sun) and the
  // emitter's pmf stands alone (the line's density is in pl(x_1))
  const float pdf_pos = x0.infinite ? 1.0f : pdf_le(scene_, x0.light, x0.p, x0.ng, Vec3f(0.0f)).pdf_pos;
  const float pdf_1 = !x0.infinite ? pdf_pos : x0.delta_light ? 1.0f : pdf_li_infinite(scene_, x0.light, ctx1, x0.dir);
  const double a0 = remap0(pc[0]);
  const double a1 = double(ctx_.light_sampler.pmf(ctx1, x0.light)) * double(pdf_1);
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

Vec3f PathBuilder::f(const Vertex& v, const Vertex& next, TransportMode mode) const {
  Vec3f wi;
  float d2;
  if (v.type != VertexType::Surface || !direction(v, next, wi, d2)) return Vec3f(0.0f);
  Vec3f value = v.bsdf->f(v.wo, wi);
  if (mode == TransportMode::Importance) value *= shading_correction(v, v.wo, wi);
  return value;
}

float PathBuilder::pdf(const Vertex& cur, const Vertex* prev, const Vertex& next) const {
  if (cur.type == VertexType::Light) return pdf_light(cur, next);
  Vec3f wn, wp;
  float d2;
  if (!direction(cur, next, wn, d2)) return 0.0f;
  float pdf_dir = 0;
  if (cur.type == VertexType::Camera) {
    pdf_dir = camera_.pdf_dir(wn);
  } else {
    if (!prev || !direction(cur, *prev, wp, d2)) return 0.0f;
    pdf_dir = cur.bsdf->pdf(wp, wn);
  }
  return convert_density(pdf_dir, cur, next);
}

float PathBuilder::pdf_light(const Vertex& v, const Vertex& next) const {
  if (v.infinite) {
    const float density = line_density(v.light, next.p, -v.dir);
    return next.on_surface() ? density * absdot(next.ng, v.dir) : density;
  }
  Vec3f w = next.p - v.p;
  float d2 = length_squared(w);
  if (!(d2 > 0) || !v.is_emitter()) return 0.0f;
  w /= std::sqrt(d2);
  float density = pdf_le(scene_, v.light, v.p, v.ng, w).pdf_dir / d2;
  if (next.on_surface()) density *= absdot(next.ng, w);
  return density;
}

void PathBuilder::random_walk(Ray ray, const Hit* first_hit, Vec3f beta, float pdf_dir, int64_t max_vertices, TransportMode mode,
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
    if (!hit.valid()) {
      // A camera ray that leaves the scene ends on the lights at infinity (each is its own x_0: sample()
      // sets which); a light subpath's escaped ray is lost
      if (mode == TransportMode::Radiance && !scene_.infinite_lights.empty()) {
        Vertex v;
        v.type = VertexType::Light;
        v.infinite = true;
        v.dir = normalize(ray.d);
        v.p = path.back().p + v.dir;  // not used for anything but debugging
        v.beta = beta;
        v.pdf_fwd = pdf_fwd;  // solid angle (convert_density towards infinity)
        v.light = scene_.infinite_lights[0];
        path.push_back(v);
      }
      break;
    }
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

}  // namespace candela::bdpt
