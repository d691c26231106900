#pragma once
// `mpirun -np K curio study FILE.toml`: the study's runs spread over MPI ranks on any number of
// machines that share the study directory (Open MPI, an optional build feature: CURIO_WITH_MPI,
// on when found). Rank 0 assigns runs to the other ranks one at a time as they ask for work and
// writes the report at the end; every other rank runs what it is given as a child curio process.
// A rank that dies loses only its current run, which checkpointed as it went and is resumed by
// the next invocation. Without MPI, or when not started by mpirun, the study runs locally.
#include <functional>
#include <vector>

#include "io/study/study.hpp"

namespace curio {

// true when this build has MPI and the process was started by an MPI launcher with > 1 rank
// (MPI is then initialised; call study_mpi_finish before exiting)
bool study_mpi_start(int& argc, char**& argv);
bool study_mpi_active();
int study_mpi_rank();
// rank 0: hand out the runs runs[todo[k]] to the worker ranks, one at a time as they ask, and
// collect their results; other ranks: run what rank 0 sends with `run_one` (true on success).
// Every rank passes the same `runs`. Returns the number of failed runs (rank 0) or 0
int study_mpi_schedule(const std::vector<StudyRun>& runs, const std::vector<int>& todo,
                       const std::function<bool(const StudyRun&)>& run_one);
void study_mpi_finish();
// an error on any rank ends the whole job (no rank waits for a message that never comes)
[[noreturn]] void study_mpi_abort(int code);

}  // namespace curio
