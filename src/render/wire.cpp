#include "render/wire.h"

namespace candela {

void write_importance(WireWriter& w, const LightImportance& e) {
  w.put(e.paths);
  w.put(uint64_t(e.light_count()));
  std::vector<uint32_t> ids;
  for (size_t l = 0; l < e.light_count(); ++l)
    if (e.sum[l] != 0 || e.sum_sq[l] != 0 || e.samples[l] != 0 || e.nee_visible[l] != 0 || e.nee_unoccluded[l] != 0)
      ids.push_back(uint32_t(l));
  w.put(uint64_t(ids.size()));
  for (uint32_t l : ids) {
    w.put(l);
    w.put(e.sum[l]);
    w.put(e.sum_sq[l]);
    w.put(e.samples[l]);
    w.put(e.nee_visible[l]);
    w.put(e.nee_unoccluded[l]);
  }
}

LightImportance read_importance(WireReader& r, size_t light_count) {
  LightImportance e(light_count);
  e.paths = r.get<uint64_t>();
  if (r.get<uint64_t>() != light_count) throw std::runtime_error("estimate for another light count");
  const uint64_t n = r.get<uint64_t>();
  for (uint64_t k = 0; k < n; ++k) {
    const uint32_t l = r.get<uint32_t>();
    if (l >= light_count) throw std::runtime_error("light index out of range");
    e.sum[l] = r.get<double>();
    e.sum_sq[l] = r.get<double>();
    e.samples[l] = r.get<uint64_t>();
    e.nee_visible[l] = r.get<double>();
    e.nee_unoccluded[l] = r.get<double>();
  }
  return e;
}

void write_cells(WireWriter& w, const CellCredit& cells) {
  std::vector<CellCredit::Entry> e(cells.entries().begin(), cells.entries().end());
  w.put_vector(e);
}

CellCredit read_cells(WireReader& r) {
  CellCredit c;
  for (const CellCredit::Entry& e : r.get_vector<CellCredit::Entry>()) c.append(e);
  return c;
}

std::vector<uint64_t> flatten(const RayCounters& c) {
  std::vector<uint64_t> v = {c.camera_rays, c.bounce_rays, c.shadow_rays, c.nee_rays, c.nee_rays_unoccluded, c.samples, c.nonfinite};
  v.insert(v.end(), c.light_selected.begin(), c.light_selected.end());
  return v;
}

RayCounters unflatten(std::span<const uint64_t> v) {
  if (v.size() < 7) throw std::runtime_error("truncated ray counters");
  RayCounters c(v.size() - 7);
  c.camera_rays = v[0];
  c.bounce_rays = v[1];
  c.shadow_rays = v[2];
  c.nee_rays = v[3];
  c.nee_rays_unoccluded = v[4];
  c.samples = v[5];
  c.nonfinite = v[6];
  std::copy(v.begin() + 7, v.end(), c.light_selected.begin());
  return c;
}

}  // namespace candela
