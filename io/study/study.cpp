// Study files, run bookkeeping and the report (see study.hpp).
#include "io/study/study.hpp"

#include <toml++/toml.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <set>
#include <sstream>

#include "algorithms/registry.hpp"
#include "algorithms/statistics.hpp"
#include "engine/error.hpp"
#include "engine/env_pool.hpp"
#include "envs/registry.hpp"
#include "io/files/curves.hpp"
#include "io/files/hdf5.hpp"
#include "io/files/atomic_file.hpp"
#include "io/files/checkpoint.hpp"
#include "io/config/config.hpp"
#include "io/files/run_lock.hpp"
#include "io/config/train_config.hpp"

namespace curio {
namespace fs = std::filesystem;

namespace {

std::string read_file(const std::string& path) { return read_regular_file(path, "study file"); }

// typed reads of a table's keys, naming the file and key on error
struct Reader {
  const std::string& file;
  const toml::table& table;
  std::string section;

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw Error("study file " + file + ": " + (section.empty() ? "" : section + ".") + key + " " + what);
  }
  void only(std::initializer_list<const char*> keys) const {
    for (const auto& [k, v] : table) {
      bool known = false;
      for (const char* n : keys) known = known || k.str() == n;
      if (!known) {
        std::string list;
        for (const char* n : keys) list += std::string(list.empty() ? "" : ", ") + n;
        fail(std::string(k.str()), "is not a study key (known: " + list + ")");
      }
    }
  }
  std::optional<std::string> string(const char* key) const {
    const toml::node* n = table.get(key);
    if (!n) return std::nullopt;
    if (!n->is_string()) fail(key, "must be a string");
    return n->as_string()->get();
  }
  std::optional<std::int64_t> integer(const char* key) const {
    const toml::node* n = table.get(key);
    if (!n) return std::nullopt;
    if (!n->is_integer()) fail(key, "must be an integer");
    return n->as_integer()->get();
  }
  std::vector<std::string> strings(const char* key) const {
    return array<std::string>(key, "must be an array of strings", [](const toml::node& e) { return e.is_string(); });
  }
  std::vector<std::int64_t> integers(const char* key) const {
    return array<std::int64_t>(key, "must be an array of integers", [](const toml::node& e) { return e.is_integer(); });
  }
  // an array whose every element is(), read as T; absent: empty
  template <class T, class Is>
  std::vector<T> array(const char* key, const char* what, Is is) const {
    std::vector<T> out;
    const toml::node* n = table.get(key);
    if (!n) return out;
    if (!n->is_array()) fail(key, what);
    for (const toml::node& e : *n->as_array()) {
      if (!is(e)) fail(key, what);
      out.push_back(*e.value<T>());
    }
    return out;
  }
};

bool valid_name(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.';
  }) && s != "." && s != "..";
}

}  // namespace

// every variant's configuration on every task, resolved as its runs will start (spawn_run in
// study_command.cpp: env, algorithm, budget, seed, then the study's and the variant's `set`), and
// checked with the run's own schema, task parameters and visitation plane, so that a bad key or
// value is named before anything is created rather than failing in the runs
void check_run_configs(const StudySpec& s, bool memory) {
  for (const auto& env : s.envs)
    for (const auto& v : s.variants) {
      try {
        ConfigSources src;
        src.flags = {{"env.id", env}, {"algo.name", v.algo}, {"run.steps", s.steps}, {"run.seed", s.seeds.front()}};
        src.sets = s.sets;
        src.sets.insert(src.sets.end(), v.sets.begin(), v.sets.end());
        const Config cfg = resolve_config(train_schema(), src);
        const RunSetup run = build_run(cfg);
        if (memory) check_run_memory(run.trainer, run.task->info());
      } catch (const Error& e) {
        throw Error("study file " + s.file + ": variant '" + v.name + "' on " + env + ": " + e.what());
      }
    }
}

