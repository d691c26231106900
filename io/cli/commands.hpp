#pragma once
// The io module's command-line commands (`curio envs`, `curio rollout`), added to a CLI11 app.
namespace CLI {
class App;
}

namespace curio {

void add_io_commands(CLI::App& app);
// `curio train`, `curio eval` (io/cli/train_command.cpp)
void add_train_commands(CLI::App& app);
// `curio info` (io/cli/info_command.cpp)
void add_info_command(CLI::App& app);
// `curio study` (io/cli/study_command.cpp)
void add_study_command(CLI::App& app);

}  // namespace curio
