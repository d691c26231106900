#include "bench/bench.hpp"

#include <CLI/CLI.hpp>
#include <mujoco/mujoco.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <string>

#include "engine/parallel.hpp"

namespace curio {

void add_env_bench_command(CLI::App& bench);
void add_update_bench_command(CLI::App& bench);
void add_train_bench_command(CLI::App& bench);
void add_checkpoint_bench_command(CLI::App& bench);

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double resident_kib() {
  std::ifstream in("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  if (!(in >> pages_total >> pages_resident)) return -1;
  return static_cast<double>(pages_resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / 1024.0;
}

namespace {

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(colon + 2);
    }
  }
  return "unknown";
}

std::string json_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

std::string bench_context_json() {
  char host[256] = {0};
  gethostname(host, sizeof(host) - 1);
  return "\"machine\":\"" + json_escape(host) + "\",\"cpu\":\"" + json_escape(cpu_model()) +
         "\",\"hardware_threads\":" + std::to_string(hardware_threads()) + ",\"build_flags\":\"" +
         json_escape(CURIO_BUILD_FLAGS) + "\",\"mujoco_version\":" + std::to_string(mj_version());
}

void add_bench_commands(CLI::App& app) {
  auto* bench = app.add_subcommand("bench", "benchmarks (JSON lines on stdout)");
  bench->require_subcommand(1);
  add_env_bench_command(*bench);
  add_update_bench_command(*bench);
  add_train_bench_command(*bench);
  add_checkpoint_bench_command(*bench);
}

}  // namespace curio