namespace {

// [study].seeds: a count (seeds 0 .. count - 1) or a list of distinct seeds >= 0
std::vector<std::int64_t> read_seeds(const Reader& r, const toml::table& study) {
  constexpr std::int64_t kMaxSeeds = 100000;
  std::vector<std::int64_t> seeds;
  if (const toml::node* n = study.get("seeds"); n && n->is_integer()) {
    const std::int64_t count = n->as_integer()->get();
    if (count < 1 || count > kMaxSeeds) r.fail("seeds", "a count must lie in [1, " + std::to_string(kMaxSeeds) + "]");
    for (std::int64_t k = 0; k < count; ++k) seeds.push_back(k);
  } else {
    seeds = r.integers("seeds");
  }
  if (seeds.empty()) r.fail("seeds", "must be a count or a list of seeds");
  if (static_cast<std::int64_t>(seeds.size()) > kMaxSeeds)
    r.fail("seeds", "lists " + std::to_string(seeds.size()) + " seeds; at most " + std::to_string(kMaxSeeds));
  std::set<std::int64_t> seen;
  for (auto seed : seeds) {
    if (seed < 0) r.fail("seeds", "must be >= 0");
    if (!seen.insert(seed).second) r.fail("seeds", "lists seed " + std::to_string(seed) + " twice");
  }
  return seeds;
}

// the [study] table: name, out, envs, algos (one variant each), seeds, steps, set
void read_study_table(StudySpec& s, const toml::table& study) {
  const Reader r{s.file, study, "study"};
  r.only({"name", "out", "envs", "algos", "seeds", "steps", "set"});
  s.name = r.string("name").value_or("");
  if (!valid_name(s.name)) r.fail("name", "must be a word of letters, digits, '_', '-', '.'");
  const fs::path base = fs::path(s.file).parent_path();
  s.out = (base / r.string("out").value_or(s.name)).lexically_normal().string();
  s.envs = r.strings("envs");
  if (s.envs.empty()) r.fail("envs", "must list at least one task");
  for (const auto& e : s.envs) (void)find_task(e);  // unknown ids throw, listing the known ones
  for (const auto& a : r.strings("algos")) {
    (void)find_algorithm(a);
    s.variants.push_back({a, a, {}});
  }
  std::set<std::string> seen;
  for (const auto& e : s.envs)
    if (!seen.insert(e).second) r.fail("envs", "lists " + e + " twice");
  s.seeds = read_seeds(r, study);
  s.steps = r.integer("steps").value_or(0);
  if (s.steps < 1) r.fail("steps", "must be an integer >= 1");
  s.sets = r.strings("set");
}

// the [[variant]] tables after study.algos' variants; names unique
void read_variants(StudySpec& s, const toml::table& root) {
  if (const toml::node* v = root.get("variant")) {
    if (!v->is_array_of_tables()) throw Error("study file " + s.file + ": variant must be [[variant]] tables");
    for (const toml::node& t : *v->as_array()) {
      const Reader vr{s.file, *t.as_table(), "variant"};
      vr.only({"name", "algo", "set"});
      StudyVariant var;
      var.name = vr.string("name").value_or("");
      if (!valid_name(var.name)) vr.fail("name", "must be a word of letters, digits, '_', '-', '.'");
      var.algo = vr.string("algo").value_or("");
      (void)find_algorithm(var.algo);
      var.sets = vr.strings("set");
      s.variants.push_back(std::move(var));
    }
  }
  if (s.variants.empty()) throw Error("study file " + s.file + ": no variants (study.algos or [[variant]])");
  std::set<std::string> names;
  for (const auto& var : s.variants)
    if (!names.insert(var.name).second) throw Error("study file " + s.file + ": variant '" + var.name + "' is listed twice");
}

// the [report] table: checkpoints of the budget, last_k, bootstrap, baseline, thresholds
void read_report(StudySpec& s, const toml::table& rep) {
  const Reader rr{s.file, rep, "report"};
  rr.only({"steps", "last_k", "bootstrap", "seed", "baseline", "threshold", "reference_steps"});
  s.report_steps = rr.integers("steps");
  for (auto k : s.report_steps)
    if (k < 1 || k > s.steps)
      rr.fail("steps", std::to_string(k) + " lies outside the study's budget [1, " + std::to_string(s.steps) + "]");
  s.last_k = static_cast<int>(rr.integer("last_k").value_or(3));
  if (s.last_k < 1) rr.fail("last_k", "must be >= 1");
  s.bootstrap = static_cast<int>(rr.integer("bootstrap").value_or(2000));
  if (s.bootstrap < 100) rr.fail("bootstrap", "must be >= 100 resamples");
  s.bootstrap_seed = static_cast<std::uint64_t>(rr.integer("seed").value_or(0));
  s.baseline = rr.string("baseline").value_or("");
  s.reference_steps = rr.integer("reference_steps").value_or(0);
  if (s.reference_steps < 0) rr.fail("reference_steps", "must be >= 0");
  const bool known = std::any_of(s.variants.begin(), s.variants.end(), [&](const StudyVariant& v) { return v.name == s.baseline; });
  if (!s.baseline.empty() && !known) rr.fail("baseline", "names no variant of the study");
  if (const toml::table* th = rep["threshold"].as_table())
    for (const auto& [k, v] : *th) {
      if (!v.is_number()) rr.fail("threshold." + std::string(k.str()), "must be a number");
      if (std::find(s.envs.begin(), s.envs.end(), std::string(k.str())) == s.envs.end())
        rr.fail("threshold." + std::string(k.str()), "names no task of the study (envs)");
      s.thresholds[std::string(k.str())] = v.value<double>().value();
    }
}

}  // namespace

