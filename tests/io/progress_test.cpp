// io/progress: progress.csv header and rows, reopen, header mismatch, truncate_to, a partial
// last line; the terminal progress line's text and printing intervals.
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "support/io_support.hpp"
#include "engine/error.hpp"
#include "io/files/progress.hpp"

using namespace curio;
using curio::test::contains;
using curio::test::error_of;

using curio::test::TempDir;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

const std::vector<std::string> kColumns = {"time/env_steps", "time/wall_s", "time/sps", "rollout/ep_return_mean",
                                           "eval/return_mean", "eval/return_std", "train/qf1_loss",
                                           "train/actor_loss", "train/alpha"};
const std::string kHeader =
    "time/env_steps,time/wall_s,time/sps,rollout/ep_return_mean,eval/return_mean,eval/return_std,train/qf1_loss,"
    "train/actor_loss,train/alpha\n";

// the text a FILE* received
std::string written(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string text;
  for (int c = std::fgetc(f); c != EOF; c = std::fgetc(f)) text += static_cast<char>(c);
  return text;
}

}  // namespace

TEST_CASE("progress.csv: header once, one flushed row per append, empty cells for missing values") {
  const TempDir tmp;
  const std::string path = tmp.file("progress.csv");
  ProgressCsv csv = ProgressCsv::create(path, kColumns);
  CHECK(slurp(path) == kHeader);  // flushed at once
  csv.append({{"time/env_steps", 20000}, {"time/wall_s", 12.5}, {"time/sps", 1600}, {"train/alpha", 0.1}});
  // readable without closing
  CHECK(slurp(path) == kHeader + "20000,12.5,1600,,,,,,0.1\n");
  csv.append({{"time/env_steps", 1e6},
              {"eval/return_mean", -160.25},
              {"eval/return_std", std::numeric_limits<double>::quiet_NaN()},
              {"train/qf1_loss", 1e-7}});
  CHECK(slurp(path) == kHeader + "20000,12.5,1600,,,,,,0.1\n1000000,,,,-160.25,nan,1e-07,,\n");
  CHECK(contains(error_of([&] { csv.append({{"train/qf2_loss", 1.0}}); }),
                 "progress file " + path + ": column 'train/qf2_loss' is not in the header"));
  csv.close();
  CHECK(contains(error_of([&] { csv.append({}); }), "is closed"));
}

TEST_CASE("progress.csv: reopen appends with the same header and rejects a different one") {
  const TempDir tmp;
  const std::string path = tmp.file("progress.csv");
  {
    ProgressCsv csv = ProgressCsv::create(path, {"time/env_steps", "eval/return_mean"});
    csv.append({{"time/env_steps", 100}, {"eval/return_mean", 1.5}});
  }
  {
    ProgressCsv csv = ProgressCsv::open_append(path, {"time/env_steps", "eval/return_mean"});
    csv.append({{"time/env_steps", 200}});
  }
  CHECK(slurp(path) == "time/env_steps,eval/return_mean\n100,1.5\n200,\n");
  const std::string message =
      error_of([&] { (void)ProgressCsv::open_append(path, {"time/env_steps", "eval/return_std"}); });
  CHECK(contains(message, "progress file " + path + ": header differs from this run's columns"));
  CHECK(contains(message, "file has 'time/env_steps,eval/return_mean', expected 'time/env_steps,eval/return_std'"));
  CHECK(contains(error_of([&] { (void)ProgressCsv::open_append(tmp.file("missing.csv"), {"time/env_steps"}); }), "cannot be read"));
  CHECK(contains(error_of([&] { (void)ProgressCsv::create(tmp.file("x.csv"), {"a,b", "time/env_steps"}); }), "comma"));
  CHECK(contains(error_of([&] { (void)ProgressCsv::create(tmp.file("x.csv"), {"eval/return_mean"}); }),
                 "step column 'time/env_steps' is not among the columns"));
}

