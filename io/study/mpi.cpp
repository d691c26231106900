#include "io/study/mpi.hpp"

#include <cstdio>
#include <cstdlib>

#ifdef CURIO_HAVE_MPI
// the C API only (mpi.h would otherwise pull in the removed MPI-2 C++ bindings)
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace curio {

#ifdef CURIO_HAVE_MPI
namespace {
bool g_active = false;
int g_rank = 0, g_size = 1;
constexpr int kTagAsk = 1, kTagRun = 2;
}  // namespace

bool study_mpi_start(int& argc, char**& argv) {
  // only under a launcher: a plain `curio study` never starts MPI (a singleton init is slow)
  const char* size = std::getenv("OMPI_COMM_WORLD_SIZE");
  if (!size) size = std::getenv("PMI_SIZE");
  if (!size || std::atoi(size) < 2) return false;
  MPI_Init(&argc, &argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_size);
  g_active = true;
  return true;
}

bool study_mpi_active() { return g_active; }
int study_mpi_rank() { return g_rank; }

int study_mpi_schedule(const std::vector<StudyRun>& runs, const std::vector<int>& todo,
                       const std::function<bool(const StudyRun&)>& run_one) {
  if (g_rank == 0) {
    // answer every request with the next run, then with -1 once per worker
    int next = 0, failed = 0, stopped = 0;
    while (stopped < g_size - 1) {
      int msg[2];  // {index of the finished run or -1, 1 if it succeeded}
      MPI_Status st;
      MPI_Recv(msg, 2, MPI_INT, MPI_ANY_SOURCE, kTagAsk, MPI_COMM_WORLD, &st);
      if (msg[0] >= 0 && msg[1] == 0) {
        ++failed;
        std::fprintf(stderr, "curio study: run %s failed on rank %d; see %s\n", runs[static_cast<size_t>(msg[0])].dir.c_str(),
                     st.MPI_SOURCE, runs[static_cast<size_t>(msg[0])].log.c_str());
      }
      int job = next < static_cast<int>(todo.size()) ? todo[static_cast<size_t>(next++)] : -1;
      if (job < 0) ++stopped;
      else std::fprintf(stderr, "curio study: rank %d runs %s\n", st.MPI_SOURCE, runs[static_cast<size_t>(job)].dir.c_str());
      MPI_Send(&job, 1, MPI_INT, st.MPI_SOURCE, kTagRun, MPI_COMM_WORLD);
    }
    return failed;
  }
  int msg[2] = {-1, 1};
  for (;;) {
    MPI_Send(msg, 2, MPI_INT, 0, kTagAsk, MPI_COMM_WORLD);
    int job = -1;
    MPI_Recv(&job, 1, MPI_INT, 0, kTagRun, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (job < 0) return 0;
    msg[0] = job;
    msg[1] = run_one(runs[static_cast<size_t>(job)]) ? 1 : 0;
  }
}

void study_mpi_finish() {
  if (!g_active) return;
  MPI_Barrier(MPI_COMM_WORLD);
  MPI_Finalize();
  g_active = false;
}

void study_mpi_abort(int code) {
  std::fflush(nullptr);
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

#else

bool study_mpi_start(int&, char**&) { return false; }
bool study_mpi_active() { return false; }
int study_mpi_rank() { return 0; }
int study_mpi_schedule(const std::vector<StudyRun>&, const std::vector<int>&, const std::function<bool(const StudyRun&)>&) {
  return 0;
}
void study_mpi_finish() {}
void study_mpi_abort(int code) { std::_Exit(code); }

#endif

}  // namespace curio