StudySpec load_study(const std::string& path) {
  StudySpec s;
  s.file = path;
  s.text = read_file(path);
  toml::table root;
  try {
    root = toml::parse(s.text, path);
  } catch (const toml::parse_error& e) {
    throw Error("study file " + path + ": " + std::string(e.description()) + " at line " +
                std::to_string(e.source().begin.line) + ", column " + std::to_string(e.source().begin.column));
  }
  for (const auto& [k, v] : root)
    if (k.str() != "study" && k.str() != "variant" && k.str() != "report")
      throw Error("study file " + path + ": unknown section [" + std::string(k.str()) + "] (known: study, variant, report)");
  const toml::table* study = root["study"].as_table();
  if (!study) throw Error("study file " + path + ": no [study] table");
  read_study_table(s, *study);
  read_variants(s, root);
  if (const toml::table* rep = root["report"].as_table()) read_report(s, *rep);
  if (s.baseline.empty()) s.baseline = s.variants.front().name;
  check_run_configs(s, /*memory=*/false);  // runs are checked against the machine when they start
  return s;
}

std::vector<StudyRun> study_runs(const StudySpec& s) {
  std::vector<StudyRun> runs;
  for (const auto& env : s.envs)
    for (const auto& v : s.variants)
      for (auto seed : s.seeds) {
        StudyRun r;
        r.env = env;
        r.variant = v.name;
        r.algo = v.algo;
        r.seed = seed;
        r.dir = (fs::path(s.out) / env / v.name / ("s" + std::to_string(seed))).string();
        r.log = (fs::path(s.out) / "logs" / (env + "__" + v.name + "__s" + std::to_string(seed) + ".log")).string();
        r.sets = s.sets;
        r.sets.insert(r.sets.end(), v.sets.begin(), v.sets.end());
        runs.push_back(std::move(r));
      }
  return runs;
}

const char* state_name(RunState s) {
  switch (s) {
    case RunState::kNew: return "new";
    case RunState::kPartial: return "partial";
    case RunState::kDone: return "done";
    case RunState::kBusy: return "busy";
  }
  return "?";
}

namespace {

// env steps of the last row of a run's progress.csv (0 when it has none)
std::int64_t logged_steps(const std::string& dir) {
  std::ifstream in(fs::path(dir) / "progress.csv");
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  if (last.empty() || !(last[0] >= '0' && last[0] <= '9')) return 0;
  return std::strtoll(last.c_str(), nullptr, 10);
}

}  // namespace

namespace {

// keys that never change a run's results (docs of train_schema; checkpoint.minutes only moves
// which steps get checkpoints)
bool result_neutral(const std::string& key) {
  for (const char* prefix : {"checkpoint.", "io.", "replay."})
    if (key.rfind(prefix, 0) == 0) return true;
  return key == "run.threads" || key == "run.learner_threads";
}

}  // namespace

std::vector<std::string> run_config_drift(const StudyRun& r, std::int64_t budget) {
  const fs::path file = fs::path(r.dir) / "config.toml";
  if (!fs::exists(file)) return {};
  // now: what spawn_run would start it with (study_command.cpp)
  ConfigSources now_src;
  now_src.flags = {{"env.id", r.env}, {"algo.name", r.algo}, {"run.steps", budget}, {"run.seed", r.seed}};
  now_src.sets = r.sets;
  const Config now = resolve_config(train_schema(), now_src);
  // then: the run's file over the defaults; keys an older build had and this one dropped are
  // passed over (an old sac run's file names every algorithm's section of its day)
  Config then(train_schema());
  try {
    then.load_file(file.string(), /*skip_unknown=*/true);
  } catch (const Error& e) {
    return {std::string("config.toml cannot be read: ") + e.what()};
  }
  // an algorithm's own keys: the sections other algorithms declare are not its results' business
  std::set<std::string> foreign;
  for (const AlgorithmEntry* e : algorithms())
    for (const ConfigKey& k : e->keys) foreign.insert(k.name);
  for (const ConfigKey& k : find_algorithm(r.algo).keys) foreign.erase(k.name);
  std::vector<std::string> out;
  for (const ConfigKey& k : now.schema()) {
    if (result_neutral(k.name) || foreign.count(k.name)) continue;
    if (then.value(k.name) == now.value(k.name)) continue;
    out.push_back(k.name + " = " + config_value_toml(then.value(k.name)) + " in the run, " +
                  config_value_toml(now.value(k.name)) + " now");
  }
  return out;
}