TEST_CASE("progress.csv: truncate_to rewrites atomically; a partial last line is dropped on reopen") {
  const TempDir tmp;
  const std::string path = tmp.file("progress.csv");
  const std::vector<std::string> columns = {"time/env_steps", "train/alpha"};
  {
    ProgressCsv csv = ProgressCsv::create(path, columns);
    for (int i = 1; i <= 4; ++i) csv.append({{"time/env_steps", i * 1000}, {"train/alpha", i * 0.5}});
    csv.append({{"train/alpha", 7}});  // no step: kept
    csv.truncate_to(2000);
    csv.append({{"time/env_steps", 3000}, {"train/alpha", 9}});
  }
  CHECK(slurp(path) == "time/env_steps,train/alpha\n1000,0.5\n2000,1\n,7\n3000,9\n");
  CHECK_FALSE(std::filesystem::exists(path + ".tmp"));

  // a kill in the middle of a row leaves a line without '\n'
  std::ofstream(path, std::ios::app) << "4000,1";
  {
    ProgressCsv csv = ProgressCsv::open_append(path, columns);
    csv.append({{"time/env_steps", 4000}, {"train/alpha", 10}});
  }
  CHECK(slurp(path) == "time/env_steps,train/alpha\n1000,0.5\n2000,1\n,7\n3000,9\n4000,10\n");
}

TEST_CASE("progress line: text with steps, speed, ETA and last evaluation") {
  CHECK(ProgressLine::format(12000, 100000, 1530.4, -160.24) ==
        "step 12000/100000 (12.0%) | 1530 steps/s | ETA 58s | eval -160.2");
  CHECK(ProgressLine::format(0, 1000, 0.0, std::nullopt) == "step 0/1000 (0.0%) | -- steps/s | ETA -- | eval --");
  CHECK(ProgressLine::format(1000, 1000, 12.34, 5.0) == "step 1000/1000 (100.0%) | 12.3 steps/s | ETA 0s | eval 5.0");
  CHECK(ProgressLine::duration_text(45) == "45s");
  CHECK(ProgressLine::duration_text(192) == "3m12s");
  CHECK(ProgressLine::duration_text(7500) == "2h05m");
  CHECK(ProgressLine::duration_text(std::nan("")) == "--");
}

TEST_CASE("progress line: plain lines at the plain interval when not a terminal") {
  std::FILE* out = std::tmpfile();
  REQUIRE(out != nullptr);
  ProgressLine line(1000, 0.5, 30.0, out, false);
  CHECK_FALSE(line.tty());
  CHECK(line.update(100, 50, std::nullopt, 0.0));   // first call prints
  CHECK_FALSE(line.update(200, 50, std::nullopt, 10.0));
  CHECK(line.update(300, 50, -5.0, 31.0));
  CHECK(line.update(1000, 50, -5.0, 32.0));        // completion prints at once
  CHECK_FALSE(line.update(1000, 50, -5.0, 33.0));  // but only once
  line.finish();
  const std::string text = written(out);
  CHECK(text ==
        "step 100/1000 (10.0%) | 50.0 steps/s | ETA 18s | eval --\n"
        "step 300/1000 (30.0%) | 50.0 steps/s | ETA 14s | eval -5.0\n"
        "step 1000/1000 (100.0%) | 50.0 steps/s | ETA 0s | eval -5.0\n");
  std::fclose(out);
}

TEST_CASE("progress line: redrawn in place with \\r on a terminal") {
  std::FILE* out = std::tmpfile();
  REQUIRE(out != nullptr);
  ProgressLine line(100000, 0.5, 30.0, out, true);
  CHECK(line.update(10000, 2000, std::nullopt, 0.0));
  CHECK_FALSE(line.update(11000, 2000, std::nullopt, 0.2));
  CHECK(line.update(12000, 2000, -1.0, 0.6));
  line.finish();
  const std::string text = written(out);
  CHECK(text.front() == '\r');
  CHECK(std::count(text.begin(), text.end(), '\r') == 2);
  CHECK(std::count(text.begin(), text.end(), '\n') == 1);  // from finish()
  CHECK(text.back() == '\n');
  CHECK(contains(text, "\rstep 12000/100000 (12.0%) | 2000 steps/s | ETA 44s | eval -1.0"));
}
