// A study's report: compute, then present (report.hpp).
#include "io/study/report.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>

#include "engine/env_pool.hpp"
#include "engine/error.hpp"
#include "envs/registry.hpp"
#include "io/files/atomic_file.hpp"
#include "io/files/curves.hpp"
#include "io/files/hdf5.hpp"

namespace curio {
namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

RunCurves load_run(const StudyRun& r) {
  const Curves c = read_curves((fs::path(r.dir) / "curves.h5").string());
  RunCurves out;
  out.seed = r.seed;
  out.first_goal = kNaN;
  const auto it = c.series.find("eval/return_mean");
  if (it == c.series.end()) throw Error("run " + r.dir + ": curves.h5 has no eval/return_mean");
  for (size_t i = 0; i < c.global_step.size(); ++i)
    if (!std::isnan(it->second[i])) {
      out.eval_steps.push_back(c.global_step[i]);
      out.eval.push_back(it->second[i]);
    }
  if (const auto cov = c.series.find("explore/coverage"); cov != c.series.end()) {
    out.log_steps = c.global_step;
    out.coverage = cov->second;
  }
  if (const auto g = c.series.find("explore/first_goal_step"); g != c.series.end() && !g->second.empty())
    out.first_goal = g->second.back();
  return out;
}

// the value of a series at the last step <= t (NaN when none)
double at_step(const std::vector<std::int64_t>& steps, const std::vector<double>& v, std::int64_t t) {
  double out = kNaN;
  for (size_t i = 0; i < steps.size() && steps[i] <= t; ++i) out = v[i];
  return out;
}

std::vector<double> finite(const std::vector<double>& x) {
  std::vector<double> out;
  for (double v : x)
    if (!std::isnan(v)) out.push_back(v);
  return out;
}

double std_of(const std::vector<double>& x) {
  const double m = mean_of(x);
  double s = 0;
  for (double v : x) s += (v - m) * (v - m);
  return x.size() > 1 ? std::sqrt(s / static_cast<double>(x.size() - 1)) : 0.0;
}

std::string num(double v, int digits = 1) {
  if (std::isnan(v)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

std::string interval_text(const Interval& i, int digits = 1) {
  return num(i.point, digits) + " [" + num(i.lo, digits) + ", " + num(i.hi, digits) + "]";
}

std::string steps_text(std::int64_t s) {
  return s % 1000 == 0 ? std::to_string(s / 1000) + "k" : std::to_string(s);
}

// the mean return of uniformly random actions over `episodes` episodes (one per env of a pool
// seeded with 0): the lower anchor of normalised scores
double random_return(const std::string& env, int episodes) {
  EnvPool pool(make_task(env), EnvPoolOptions{episodes, 1, 0});
  pool.reset();
  const TaskInfo& ti = pool.info();
  Rng rng(0, StreamPurpose::kEnvSample, 0);
  std::vector<float> a(static_cast<size_t>(episodes) * ti.act_dim);
  std::vector<double> ret(static_cast<size_t>(episodes), kNaN);
  for (int left = episodes; left > 0;) {
    for (int i = 0; i < episodes; ++i)
      for (int j = 0; j < ti.act_dim; ++j)
        a[static_cast<size_t>(i) * ti.act_dim + j] = static_cast<float>(rng.uniform(ti.act_low[j], ti.act_high[j]));
    const Batch& b = pool.step(a);
    for (int i = 0; i < episodes; ++i)
      if (b.done(i) && std::isnan(ret[static_cast<size_t>(i)])) {
        ret[static_cast<size_t>(i)] = b.episode_return[i];
        --left;
      }
  }
  return mean_of(ret);
}

// ---- compute ----------------------------------------------------------------------------------

// the per-variant figures of one task, without P(> baseline) (it needs every variant's finals)
VariantReport aggregate_variant(const StudySpec& s, const std::string& name, std::vector<RunCurves> runs,
                                const std::vector<std::int64_t>& steps, double threshold) {
  VariantReport v;
  v.name = name;
  v.runs = std::move(runs);
  if (v.runs.empty()) return v;
  for (const auto& r : v.runs) {
    v.finals.push_back(r.eval.empty() ? kNaN : r.eval.back());
    const size_t k = std::min<size_t>(static_cast<size_t>(s.last_k), r.eval.size());
    const std::vector<double> tail(r.eval.end() - static_cast<std::ptrdiff_t>(k), r.eval.end());
    v.last_k.push_back(mean_of(tail));
    if (!std::isnan(threshold) && v.finals.back() >= threshold) ++v.solved;
    if (!std::isnan(r.first_goal)) {
      ++v.reached_goal;
      v.goal_steps.push_back(r.first_goal);
    }
  }
  v.final_iqm = bootstrap_interval({finite(v.finals)}, iqm_of, s.bootstrap, s.bootstrap_seed);
  v.last_k_iqm = bootstrap_interval({finite(v.last_k)}, iqm_of, s.bootstrap, s.bootstrap_seed);
  v.coverage = !v.runs.front().coverage.empty();
  for (auto t : steps) {
    std::vector<double> x, c;
    for (const auto& r : v.runs) {
      x.push_back(at_step(r.eval_steps, r.eval, t));
      if (!r.coverage.empty()) c.push_back(at_step(r.log_steps, r.coverage, t));
    }
    x = finite(x);
    c = finite(c);
    const Interval i = x.empty() ? Interval{kNaN, kNaN, kNaN} : bootstrap_interval({x}, iqm_of, s.bootstrap, s.bootstrap_seed);
    v.mean.push_back(mean_of(x));
    v.median.push_back(x.empty() ? kNaN : median_of(x));
    v.iqm.push_back(i.point);
    v.iqm_lo.push_back(i.lo);
    v.iqm_hi.push_back(i.hi);
    if (v.coverage) v.coverage_iqm.push_back(c.empty() ? kNaN : iqm_of(c));
  }
  return v;
}

// normalised final scores where Tianshou publishes a SAC return at the study's reference steps
std::optional<ReferenceRow> reference_row(const StudySpec& s, const TaskEntry& task) {
  const std::int64_t ref_steps = s.reference_steps > 0 ? s.reference_steps : s.steps;
  const ReferenceReturn* ref = find_reference(task, "Tianshou", "SAC", ref_steps);
  if (ref == nullptr) return std::nullopt;
  ReferenceRow row;
  row.steps = ref_steps;
  row.mean = ref->mean;
  row.std = ref->std;
  if (const ReferenceReturn* td3 = find_reference(task, "Tianshou", "TD3", ref_steps)) {
    row.td3_mean = td3->mean;
    row.td3_std = td3->std;
  }
  row.random_return = random_return(std::string(task.id), 10);
  return row;
}

TaskReport aggregate_task(const StudySpec& s, const std::vector<StudyRun>& runs, const std::string& env) {
  const TaskEntry& entry = find_task(env);
  TaskReport t;
  t.env = env;
  t.threshold = s.thresholds.count(env) ? s.thresholds.at(env) : entry.reward_threshold;
  const TaskInfo& info = entry.make(entry.defaults())->info();
  t.goal_task = info.termination_is_goal || info.positive_reward_is_goal;
  std::map<std::string, std::vector<RunCurves>> loaded;
  for (const auto& r : runs)
    if (r.env == env && run_status(r, s.steps).state == RunState::kDone) loaded[r.variant].push_back(load_run(r));
  // the aggregation steps: the study's, or the evaluation steps of the first finished run (in
  // the order of the variants' names)
  t.steps = s.report_steps;
  if (t.steps.empty())
    for (const auto& [name, rc] : loaded)
      if (!rc.empty()) {
        t.steps = rc.front().eval_steps;
        break;
      }
  for (const auto& v : s.variants) t.variants.push_back(aggregate_variant(s, v.name, loaded[v.name], t.steps, t.threshold));
  // P(final > baseline's final), on the finite finals
  const auto baseline = std::find_if(t.variants.begin(), t.variants.end(),
                                     [&](const VariantReport& v) { return v.name == s.baseline; });
  const std::vector<double> base = baseline == t.variants.end() ? std::vector<double>{} : finite(baseline->finals);
  for (auto& v : t.variants) {
    const std::vector<double> fin = finite(v.finals);
    if (v.name != s.baseline && !base.empty() && !fin.empty())
      v.poi = probability_of_improvement({fin}, {base}, s.bootstrap, s.bootstrap_seed);
  }
  t.reference = reference_row(s, entry);
  if (t.reference)
    for (auto& v : t.variants) {
      const std::vector<double> fin = finite(v.finals);
      if (fin.empty()) continue;
      NormalisedScores n;
      const ReferenceRow& ref = *t.reference;
      for (double y : fin) {
        n.finals.push_back(100.0 * (y - ref.random_return) / (ref.mean - ref.random_return));
        n.above_reference += y >= ref.mean;
      }
      n.iqm = bootstrap_interval({n.finals}, iqm_of, s.bootstrap, s.bootstrap_seed);
      v.normalised = std::move(n);
    }
  return t;
}

void ensure_group(h5::File& f, const std::string& path) {
  std::string at;
  std::stringstream in(path);
  for (std::string part; std::getline(in, part, '/');) {
    if (part.empty()) continue;
    at += (at.empty() ? "" : "/") + part;
    if (!f.exists(at)) f.create_group(at);
  }
}


// ---- study.h5 -----------------------------------------------------------------------------------

void write_variant_h5(h5::File& f, const TaskReport& t, const VariantReport& v) {
  const std::string g = "aggregate/" + t.env + "/" + v.name;
  ensure_group(f, g);
  const auto put = [&](const std::string& name, const std::vector<double>& x) {
    f.write<double>(g + "/" + name, x, {x.size()});
  };
  const auto interval = [](const Interval& i) { return std::vector<double>{i.point, i.lo, i.hi}; };
  f.write<std::int64_t>(g + "/steps", t.steps, {t.steps.size()});
  put("mean", v.mean);
  put("median", v.median);
  put("iqm", v.iqm);
  put("iqm_lo", v.iqm_lo);
  put("iqm_hi", v.iqm_hi);
  put("final", v.finals);
  put("final_iqm", interval(v.final_iqm));
  put("last_k", v.last_k);
  put("last_k_iqm", interval(v.last_k_iqm));
  put("success_rate", {std::isnan(t.threshold) ? kNaN : static_cast<double>(v.solved) / static_cast<double>(v.runs.size())});
  std::vector<std::int64_t> seeds;
  for (const auto& r : v.runs) seeds.push_back(r.seed);
  f.write<std::int64_t>(g + "/seeds", seeds, {seeds.size()});
  if (v.coverage) put("coverage_iqm", v.coverage_iqm);
  if (v.poi) put("poi_vs_baseline", interval(*v.poi));
  if (v.normalised) {
    put("final_normalised", v.normalised->finals);
    put("final_normalised_iqm", interval(v.normalised->iqm));
  }
  for (const auto& r : v.runs) {
    const std::string dir = t.env + "/" + v.name + "/s" + std::to_string(r.seed);
    const std::string rg = "runs/" + dir;
    ensure_group(f, rg);
    f.write<std::int64_t>(rg + "/eval_steps", r.eval_steps, {r.eval_steps.size()});
    f.write<double>(rg + "/eval_return", r.eval, {r.eval.size()});
    if (!r.coverage.empty()) {
      f.write<std::int64_t>(rg + "/log_steps", r.log_steps, {r.log_steps.size()});
      f.write<double>(rg + "/coverage", r.coverage, {r.coverage.size()});
    }
    f.open_group(rg).write_string_attr("dir", dir);
  }
}

// ---- results.md ---------------------------------------------------------------------------------

std::string steps_header(const std::string& first, const std::vector<std::int64_t>& steps) {
  std::ostringstream md;
  md << "| " << first << " | ";
  for (auto t : steps) md << steps_text(t) << " | ";
  md << "\n|---|";
  for (size_t i = 0; i < steps.size(); ++i) md << "---|";
  md << "\n";
  return md.str();
}

void task_table_md(std::ostringstream& md, const StudySpec& s, const TaskReport& t) {
  md << "| variant | runs | solved (final ≥ " << num(t.threshold, 2) << ") | final IQM [95% CI] | final mean ± std | final median | last-"
     << s.last_k << " IQM [95% CI] | P(> " << s.baseline << ") [95% CI] |";
  if (t.goal_task) md << " first goal step, median (reached) |";
  md << "\n|---|---|---|---|---|---|---|---|" << (t.goal_task ? "---|" : "") << "\n";
  for (const auto& v : t.variants) {
    const std::string n = std::to_string(v.runs.size());
    if (v.runs.empty()) {
      md << "| " << v.name << " | 0 | | | | | | |" << (t.goal_task ? " |" : "") << "\n";
      continue;
    }
    const std::vector<double> fin = finite(v.finals);
    md << "| " << v.name << " | " << n << " | "
       << (std::isnan(t.threshold) ? std::string("–") : std::to_string(v.solved) + " of " + n) << " | "
       << interval_text(v.final_iqm) << " | " << num(mean_of(fin)) << " ± " << num(std_of(fin)) << " | "
       << num(median_of(fin)) << " | " << interval_text(v.last_k_iqm) << " | "
       << (v.poi ? interval_text(*v.poi, 2) : std::string("–")) << " |";
    if (t.goal_task)
      md << " " << (v.goal_steps.empty() ? std::string("–") : num(median_of(v.goal_steps), 0)) << " (" << v.reached_goal
         << " of " << n << ") |";
    md << "\n";
  }
}

void reference_md(std::ostringstream& md, const TaskReport& t) {
  const ReferenceRow& ref = *t.reference;
  md << "\nNormalised final score, 100 (x − random) / (reference − random): reference = Tianshou's SAC at "
     << steps_text(ref.steps) << " (" << num(ref.mean) << " ± " << num(ref.std) << ", 10 seeds"
     << (ref.td3_mean ? "; its TD3: " + num(*ref.td3_mean) + " ± " + num(*ref.td3_std) : std::string()) << "), random = "
     << num(ref.random_return) << " (uniform actions, 10 episodes). Tianshou ran gym 0.17's v3 / v2 tasks, not Gymnasium's v4 / v5.\n\n"
     << "| variant | normalised final IQM [95% CI] | normalised final mean | runs ≥ reference mean |\n|---|---|---|---|\n";
  for (const auto& v : t.variants)
    if (v.normalised)
      md << "| " << v.name << " | " << interval_text(v.normalised->iqm) << " | " << num(mean_of(v.normalised->finals)) << " | "
         << v.normalised->above_reference << " of " << v.normalised->finals.size() << " |\n";
}

void curves_md(std::ostringstream& md, const TaskReport& t) {
  md << "\n" << steps_header("IQM of the evaluation at", t.steps);
  for (const auto& v : t.variants) {
    if (v.runs.empty()) continue;
    md << "| " << v.name << " | ";
    for (size_t i = 0; i < t.steps.size(); ++i)
      md << num(v.iqm[i]) << " [" << num(v.iqm_lo[i]) << ", " << num(v.iqm_hi[i]) << "] | ";
    md << "\n";
  }
  const bool any_coverage = std::any_of(t.variants.begin(), t.variants.end(),
                                        [](const VariantReport& v) { return v.coverage; });
  if (!any_coverage) return;
  md << "\nState coverage (IQM over runs of the fraction of visitation cells visited):\n\n"
     << steps_header("variant", t.steps);
  for (const auto& v : t.variants) {
    if (!v.coverage) continue;
    md << "| " << v.name << " | ";
    for (double c : v.coverage_iqm) md << num(c, 3) << " | ";
    md << "\n";
  }
}

}  // namespace

StudyReport compute_study_report(const StudySpec& s) {
  const std::vector<StudyRun> runs = study_runs(s);
  StudyReport r;
  r.runs_total = static_cast<int>(runs.size());
  for (const auto& run : runs) r.runs_done += run_status(run, s.steps).state == RunState::kDone;
  for (const auto& env : s.envs) r.tasks.push_back(aggregate_task(s, runs, env));
  return r;
}

void write_study_h5(const StudySpec& s, const StudyReport& r, const std::string& path) {
  h5::FileOptions fo;
  fo.scratch = true;
  h5::File f = h5::File::create(path, fo);
  h5::RootStamp stamp;
  stamp.format = "curio.study";
  stamp.config = s.text;
  h5::stamp_root(f, stamp);
  f.write_string_attr("study", s.name);
  f.write_int_attr("steps", s.steps);
  f.write_int_attr("bootstrap_resamples", s.bootstrap);
  f.write_int_attr("bootstrap_seed", static_cast<std::int64_t>(s.bootstrap_seed));
  f.write_real_attr("confidence", 0.95);
  f.write_int_attr("last_k", s.last_k);
  f.write_string_attr("baseline", s.baseline);
  f.write_string_list_attr("envs", s.envs);
  std::vector<std::string> variant_names;
  for (const auto& v : s.variants) variant_names.push_back(v.name);
  f.write_string_list_attr("variants", variant_names);
  for (const auto& t : r.tasks) {
    for (const auto& v : t.variants)
      if (!v.runs.empty()) write_variant_h5(f, t, v);
    if (t.reference) {
      ensure_group(f, "aggregate/" + t.env);
      h5::Group eg = f.open_group("aggregate/" + t.env);
      eg.write_real_attr("random_return", t.reference->random_return);
      eg.write_real_attr("reference_return", t.reference->mean);
      eg.write_string_attr("reference", "Tianshou SAC " + steps_text(t.reference->steps));
    }
  }
  f.close();
}

std::string study_markdown(const StudySpec& s, const StudyReport& r) {
  std::ostringstream md;
  md << "# Study `" << s.name << "`\n\n"
     << "Study file `" << s.file << "`; " << r.runs_done << " of " << r.runs_total << " runs finished; budget " << s.steps
     << " env steps; seeds";
  for (auto seed : s.seeds) md << " " << seed;
  md << ". Scores are deterministic evaluations (`eval/return_mean`): *final* = the evaluation at the end, *last-"
     << s.last_k << "* = the mean of the last " << s.last_k << " evaluations. IQM intervals: 95 % stratified bootstrap, "
     << s.bootstrap << " resamples (seed " << s.bootstrap_seed << "); P(X > " << s.baseline
     << "): Mann-Whitney probability of improvement on the final score, with its bootstrap interval.\n";
  for (const auto& t : r.tasks) {
    md << "\n## " << t.env << "\n\n";
    task_table_md(md, s, t);
    if (t.reference) reference_md(md, t);
    curves_md(md, t);
  }
  return md.str();
}

std::string write_study_report(const StudySpec& s) {
  const StudyReport report = compute_study_report(s);
  const std::string h5_path = (fs::path(s.out) / "study.h5").string();
  // a temporary name of this process (two processes may report one study at once: the last
  // publish wins, each file whole), removed when the report fails
  const std::string tmp = h5_path + ".tmp." + std::to_string(::getpid());
  try {
    write_study_h5(s, report, tmp);
    publish_file(tmp, h5_path);  // fsynced, renamed, the directory fsynced
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  const std::string text = study_markdown(s, report);
  publish_text((fs::path(s.out) / "results.md").string(), text);
  return text;
}

}  // namespace curio
