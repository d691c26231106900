#pragma once
// Benchmarks reachable from the command line as `curio bench <name>`.
#include <string>

namespace CLI {
class App;
}

namespace curio {

void add_bench_commands(CLI::App& app);

// facts every benchmark line carries: "machine", "cpu", "build_flags", "mujoco_version"
std::string bench_context_json();
// seconds on a monotonic clock
double now_seconds();
// this process's resident memory in KiB (/proc/self/statm), or -1 where it cannot be read
double resident_kib();

}  // namespace curio
