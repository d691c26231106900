#pragma once
// The io module's command-line commands (`curio envs`, `curio rollout`), added to a CLI11 app.
namespace CLI {
class App;
}

namespace curio {

void add_io_commands(CLI::App& app);

}  // namespace curio
