// The CLI's side of distributed rendering (docs/DISTRIBUTED.md): the process's MPI session when it was
// started by mpirun, the start-up check that every rank runs the same build on the same scene with the
// same options, and the checkpoint key of a render.
#pragma once

#include <string>
#include <vector>

#include "dist/mpi.h"
#include "scene/scene.h"

namespace candela {

// Set by main() for the whole run when started by mpirun; nullptr otherwise.
void set_mpi_session(MpiSession* session);
MpiSession* mpi_session();
// The farm to render on: the session's when it has more than one process, else nullptr.
TileFarm* distributed_farm();
// True on ranks other than 0 of a distributed run (they write no files and print nothing).
bool is_worker();

// Throws UserError (the same line on every rank) when a rank's binary, scene contents or command line
// differs from rank 0's. Collective; does nothing outside a distributed run.
void check_ranks_agree(const Scene& scene, const std::vector<std::string>& args);

// What a render's image depends on, for checkpoints: the command line without the options that only
// say where outputs go, how long to render or how many threads, plus the scene's contents.
std::string render_checkpoint_key(const Scene& scene, const std::vector<std::string>& args);

// The scene as loaded: a hash of its geometry, materials' colours, lights' powers and cameras' names,
// with its mesh and light counts. Equal on every rank that loaded the same scene; view files record it.
std::string scene_fingerprint(const Scene& scene);

// The raw command line (after the program name), for the checks above.
void set_command_line(int argc, char** argv);
const std::vector<std::string>& command_line();

}  // namespace candela
