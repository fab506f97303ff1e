#include "accel/accel.h"

#include <embree3/rtcore.h>

#include <bit>
#include <cstdio>
#include <mutex>
#include <stdexcept>
#include <string>

#include "core/error.h"

namespace candela {

namespace {

void embree_error(void* /*user*/, RTCError code, const char* message) {
  if (code == RTC_ERROR_NONE) return;
  std::fprintf(stderr, "candela: Embree error %d: %s\n", int(code), message ? message : "");
}

// One device per process, created on first use, with the error callback registered once.
RTCDevice device() {
  static RTCDevice dev = [] {
    RTCDevice d = rtcNewDevice(nullptr);
    if (!d) {
      std::fprintf(stderr, "candela: cannot create the Embree device (error %d)\n", int(rtcGetDeviceError(nullptr)));
      std::abort();
    }
    rtcSetDeviceErrorFunction(d, embree_error, nullptr);
    return d;
  }();
  return dev;
}

RTCIntersectContext make_context(RTCIntersectContextFlags flags) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = flags;
  return ctx;
}

void fill_ray(const Ray& r, RTCRay& out) {
  out.org_x = r.o.x;
  out.org_y = r.o.y;
  out.org_z = r.o.z;
  out.tnear = r.tmin;
  out.dir_x = r.d.x;
  out.dir_y = r.d.y;
  out.dir_z = r.d.z;
  out.time = 0.0f;
  out.tfar = r.tmax;
  out.mask = 0xffffffffu;
  out.id = 0;
  out.flags = 0;
}

}  // namespace

struct Accel::Impl {
  RTCScene scene = nullptr;
};

Accel::Accel(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  RTCDevice dev = device();
  impl_->scene = rtcNewScene(dev);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  for (uint32_t mi = 0; mi < scene.meshes.size(); ++mi) {
    const Mesh& m = scene.meshes[mi];
    if (m.triangle_count() == 0) continue;
    CANDELA_CHECK(m.positions.capacity() > m.positions.size());  // padding for Embree's 16-byte loads
    RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, m.positions.data(), 0,
                               sizeof(Vec3f), m.positions.size());
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, m.indices.data(), 0,
                               3 * sizeof(uint32_t), m.triangle_count());
    rtcSetGeometryUserData(g, const_cast<Mesh*>(&m));
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(impl_->scene, g, mi);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(impl_->scene);
  if (rtcGetDeviceError(dev) != RTC_ERROR_NONE)
    throw_user_error("{}: Embree could not build the acceleration structure", scene.source);
}

Accel::~Accel() {
  if (impl_ && impl_->scene) rtcReleaseScene(impl_->scene);
}

Hit Accel::intersect(const Ray& ray) const {
  RTCIntersectContext ctx = make_context(RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT);
  RTCRayHit rh;
  fill_ray(ray, rh.ray);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  Hit h;
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
    h.mesh = rh.hit.geomID;
    h.triangle = rh.hit.primID;
    h.u = rh.hit.u;
    h.v = rh.hit.v;
    h.t = rh.ray.tfar;
  }
  return h;
}

bool Accel::occluded(const Ray& ray) const {
  RTCIntersectContext ctx = make_context(RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT);
  RTCRay r;
  fill_ray(ray, r);
  rtcOccluded1(impl_->scene, &ctx, &r);
  return r.tfar == -kInfinity;
}

namespace {

template <int N>
struct PacketTypes;
template <>
struct PacketTypes<8> {
  using RayHitN = RTCRayHit8;
  using RayN = RTCRay8;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHitN* rh) {
    rtcIntersect8(valid, s, c, rh);
  }
  static void occluded(const int* valid, RTCScene s, RTCIntersectContext* c, RayN* r) { rtcOccluded8(valid, s, c, r); }
};
template <>
struct PacketTypes<16> {
  using RayHitN = RTCRayHit16;
  using RayN = RTCRay16;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHitN* rh) {
    rtcIntersect16(valid, s, c, rh);
  }
  static void occluded(const int* valid, RTCScene s, RTCIntersectContext* c, RayN* r) { rtcOccluded16(valid, s, c, r); }
};

// The packet's rays in Embree's SoA layout; valid[i] = -1 for active lanes, 0 otherwise.
template <int N, typename RayN>
void fill_packet(const RayPacket<N>& packet, RayN& r, int* valid) {
  for (int i = 0; i < N; ++i) {
    const Ray& ray = packet.rays[i];
    valid[i] = packet.active[i] ? -1 : 0;
    r.org_x[i] = ray.o.x;
    r.org_y[i] = ray.o.y;
    r.org_z[i] = ray.o.z;
    r.tnear[i] = ray.tmin;
    r.dir_x[i] = ray.d.x;
    r.dir_y[i] = ray.d.y;
    r.dir_z[i] = ray.d.z;
    r.time[i] = 0.0f;
    r.tfar[i] = ray.tmax;
    r.mask[i] = 0xffffffffu;
    r.id[i] = unsigned(i);
    r.flags[i] = 0;
  }
}

}  // namespace

template <int N>
void Accel::intersect(const RayPacket<N>& packet, Hit hits[N]) const {
  using T = PacketTypes<N>;
  alignas(64) typename T::RayHitN rh;
  alignas(64) int valid[N];
  fill_packet<N>(packet, rh.ray, valid);
  for (int i = 0; i < N; ++i) {
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  RTCIntersectContext ctx = make_context(RTC_INTERSECT_CONTEXT_FLAG_COHERENT);
  T::intersect(valid, impl_->scene, &ctx, &rh);
  for (int i = 0; i < N; ++i) {
    Hit h;
    if (packet.active[i] && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID) {
      h.mesh = rh.hit.geomID[i];
      h.triangle = rh.hit.primID[i];
      h.u = rh.hit.u[i];
      h.v = rh.hit.v[i];
      h.t = rh.ray.tfar[i];
    }
    hits[i] = h;
  }
}

template void Accel::intersect<8>(const RayPacket<8>&, Hit[8]) const;
template void Accel::intersect<16>(const RayPacket<16>&, Hit[16]) const;

template <int N>
void Accel::occluded(const RayPacket<N>& packet, bool blocked[N]) const {
  using T = PacketTypes<N>;
  alignas(64) typename T::RayN r;
  alignas(64) int valid[N];
  fill_packet<N>(packet, r, valid);
  RTCIntersectContext ctx = make_context(RTC_INTERSECT_CONTEXT_FLAG_COHERENT);
  T::occluded(valid, impl_->scene, &ctx, &r);
  for (int i = 0; i < N; ++i)
    if (packet.active[i]) blocked[i] = r.tfar[i] == -kInfinity;
}

template void Accel::occluded<8>(const RayPacket<8>&, bool[8]) const;
template void Accel::occluded<16>(const RayPacket<16>&, bool[16]) const;

int Accel::native_packet_width() {
  RTCDevice dev = device();
  if (rtcGetDeviceProperty(dev, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED)) return 16;
  if (rtcGetDeviceProperty(dev, RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED)) return 8;
  return 4;
}

}  // namespace candela
