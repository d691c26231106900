// curio: the command-line entry point (composition root of io/ commands and bench/ programs).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>

#include "bench/bench.hpp"
#include "engine/error.hpp"
#include "io/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"curio: vectorised MuJoCo simulation and off-policy RL on CPU cores"};
  app.require_subcommand(1);
  curio::add_io_commands(app);
  curio::add_train_commands(app);
  curio::add_info_command(app);
  curio::add_study_command(app);
  curio::add_bench_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const curio::Error& e) {
    std::fprintf(stderr, "curio: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "curio: internal error: %s\n", e.what());
    return 3;
  }
  return 0;
}
