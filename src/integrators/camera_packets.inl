// Implementation of for_each_camera_ray (included by integrator.h).
#pragma once

#include "core/sampling.h"

namespace candela {

namespace detail {

template <int N, typename Fn>
void trace_camera_packets(const RenderContext& ctx, const TileRect& tile, uint32_t sample_index, Fn&& fn) {
  constexpr int kW = 4, kH = N / 4;
  RayPacket<N> packet;
  Hit hits[N];
  int px[N], py[N];
  for (int by = tile.y0; by < tile.y1; by += kH)
    for (int bx = tile.x0; bx < tile.x1; bx += kW) {
      for (int i = 0; i < N; ++i) {
        int x = bx + i % kW, y = by + i / kW;
        px[i] = x;
        py[i] = y;
        packet.active[i] = x < tile.x1 && y < tile.y1;
        if (!packet.active[i]) continue;
        Sampler sampler(ctx.settings.seed, uint32_t(x), uint32_t(y), sample_index);
        Vec2f u = sampler.get2d();
        packet.rays[i] = ctx.camera.generate_ray(float(x) + u.x, float(y) + u.y);
      }
      ctx.accel.intersect<N>(packet, hits);
      for (int i = 0; i < N; ++i)
        if (packet.active[i]) fn(CameraSample{px[i], py[i], packet.rays[i], hits[i]});
    }
}

}  // namespace detail

template <typename Fn>
void for_each_camera_ray(const RenderContext& ctx, const TileRect& tile, uint32_t sample_index, Fn&& fn) {
  if (ctx.settings.packet_width == 8) detail::trace_camera_packets<8>(ctx, tile, sample_index, fn);
  else detail::trace_camera_packets<16>(ctx, tile, sample_index, fn);
}

}  // namespace candela
