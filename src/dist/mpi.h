// Distributed rendering on Open MPI (docs/DISTRIBUTED.md): the only code that includes <mpi.h>.
//
// `mpirun -n N candela render|walk ...` starts N copies of the same binary. Each loads the scene and
// parses the options; rank 0 is the server (film, estimate merge, outputs), the others render the
// tiles it hands out (render/tile_farm.h). Started without mpirun, nothing here touches MPI and
// everything runs in one process.
#pragma once

#include <memory>
#include <string>

#include "render/tile_farm.h"

namespace candela {

// True when this process was started by mpirun / mpiexec (Open MPI's or PMIx's environment).
bool launched_by_mpi();

struct MpiSettings {
  // A process that sends nothing for this long while the others wait for it stops the job with a
  // message from the one that waited (0: wait forever).
  double timeout_seconds = 120;
};

// One per process, for the whole run: MPI_Init_thread on construction, MPI_Finalize on destruction.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  const std::string& host() const { return host_; }
  TileFarm& farm() { return *farm_; }
  void set(const MpiSettings& s);

  // Every rank's `key` (scene contents, options, build) against rank 0's: empty when all agree, else
  // one line naming the first rank that differs and what differs (the same text on every rank).
  std::string mismatch(const std::string& what, const std::string& key);

  // Stops every process at once (MPI_Abort), after printing `message` on this process's stderr.
  [[noreturn]] void abort(const std::string& message, int code);

 private:
  int rank_ = 0, size_ = 1;
  std::string host_;
  std::unique_ptr<TileFarm> farm_;
};

}  // namespace candela