namespace {

// the budget an archived run finished (archive_study writes the marker)
std::optional<std::int64_t> archived_steps(const std::string& dir) {
  const fs::path marker = fs::path(dir) / kArchiveMarker;
  if (!fs::exists(marker)) return std::nullopt;
  toml::table t;
  try {
    t = toml::parse_file(marker.string());
  } catch (const toml::parse_error& e) {
    throw Error("archived run " + dir + ": " + kArchiveMarker + " cannot be read: " + std::string(e.description()));
  }
  const auto steps = t["steps"].value<std::int64_t>();
  if (!steps || *steps < 1) throw Error("archived run " + dir + ": " + kArchiveMarker + " has no steps >= 1");
  return steps;
}

}  // namespace

RunStatus run_status(const StudyRun& r, std::int64_t budget) {
  RunStatus st;
  if (!fs::exists(r.dir)) return st;
  if (const auto steps = archived_steps(r.dir)) {
    if (*steps != budget)
      throw Error("archived run " + r.dir + " finished " + std::to_string(*steps) + " steps, the study's budget is " +
                  std::to_string(budget) + " (an archive of another budget: move it away)");
    st.state = RunState::kDone;
    st.steps = budget;
    st.archived = true;
    return st;
  }
  st.steps = logged_steps(r.dir);
  if (const auto holder = run_lock_holder(r.dir)) {
    st.state = RunState::kBusy;
    st.holder = *holder;
    return st;
  }
  // done: the newest checkpoint (LATEST, written last) is at the budget
  std::ifstream latest(fs::path(r.dir) / "checkpoints" / "LATEST");
  std::string name;
  char want[64];
  std::snprintf(want, sizeof want, "ckpt-%012lld.h5", static_cast<long long>(budget));
  if (latest >> name && name == want && fs::exists(fs::path(r.dir) / "policy.h5")) {
    st.state = RunState::kDone;
    st.steps = budget;
  } else {
    st.state = fs::exists(fs::path(r.dir) / "config.toml") ? RunState::kPartial : RunState::kNew;
  }
  return st;
}

bool archive_run(const StudySpec& s, const StudyRun& r, const std::string& dest) {
  const RunStatus st = run_status(r, s.steps);
  if (st.state != RunState::kDone || st.archived) return false;
  const fs::path to = fs::path(dest) / fs::relative(r.dir, s.out);
  if (archived_steps(to.string())) return false;  // archived before: a finished run does not change
  try {
    fs::create_directories(to);
    {
      std::ifstream in(fs::path(r.dir) / "config.toml");
      if (!in) throw Error("cannot read " + (fs::path(r.dir) / "config.toml").string());
      publish_text((to / "config.toml").string(), std::string((std::istreambuf_iterator<char>(in)), {}));
    }
    write_curves((to / "curves.h5").string(), read_curves((fs::path(r.dir) / "curves.h5").string()));
    // the marker last: a directory without it is not a finished run
    std::ostringstream marker;
    marker << "# written by `curio study --archive`: this run finished; its config.toml and curves.h5 are here,\n"
           << "# its checkpoints and policy.h5 are not (io/study/study.hpp)\n"
           << "steps = " << s.steps << "\n"
           << "from = " << toml::value<std::string>(fs::absolute(r.dir).string()) << "\n"
           << "archived_utc = \"" << h5::utc_now_iso8601() << "\"\n";
    publish_text((to / kArchiveMarker).string(), marker.str());
  } catch (const std::exception& e) {
    const std::string problem = storage_problem(e.what());
    if (problem.empty()) throw Error("run " + r.dir + " could not be archived to " + to.string() + ": " + e.what());
    // one readable line (the run itself is untouched)
    throw Error("run " + r.dir + " could not be archived to " + to.string() + ": " + problem + free_space_note(dest) +
                "; the run is intact, and the same command with --archive adds it once the problem is fixed");
  }
  return true;
}

int import_archive(const StudySpec& s, const std::string& dest) {
  int copied = 0;
  for (const StudyRun& r : study_runs(s)) {
    const fs::path from = fs::path(dest) / fs::relative(r.dir, s.out);
    if (fs::exists(r.dir) || !archived_steps(from.string())) continue;
    fs::create_directories(r.dir);
    for (const char* name : {"config.toml", "curves.h5"}) fs::copy_file(from / name, fs::path(r.dir) / name);
    fs::copy_file(from / kArchiveMarker, fs::path(r.dir) / kArchiveMarker);  // last: then it is a finished run
    ++copied;
  }
  return copied;
}

int archive_study(const StudySpec& s, const std::string& dest) {
  int added = 0;
  for (const StudyRun& r : study_runs(s)) added += archive_run(s, r, dest);
  return added;
}

}  // namespace curio
