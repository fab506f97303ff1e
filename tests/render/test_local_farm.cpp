// The farms inside one process (render/local_farm.h), and the distributed drivers on a LoopbackFarm of
// three ranks (each rank a thread with its own scene and state, talking through queues as MPI ranks
// talk through messages): render(), the frame loop and the viewer's mirror give one process's images
// bit for bit, every worker renders tiles while the server renders none, and the work is split, not
// repeated (camera rays summed over the ranks are W x H x spp). A resumed render runs only the passes
// after its checkpoint. None of this needs mpirun; tests/dist runs the same drivers under Open MPI.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <set>
#include <thread>

#include "render/frame_mirror.h"
#include "render/local_farm.h"
#include "render/renderer.h"
#include "scene/loaders.h"
#include "support/test_support.h"

namespace candela {
namespace {

// Runs `server` as rank 0 on this thread and `worker(r)` as rank r on a thread each; rethrows the
// first failure of a worker after the others ended.
void on_ranks(LoopbackFarm& farm, const std::function<void(TileFarm&)>& server, const std::function<void(TileFarm&)>& worker) {
  std::vector<std::thread> threads;
  std::mutex m;
  std::exception_ptr failed;
  for (int r = 1; r < farm.size(); ++r)
    threads.emplace_back([&, r] {
      try {
        worker(farm.rank(r));
      } catch (...) {
        std::lock_guard lock(m);
        if (!failed) failed = std::current_exception();
      }
    });
  try {
    server(farm.rank(0));
  } catch (...) {
    for (std::thread& t : threads) t.join();
    throw;
  }
  for (std::thread& t : threads) t.join();
  if (failed) std::rethrow_exception(failed);
}

size_t differing_pixels(const Image& a, const Image& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  if (a.pixels.size() != b.pixels.size()) return a.pixels.size() + b.pixels.size();
  size_t n = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) n += a.pixels[i][c] != b.pixels[i][c];
  return n;
}

TEST(ThreadFarm, RunsEveryTileOnceAndStopsWhenAsked) {
  ThreadFarm farm;
  std::vector<std::atomic<int>> ran(500);
  std::vector<int> collected(500, 0);
  const size_t n = farm.run(
      500, [](size_t) -> TileFarm::Bytes { ADD_FAILURE() << "the local farm shares memory: no input"; return {}; },
      [&](size_t t, std::span<const std::byte> in) {
        EXPECT_TRUE(in.empty());
        ++ran[t];
        return TileFarm::Bytes(t % 7);
      },
      [&](size_t t, std::span<const std::byte> out) {
        EXPECT_EQ(out.size(), t % 7);
        ++collected[t];
      },
      [] { return false; });
  EXPECT_EQ(n, 500u);
  for (size_t t = 0; t < 500; ++t) {
    EXPECT_EQ(ran[t].load(), 1) << t;
    EXPECT_EQ(collected[t], 1) << t;
  }
  std::atomic<int> started{0};
  const size_t stopped = farm.run(
      500, {}, [&](size_t, std::span<const std::byte>) { ++started; return TileFarm::Bytes{}; },
      [](size_t, std::span<const std::byte>) {}, [&] { return started.load() >= 10; });
  EXPECT_GE(stopped, 10u);
  EXPECT_LT(stopped, 500u);
}

TEST(LoopbackFarm, HandsEveryTileToOneWorkerAndBroadcastsAndSums) {
  LoopbackFarm farm(3);
  std::mutex m;
  std::vector<int> rendered_by(100, 0);
  std::vector<std::string> got(100);
  auto work = [&](TileFarm& f, const char* mark) {
    return [&, mark](size_t t, std::span<const std::byte> in) {
      std::this_thread::sleep_for(std::chrono::microseconds(300));  // both workers get to ask
      if (std::string(mark) == "!") {
        std::lock_guard lock(m);
        rendered_by[t] = f.rank();
      }
      std::string s(reinterpret_cast<const char*>(in.data()), in.size());
      s += mark;
      return TileFarm::Bytes(reinterpret_cast<const std::byte*>(s.data()), reinterpret_cast<const std::byte*>(s.data()) + s.size());
    };
  };
  auto input = [](size_t t) {
    const std::string s = "tile " + std::to_string(t);
    return TileFarm::Bytes(reinterpret_cast<const std::byte*>(s.data()), reinterpret_cast<const std::byte*>(s.data()) + s.size());
  };
  on_ranks(
      farm,
      [&](TileFarm& f) {
        EXPECT_TRUE(f.server());
        EXPECT_EQ(f.size(), 3);
        const size_t n = f.run(100, input, {}, [&](size_t t, std::span<const std::byte> out) {
          got[t].assign(reinterpret_cast<const char*>(out.data()), out.size());
        }, [] { return false; });
        EXPECT_EQ(n, 100u);
        // A second run right after: the first run's ends are not taken for this one's, and its tiles go to
        // this run's work
        std::vector<std::string> second(10);
        size_t again = f.run(10, input, {}, [&](size_t t, std::span<const std::byte> out) {
          second[t].assign(reinterpret_cast<const char*>(out.data()), out.size());
        }, [] { return false; });
        EXPECT_EQ(again, 10u);
        for (size_t t = 0; t < 10; ++t) EXPECT_EQ(second[t], "tile " + std::to_string(t) + "?") << t;
        int plan[2] = {7, 11};
        f.broadcast_value(plan);
        std::vector<uint64_t> sums = {1, 2};
        f.sum_to_server(sums);
        EXPECT_EQ(sums, (std::vector<uint64_t>{1 + 10 + 20, 2 + 100 + 200}));
        const FarmStats s = f.stats();
        EXPECT_EQ(s.tiles, 110u);
        EXPECT_EQ(s.tiles_by_rank[0], 0u) << "the server renders no tiles";
        EXPECT_GT(s.tiles_by_rank[1], 0u);
        EXPECT_GT(s.tiles_by_rank[2], 0u);
      },
      [&](TileFarm& f) {
        EXPECT_FALSE(f.server());
        EXPECT_EQ(f.run(100, {}, work(f, "!"), {}, {}), 0u);
        f.run(10, {}, work(f, "?"), {}, {});
        int plan[2] = {0, 0};
        f.broadcast_value(plan);
        EXPECT_EQ(plan[0], 7);
        EXPECT_EQ(plan[1], 11);
        std::vector<uint64_t> mine = {10u * uint64_t(f.rank()), 100u * uint64_t(f.rank())};
        f.sum_to_server(mine);
      });
  std::set<int> workers;
  for (size_t t = 0; t < 100; ++t) {
    EXPECT_EQ(got[t], "tile " + std::to_string(t) + "!");
    workers.insert(rendered_by[t]);
  }
  EXPECT_EQ(workers, (std::set<int>{1, 2}));
}

TEST(LoopbackFarm, AWorkersFailureReachesTheServer) {
  LoopbackFarm farm(2);
  EXPECT_THROW(on_ranks(
                   farm,
                   [](TileFarm& f) {
                     f.run(5, [](size_t) { return TileFarm::Bytes{}; }, {}, [](size_t, std::span<const std::byte>) {},
                           [] { return false; });
                   },
                   [](TileFarm& f) {
                     f.run(5, {}, [](size_t, std::span<const std::byte>) -> TileFarm::Bytes { throw std::runtime_error("boom"); },
                           {}, {});
                   }),
               std::runtime_error);
}

RenderOptions small_options(const std::string& integrator, const std::string& sampler) {
  RenderOptions o;
  o.width = 48;
  o.height = 36;
  o.tile_size = 8;
  o.spp = 5;
  o.seed = 3;
  o.integrator = parse_integrator(integrator);
  o.light_sampler = parse_light_sampler(sampler);
  return o;
}

// render() on 3 ranks: rank r renders its own copy of the scene, as a process would
RenderResult render_on_ranks(const RenderOptions& options, int ranks) {
  LoopbackFarm farm(ranks);
  RenderResult server_result;
  on_ranks(
      farm,
      [&](TileFarm& f) {
        Scene scene = load_scene("builtin:default");
        RenderOptions o = options;
        o.farm = &f;
        server_result = render(scene, o);
      },
      [&](TileFarm& f) {
        Scene scene = load_scene("builtin:default");
        RenderOptions o = options;
        o.farm = &f;
        render(scene, o);
      });
  return server_result;
}

void expect_split(const RenderResult& r, const RenderOptions& o, int ranks, uint32_t spp) {
  const uint64_t samples = uint64_t(o.width) * uint64_t(o.height) * spp;
  EXPECT_EQ(r.counters.camera_rays, samples) << "every pixel sample once, on one rank";
  EXPECT_EQ(r.counters.samples, samples);
  ASSERT_EQ(r.farm.tiles_by_rank.size(), size_t(ranks));
  EXPECT_EQ(r.farm.tiles_by_rank[0], 0u);
  for (int k = 1; k < ranks; ++k) EXPECT_GT(r.farm.tiles_by_rank[size_t(k)], 0u) << "rank " << k << " rendered nothing";
}

TEST(LoopbackRender, ImagesEqualOneProcessAndTheWorkIsSplit) {
  for (const auto& [integrator, sampler] : std::vector<std::pair<std::string, std::string>>{
           {"path", "cache"}, {"bdpt", "bvh"}, {"path", "importance-bvh"}}) {
    SCOPED_TRACE(integrator + " " + sampler);
    const RenderOptions o = small_options(integrator, sampler);
    Scene scene = load_scene("builtin:default");
    const RenderResult one = render(scene, o);
    const RenderResult three = render_on_ranks(o, 3);
    EXPECT_EQ(differing_pixels(one.image(), three.image()), 0u);
    EXPECT_EQ(three.processes, 3);
    EXPECT_EQ(one.counters.camera_rays, three.counters.camera_rays);
    EXPECT_EQ(one.estimate_counters.samples, three.estimate_counters.samples);
    expect_split(three, o, 3, 5);
  }
}

TEST(LoopbackRender, GuidedRenderEqualsOneProcess) {
  RenderOptions o = small_options("path", "cache");
  o.spp = 6;
  o.guide.enabled = true;
  o.guide.train_spp = 4;
  Scene scene = load_scene("builtin:default");
  const RenderResult one = render(scene, o);
  const RenderResult three = render_on_ranks(o, 3);
  EXPECT_EQ(differing_pixels(one.image(), three.image()), 0u);
  EXPECT_GT(three.guide.learnt_cells, 0u);
  EXPECT_EQ(one.guide.learnt_cells, three.guide.learnt_cells);
}

// Checkpointed at 2 spp on 3 ranks, resumed to 7 on 3 ranks, on 2 and in one process: the uninterrupted
// image, and the resumed run traces only the samples after the checkpoint.
TEST(LoopbackRender, AResumedRenderRunsOnlyThePassesAfterItsCheckpoint) {
  const auto dir = test::temp_dir("loopback-resume");
  RenderOptions o = small_options("bdpt", "power");
  o.spp = 7;
  o.checkpoint_key = "test";
  Scene scene = load_scene("builtin:default");
  const RenderResult whole = render(scene, o);
  RenderOptions first = o;
  first.spp = 2;  // passes of 1 and 1: checkpointed after each
  first.checkpoint = (dir / "run.ckpt").string();
  first.checkpoint_seconds = 0;
  render_on_ranks(first, 3);
  RenderOptions rest = o;
  rest.resume = first.checkpoint;
  const RenderResult resumed_three = render_on_ranks(rest, 3);
  const RenderResult resumed_two = render_on_ranks(rest, 2);
  const RenderResult resumed_one = render(scene, rest);
  for (const RenderResult* r : {&resumed_three, &resumed_two, &resumed_one}) {
    EXPECT_EQ(differing_pixels(whole.image(), r->image()), 0u);
    EXPECT_EQ(r->resumed_spp, 2u);
    EXPECT_EQ(r->camera_rays_this_run, uint64_t(o.width) * uint64_t(o.height) * 5u) << "only the 5 samples after the checkpoint";
    EXPECT_EQ(r->counters.camera_rays, whole.counters.camera_rays);
  }
}

RenderOptions frame_options() {
  RenderOptions o;
  o.width = 48;
  o.height = 36;
  o.tile_size = 8;
  o.seed = 9;
  o.integrator = IntegratorKind::Igi;
  o.igi.vpl_paths = 12;
  o.igi.estimate_paths = 600;
  return o;
}

// The frame loop on 3 ranks equals one process, frame by frame, moving and with an edit, with the
// workers filtering their own tiles (interleave 3 and 5: aprons of 1 and 2 pixels) and, with temporal
// reuse, the server filtering the G-buffer they send. The frame's camera rays are the image's plus the
// aprons' (shaded twice, not more), and without reuse a pixel comes back in a few bytes (its G-buffer
// would be 76).
TEST(LoopbackFrames, FramesEqualOneProcess) {
  Scene scene = load_scene("builtin:default");
  const CameraDesc pose = scene.cameras.at(0);
  CameraDesc moved = pose;
  moved.eye = moved.eye + Vec3f(0.3f, 0.0f, 0.1f);
  constexpr int kFrames = 6;
  auto walk = [&](FrameRenderer& fr, std::vector<Image>* out) {
    for (int i = 0; i < kFrames; ++i) {
      if (i == 3) fr.set_light_enabled(0, false);
      const Image& img = fr.render_frame(i % 2 ? moved : pose);
      if (out) out->push_back(img);
    }
  };
  struct Config {
    bool cache;
    int interleave;
    bool reuse;
  };
  const Config configs[] = {{true, 3, false}, {false, 3, false}, {true, 5, false}, {true, 3, true}};
  double bytes[4] = {};
  for (const Config& c : configs) {
    SCOPED_TRACE(::testing::Message() << (c.cache ? "estimate with the cache" : "estimate without the cache") << ", interleave "
                                      << c.interleave << (c.reuse ? ", reuse" : ""));
    RenderOptions o = frame_options();
    o.igi.estimate_cache = c.cache;
    o.igi.interleave = c.interleave;
    o.igi.reuse = c.reuse;
    std::vector<Image> one, three;
    {
      Scene s = load_scene("builtin:default");
      FrameRenderer fr(s, o);
      walk(fr, &one);
      EXPECT_EQ(fr.stats().apron_pixels, 0u);
      EXPECT_EQ(fr.stats().rays.camera_rays, uint64_t(o.width) * uint64_t(o.height));
    }
    LoopbackFarm farm(3);
    on_ranks(
        farm,
        [&](TileFarm& f) {
          Scene s = load_scene("builtin:default");
          RenderOptions ro = o;
          ro.farm = &f;
          FrameRenderer fr(s, ro);
          walk(fr, &three);
          EXPECT_GT(f.stats().tiles_by_rank[1], 0u);
          EXPECT_GT(f.stats().tiles_by_rank[2], 0u);
          const uint64_t pixels = uint64_t(o.width) * uint64_t(o.height);
          const double bytes_per_pixel = double(f.stats().bytes_to_server) / double(kFrames * pixels);
          if (c.reuse) {
            EXPECT_EQ(fr.stats().apron_pixels, 0u);
            EXPECT_GT(bytes_per_pixel, 76.0);
          } else {
            // 48 x 36 in tiles of 8: the apron of radius N / 2 around every tile, clipped at the image
            const int r = c.interleave / 2;
            uint64_t apron = 0;
            for (int ty = 0; ty < o.height; ty += 8)
              for (int tx = 0; tx < o.width; tx += 8) {
                const int tw = std::min(8, o.width - tx), th = std::min(8, o.height - ty);
                const int w = std::min(o.width, tx + tw + r) - std::max(0, tx - r);
                const int h = std::min(o.height, ty + th + r) - std::max(0, ty - r);
                apron += uint64_t(w * h - tw * th);
              }
            EXPECT_EQ(fr.stats().apron_pixels, apron);
            // 8 bytes a pixel, and the estimate's sparse credits (with the cache, its cells: on these
            // 8 x 8 tiles they outweigh the pixels)
            if (!c.cache) {
              EXPECT_LT(bytes_per_pixel, 16.0);
            }
          }
          bytes[&c - configs] = bytes_per_pixel;
          EXPECT_EQ(fr.stats().rays.camera_rays, pixels + fr.stats().apron_pixels);
        },
        [&](TileFarm& f) {
          Scene s = load_scene("builtin:default");
          RenderOptions ro = o;
          ro.farm = &f;
          FrameRenderer fr(s, ro);
          walk(fr, nullptr);
        });
    ASSERT_EQ(one.size(), three.size());
    for (size_t i = 0; i < one.size(); ++i) EXPECT_EQ(differing_pixels(one[i], three[i]), 0u) << "frame " << i;
  }
  EXPECT_LT(bytes[0] + 60, bytes[3]) << "the same estimate, final pixels instead of the G-buffer";
}

// The viewer's mirror: the server's calls (frames, a light and a material edit, new settings, a reset,
// path-tracing passes) followed on the workers give the frames and passes of one process
TEST(LoopbackFrames, TheViewersMirrorFollowsTheServer) {
  const RenderOptions o = frame_options();
  auto session = [&](FrameMirror& m, const CameraDesc& pose, std::vector<Image>& out) {
    out.push_back(m.render_frame(pose));
    m.set_light_enabled(1, false);
    m.set_material_color(0, Vec3f(0.2f, 0.6f, 0.3f));
    out.push_back(m.render_frame(pose));
    RenderOptions changed = m.options();
    changed.igi.interleave = 1;
    m.set_options(changed);
    out.push_back(m.render_frame(pose));
    m.reset();
    out.push_back(render_stable_frame(m, pose));
    Film film(o.width, o.height);
    for (uint32_t spp = 0; spp < 3; ++spp) m.path_pass(pose, o, spp, film);
    out.push_back(film.image());
  };
  std::vector<Image> one, three;
  {
    Scene s = load_scene("builtin:default");
    FrameMirror m(s, o, nullptr);
    session(m, s.cameras.at(0), one);
  }
  LoopbackFarm farm(3);
  on_ranks(
      farm,
      [&](TileFarm& f) {
        Scene s = load_scene("builtin:default");
        FrameMirror m(s, o, &f);
        session(m, s.cameras.at(0), three);
      },
      [&](TileFarm& f) {
        Scene s = load_scene("builtin:default");
        FrameMirror::follow(s, f);
      });
  ASSERT_EQ(one.size(), three.size());
  for (size_t i = 0; i < one.size(); ++i) EXPECT_EQ(differing_pixels(one[i], three[i]), 0u) << "step " << i;
  EXPECT_GT(differing_pixels(one[0], one[1]), 0u) << "the edits show";
}

}  // namespace
}  // namespace candela
