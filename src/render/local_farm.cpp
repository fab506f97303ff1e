#include "render/local_farm.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>

#include "core/error.h"

namespace candela {

namespace {

using Clock = std::chrono::steady_clock;
using Bytes = TileFarm::Bytes;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

}  // namespace

size_t ThreadFarm::run(size_t count, const std::function<Bytes(size_t)>&,
                       const std::function<Bytes(size_t, std::span<const std::byte>)>& work,
                       const std::function<void(size_t, std::span<const std::byte>)>& collect,
                       const std::function<bool()>& stop) {
  const auto t0 = Clock::now();
  std::atomic<bool> stopped{false};
  std::mutex m;
  size_t collected = 0;
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, count, 1),
      [&](const tbb::blocked_range<size_t>& range) {
        for (size_t t = range.begin(); t != range.end(); ++t) {
          if (stopped.load(std::memory_order_relaxed)) return;
          if (stop()) {
            stopped = true;
            return;
          }
          const Bytes out = work(t, {});
          std::lock_guard lock(m);
          collect(t, out);
          ++collected;
        }
      },
      tbb::simple_partitioner());
  stats_.tiles += collected;
  stats_.tiles_by_rank.assign(1, stats_.tiles);
  stats_.run_seconds += seconds_since(t0);
  return collected;
}

FarmStats ThreadFarm::stats() const { return stats_; }

// The ranks' queues: tiles from the server to whichever worker asks first, results back; per worker
// the ends of runs, its broadcasts and its sums, so that consecutive collective calls cannot mix (a
// worker that finished one run and started the next must not take another worker's end of the first).
struct LoopbackFarm::Hub {
  struct Tile {
    size_t index = 0;
    Bytes bytes;
    int from = 0;
  };
  class End;

  explicit Hub(int n) : size(n), ends_pending(size_t(n), 0), casts(size_t(n)), sums(size_t(n)) { stats.tiles_by_rank.assign(size_t(n), 0); }

  // Waits on the lock until `ready`, or rethrows what failed on another rank.
  template <typename F>
  void wait(std::unique_lock<std::mutex>& lock, F ready) {
    cv.wait(lock, [&] { return error || ready(); });
    if (error) std::rethrow_exception(error);
  }
  void fail(std::exception_ptr e) {
    {
      std::lock_guard lock(m);
      if (!error) error = e;
    }
    cv.notify_all();
  }

  const int size;
  std::mutex m;
  std::condition_variable cv;
  std::deque<Tile> tiles, results;
  std::vector<int> ends_pending;  // per worker: runs the server ended that the worker has not left yet
  std::vector<std::deque<Bytes>> casts;
  std::vector<std::deque<std::vector<uint64_t>>> sums;
  std::exception_ptr error;
  FarmStats stats;
  std::vector<std::unique_ptr<End>> ends;
};

class LoopbackFarm::Hub::End final : public TileFarm {
 public:
  End(Hub& hub, int rank) : hub_(hub), rank_(rank) {}
  int rank() const override { return rank_; }
  int size() const override { return hub_.size; }

  size_t run(size_t count, const std::function<Bytes(size_t)>& input,
             const std::function<Bytes(size_t, std::span<const std::byte>)>& work,
             const std::function<void(size_t, std::span<const std::byte>)>& collect,
             const std::function<bool()>& stop) override {
    return server() ? serve(count, input, collect, stop) : render(work);
  }

  void broadcast(Bytes& data, bool) override {
    std::unique_lock lock(hub_.m);
    if (server()) {
      for (int r = 1; r < hub_.size; ++r) hub_.casts[size_t(r)].push_back(data);
      hub_.stats.bytes_to_workers += data.size() * size_t(hub_.size - 1);
      lock.unlock();
      hub_.cv.notify_all();
      return;
    }
    auto& q = hub_.casts[size_t(rank_)];
    hub_.wait(lock, [&] { return !q.empty(); });
    data = std::move(q.front());
    q.pop_front();
  }

