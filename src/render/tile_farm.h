// Where a render's tiles run: this interface lets the driver (renderer.cpp) hand its tile jobs to other
// processes without knowing how they talk (dist/: Open MPI). With no farm, or a farm of one process,
// everything runs here on threads, as always.
//
// Process 0 is the server: it keeps the film and the merged estimates, decides the passes, and writes
// the outputs; the others are workers that render the tiles they are handed. Every call is collective:
// every process makes the same calls in the same order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <cstring>
#include <span>
#include <stdexcept>
#include <type_traits>
#include <vector>

namespace candela {

// What a farm did, for the stats and the benchmarks (counted on the server).
struct FarmStats {
  uint64_t tiles = 0;             // tiles collected
  std::vector<uint64_t> tiles_by_rank;  // of those, how many each rank rendered (index: rank; the MPI farm's rank 0
                                        // renders on the threads serving leaves idle, the loopback farm's none)
  uint64_t bytes_to_workers = 0;  // tile messages sent (inputs), plus broadcasts once per worker
  uint64_t bytes_to_server = 0;   // tile messages received (results), plus sums
  double run_seconds = 0;         // wall time inside run()
  double server_busy_seconds = 0; // the server's thread handling results and requests (its CPU time: not waiting for
                                  // messages, nor preempted by ranks sharing its cores)
};

class TileFarm {
 public:
  using Bytes = std::vector<std::byte>;
  virtual ~TileFarm() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  bool server() const { return rank() == 0; }
  bool distributed() const { return size() > 1; }

  // Tiles [0, count): the server hands them to the workers as they ask (so a faster worker takes more),
  // each with input(t); a worker runs work(t, input) (from several of its threads at once) and its
  // result comes back to the server's collect(t, result), on the server's thread, in arrival order.
  // The server stops handing tiles out once stop() is true. Returns on every process when every tile
  // handed out has come back; returns the number of tiles collected (on the server; 0 elsewhere).
  virtual size_t run(size_t count, const std::function<Bytes(size_t)>& input,
                     const std::function<Bytes(size_t, std::span<const std::byte>)>& work,
                     const std::function<void(size_t, std::span<const std::byte>)>& collect,
                     const std::function<bool()>& stop) = 0;
  // The server's `data` to every process. `idle`: the workers may wait for it indefinitely (an
  // interactive server waiting for its user), without the timeout that catches a hung rank.
  virtual void broadcast(Bytes& data, bool idle = false) = 0;
  // The server's value of `v` (plain data: a flag, a small array) to every process.
  template <typename T>
  void broadcast_value(T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    Bytes b(sizeof(T));
    std::memcpy(b.data(), &v, sizeof(T));
    broadcast(b);
    if (b.size() != sizeof(T)) throw std::runtime_error("a broadcast value of another size");
    std::memcpy(&v, b.data(), sizeof(T));
  }
  // Every process's `values` (same length everywhere) added element-wise, modulo 2^64, into the
  // server's `values`; the others' are left as they were.
  virtual void sum_to_server(std::vector<uint64_t>& values) = 0;
  virtual FarmStats stats() const = 0;
};

}  // namespace candela
