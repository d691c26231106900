// curio: the command-line entry point (composition root of io/ commands and bench/ programs).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>

#include "bench/bench.hpp"
#include "engine/error.hpp"
#include "io/cli/commands.hpp"
#include "io/study/mpi.hpp"

#include <csignal>
#include <cstring>

int main(int argc, char** argv) {
  // a file size limit (RLIMIT_FSIZE) then fails the write with EFBIG, reported like a full disk,
  // instead of killing the process with SIGXFSZ halfway through a file
  std::signal(SIGXFSZ, SIG_IGN);
  // `mpirun -np K curio study ...` (a build with MPI): every rank runs the study command
  const bool mpi = argc > 1 && std::strcmp(argv[1], "study") == 0 && curio::study_mpi_start(argc, argv);
  CLI::App app{"curio: vectorised MuJoCo simulation and off-policy RL on CPU cores"};
  app.require_subcommand(1);
  curio::add_io_commands(app);
  curio::add_train_commands(app);
  curio::add_info_command(app);
  curio::add_study_command(app);
  curio::add_bench_commands(app);
  int code = 0;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every other parse error is a named error like any other (exit
    // 2, docs/faults.md), not CLI11's own codes (105-120)
    code = app.exit(e) == 0 ? 0 : 2;
  } catch (const curio::Error& e) {
    std::fprintf(stderr, "curio: error: %s\n", e.what());
    code = 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "curio: internal error: %s\n", e.what());
    code = 3;
  }
  if (mpi) {
    if (code != 0) curio::study_mpi_abort(code);
    curio::study_mpi_finish();
  }
  return code;
}