  void sum_to_server(std::vector<uint64_t>& values) override {
    std::unique_lock lock(hub_.m);
    if (!server()) {
      hub_.sums[size_t(rank_)].push_back(values);
      hub_.stats.bytes_to_server += values.size() * sizeof(uint64_t);
      lock.unlock();
      hub_.cv.notify_all();
      return;
    }
    for (int r = 1; r < hub_.size; ++r) {
      auto& q = hub_.sums[size_t(r)];
      hub_.wait(lock, [&] { return !q.empty(); });
      CANDELA_CHECK(q.front().size() == values.size());
      for (size_t i = 0; i < values.size(); ++i) values[i] += q.front()[i];
      q.pop_front();
    }
  }

  FarmStats stats() const override {
    std::lock_guard lock(hub_.m);
    return hub_.stats;
  }

 private:
  // The server: at most two tiles per worker queued at a time, handed out until stop(); returns once
  // every tile handed out has come back, after telling each worker the run is over.
  size_t serve(size_t count, const std::function<Bytes(size_t)>& input,
               const std::function<void(size_t, std::span<const std::byte>)>& collect, const std::function<bool()>& stop) {
    const auto t0 = Clock::now();
    const size_t window = 2 * size_t(hub_.size - 1);
    size_t next = 0, outstanding = 0, collected = 0;
    bool stopped = false;
    while (true) {
      while (!stopped && next < count && outstanding < window) {
        if (stop()) {
          stopped = true;
          break;
        }
        const size_t t = next++;
        Hub::Tile tile{t, input(t), 0};
        {
          std::lock_guard lock(hub_.m);
          hub_.stats.bytes_to_workers += tile.bytes.size();
          hub_.tiles.push_back(std::move(tile));
        }
        hub_.cv.notify_all();
        ++outstanding;
      }
      if (outstanding == 0) break;
      Hub::Tile done;
      {
        std::unique_lock lock(hub_.m);
        hub_.wait(lock, [&] { return !hub_.results.empty(); });
        done = std::move(hub_.results.front());
        hub_.results.pop_front();
        hub_.stats.bytes_to_server += done.bytes.size();
        ++hub_.stats.tiles;
        ++hub_.stats.tiles_by_rank[size_t(done.from)];
      }
      collect(done.index, done.bytes);
      --outstanding;
      ++collected;
    }
    {
      std::lock_guard lock(hub_.m);
      // The tile queue is empty here (every tile handed out came back): what comes next is the next run's
      for (int r = 1; r < hub_.size; ++r) ++hub_.ends_pending[size_t(r)];
      hub_.stats.run_seconds += seconds_since(t0);
    }
    hub_.cv.notify_all();
    return collected;
  }

  // A worker: takes tiles until the run's end, and sends each result back.
  size_t render(const std::function<Bytes(size_t, std::span<const std::byte>)>& work) {
    while (true) {
      Hub::Tile tile;
      {
        std::unique_lock lock(hub_.m);
        int& ended = hub_.ends_pending[size_t(rank_)];
        hub_.wait(lock, [&] { return ended > 0 || !hub_.tiles.empty(); });
        if (ended > 0) {
          --ended;
          return 0;
        }
        tile = std::move(hub_.tiles.front());
        hub_.tiles.pop_front();
      }
      Bytes out;
      try {
        out = work(tile.index, tile.bytes);
      } catch (...) {
        hub_.fail(std::current_exception());
        throw;
      }
      {
        std::lock_guard lock(hub_.m);
        hub_.results.push_back(Hub::Tile{tile.index, std::move(out), rank_});
      }
      hub_.cv.notify_all();
    }
  }

  Hub& hub_;
  const int rank_;
};

LoopbackFarm::LoopbackFarm(int size) : hub_(std::make_unique<Hub>(size)) {
  CANDELA_CHECK(size >= 1);
  for (int r = 0; r < size; ++r) hub_->ends.push_back(std::make_unique<Hub::End>(*hub_, r));
}

LoopbackFarm::~LoopbackFarm() = default;

TileFarm& LoopbackFarm::rank(int r) { return *hub_->ends.at(size_t(r)); }

int LoopbackFarm::size() const { return hub_->size; }

}  // namespace candela
