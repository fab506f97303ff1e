// Farms inside this process (render/tile_farm.h), so that every driver has one tile loop:
//
// - ThreadFarm, the farm of one process: run() renders every tile here on this process's threads
//   (oneTBB). It is what render(), the frame loop and the viewer's mirror use without MPI. Its work
//   shares the server's memory: `input` is never called, `work` gets an empty input, and whatever it
//   returns goes to `collect` (under a lock, in completion order), so a driver ships bytes only when
//   `farm.distributed()`.
// - LoopbackFarm, several ranks in one process: rank r's TileFarm is used by one thread of its own, and
//   the ranks talk through in-memory queues with the semantics of the MPI farm (dist/mpi.h): a shared
//   tile queue (a faster rank takes more), broadcasts, sums. Each rank keeps its own scene and state,
//   as processes do, so the distributed drivers (render(), FrameRenderer, FrameMirror, wire) are
//   tested without mpirun. Rank 0 renders no tiles, as with MPI.
#pragma once

#include <memory>

#include "render/tile_farm.h"

namespace candela {

class ThreadFarm final : public TileFarm {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  size_t run(size_t count, const std::function<Bytes(size_t)>& input,
             const std::function<Bytes(size_t, std::span<const std::byte>)>& work,
             const std::function<void(size_t, std::span<const std::byte>)>& collect,
             const std::function<bool()>& stop) override;
  void broadcast(Bytes&, bool) override {}
  void sum_to_server(std::vector<uint64_t>&) override {}
  FarmStats stats() const override;

 private:
  FarmStats stats_;
};

// `farm` when it spans several processes, else `local` (a ThreadFarm the caller keeps).
inline TileFarm& farm_or_local(TileFarm* farm, ThreadFarm& local) {
  return farm && farm->distributed() ? *farm : local;
}

class LoopbackFarm {
 public:
  explicit LoopbackFarm(int size);
  ~LoopbackFarm();
  // Rank r's end; each is used by one thread only (the thread of that rank).
  TileFarm& rank(int r);
  int size() const;

 private:
  struct Hub;
  std::unique_ptr<Hub> hub_;
};

}  // namespace candela
