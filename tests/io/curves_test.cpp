// io/curves: append with NaN for missing metrics, readable after every append without closing
// (a byte copy of the live file stands for "the writer was killed now"), a real SIGKILL, reopen
// and append, truncate_to, rejections, and h5py reading the file back.
#include <doctest/doctest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "support/io_support.hpp"
#include "engine/error.hpp"
#include "io/files/checkpoint.hpp"
#include "io/files/curves.hpp"

using namespace curio;
using curio::test::contains;
using curio::test::error_of;

using curio::test::TempDir;

namespace {

const std::vector<std::string> kMetrics = {"eval/return_mean", "eval/return_std", "train/qf1_loss", "train/alpha"};

h5::RootStamp test_stamp() {
  h5::RootStamp stamp;
  stamp.mujoco_version = "2.2.2";
  stamp.config = "[train]\nseed = 1\n";
  return stamp;
}

// a copy of the file's current bytes, opened as an independent file: what a kill would leave
Curves read_snapshot(const std::string& path, const std::string& copy) {
  std::filesystem::copy_file(path, copy, std::filesystem::copy_options::overwrite_existing);
  return read_curves(copy);
}

}  // namespace

TEST_CASE("curves: rows append, missing metrics are NaN, every append is readable before close") {
  const TempDir tmp;
  const std::string path = tmp.file("curves.h5");
  CurveWriter writer = CurveWriter::create(path, kMetrics, test_stamp());
  CHECK(read_snapshot(path, tmp.file("copy.h5")).global_step.empty());

  writer.append(1000, {{"train/qf1_loss", 0.5}, {"train/alpha", 0.2}});
  Curves after_one = read_snapshot(path, tmp.file("copy.h5"));
  CHECK(after_one.global_step == std::vector<std::int64_t>{1000});
  CHECK(after_one.series["train/qf1_loss"] == std::vector<double>{0.5});
  CHECK(std::isnan(after_one.series["eval/return_mean"][0]));

  writer.append(2000, {{"eval/return_mean", -160.5}, {"eval/return_std", 12.0}, {"train/qf1_loss", 0.25}, {"train/alpha", 0.1}});
  writer.append(3000, {});
  CHECK(writer.rows() == 3);
  CHECK(writer.last_step() == 3000);

  // the live file, copied without closing the writer, holds all three rows
  const Curves curves = read_snapshot(path, tmp.file("copy.h5"));
  CHECK(curves.global_step == std::vector<std::int64_t>{1000, 2000, 3000});
  CHECK(curves.metrics == kMetrics);
  const std::vector<double>& ret = curves.series.at("eval/return_mean");
  REQUIRE(ret.size() == 3);
  CHECK(std::isnan(ret[0]));
  CHECK(ret[1] == -160.5);
  CHECK(std::isnan(ret[2]));
  CHECK(curves.series.at("train/alpha")[1] == 0.1);
  CHECK(curves.stamp.format == "curio.curves");
  CHECK(curves.stamp.mujoco_version == "2.2.2");
  CHECK(curves.stamp.config == "[train]\nseed = 1\n");
  writer.close();
  CHECK(read_curves(path).global_step.size() == 3);
}

TEST_CASE("curves: a writer killed with SIGKILL leaves a readable file that resumes") {
  const TempDir tmp;
  const std::string path = tmp.file("curves.h5");
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    // the child appends five rows and dies without closing anything
    try {
      CurveWriter writer = CurveWriter::create(path, kMetrics, test_stamp());
      for (int i = 1; i <= 5; ++i) writer.append(i * 100, {{"train/alpha", i * 0.5}});
      ::raise(SIGKILL);
    } catch (...) {
      ::_exit(3);
    }
    ::_exit(4);
  }
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  REQUIRE(WIFSIGNALED(status));
  CHECK(WTERMSIG(status) == SIGKILL);

  const Curves curves = read_curves(path);
  CHECK(curves.global_step == std::vector<std::int64_t>{100, 200, 300, 400, 500});
  CHECK(curves.series.at("train/alpha") == std::vector<double>{0.5, 1.0, 1.5, 2.0, 2.5});

  // resume after the kill: drop the rows after the checkpoint step, continue
  CurveWriter writer = CurveWriter::open(path, kMetrics);
  writer.truncate_to(300);
  writer.append(400, {{"train/alpha", 9.0}});
  writer.close();
  const Curves resumed = read_curves(path);
  CHECK(resumed.global_step == std::vector<std::int64_t>{100, 200, 300, 400});
  CHECK(resumed.series.at("train/alpha") == std::vector<double>{0.5, 1.0, 1.5, 9.0});
}

TEST_CASE("curves: reopen appends after the last row; truncate_to drops later rows") {
  const TempDir tmp;
  const std::string path = tmp.file("curves.h5");
  {
    CurveWriter writer = CurveWriter::create(path, kMetrics, test_stamp());
    for (int i = 1; i <= 4; ++i) writer.append(i * 10, {{"train/qf1_loss", double(i)}});
  }
  {
    CurveWriter writer = CurveWriter::open(path, kMetrics);
    CHECK(writer.rows() == 4);
    CHECK(writer.last_step() == 40);
    CHECK(contains(error_of([&] { writer.append(40, {}); }), "step 40 is not after the last step 40"));
    writer.append(50, {{"train/qf1_loss", 5.0}});
    writer.truncate_to(25);
    CHECK(writer.rows() == 2);
    CHECK(writer.last_step() == 20);
    writer.truncate_to(1000);  // nothing after: unchanged
    CHECK(writer.rows() == 2);
    writer.append(30, {{"train/qf1_loss", 30.0}});
  }
  const Curves curves = read_curves(path);
  CHECK(curves.global_step == std::vector<std::int64_t>{10, 20, 30});
  CHECK(curves.series.at("train/qf1_loss") == std::vector<double>{1.0, 2.0, 30.0});
  {
    CurveWriter writer = CurveWriter::open(path, kMetrics);
    writer.truncate_to(0);
    CHECK(writer.rows() == 0);
    CHECK_FALSE(writer.last_step().has_value());
    writer.append(5, {});
  }
  CHECK(read_curves(path).global_step == std::vector<std::int64_t>{5});
}

TEST_CASE("curves: rejections name the file and the metric") {
  const TempDir tmp;
  const std::string path = tmp.file("curves.h5");
  {
    CurveWriter writer = CurveWriter::create(path, kMetrics, test_stamp());
    CHECK(contains(error_of([&] { writer.append(1, {{"eval/retrun_mean", 1.0}}); }),
                   "file " + path + ": metric 'eval/retrun_mean' is not a series of this file"));
    CHECK(writer.rows() == 0);  // nothing written by the failed append
    writer.append(1, {});
    writer.close();
    CHECK(contains(error_of([&] { writer.append(2, {}); }), "is closed"));
  }
  CHECK(contains(error_of([&] { (void)CurveWriter::open(path, {"eval/return_mean"}); }),
                 "file " + path + ": curves hold metrics [eval/return_mean, eval/return_std, train/qf1_loss, train/alpha], "
                                  "expected [eval/return_mean]"));
  CHECK(contains(error_of([&] { (void)CurveWriter::create(tmp.file("x.h5"), {"eval", "eval/x"}, {}); }),
                 "curve metric 'eval' is also the group of metric 'eval/x'"));
  CHECK(contains(error_of([&] { (void)CurveWriter::create(tmp.file("x.h5"), {"global_step"}, {}); }), "reserved"));
  CHECK(contains(error_of([&] { (void)CurveWriter::create(tmp.file("x.h5"), {"a//b"}, {}); }), "not a valid name"));
  CHECK(contains(error_of([&] { (void)CurveWriter::create(tmp.file("x.h5"), {"a/../b"}, {}); }), "not a valid name"));
  CHECK(contains(error_of([&] { (void)CurveWriter::create(tmp.file("x.h5"), {"a", "a"}, {}); }), "listed twice"));
  // another curio file is not a curves file
  const std::string other = tmp.file("other.h5");
  {
    h5::File file = h5::File::create(other);
    h5::RootStamp stamp;
    stamp.format = "curio.checkpoint";
    h5::stamp_root(file, stamp);
  }
  CHECK(contains(error_of([&] { (void)read_curves(other); }), "format is 'curio.checkpoint', expected 'curio.curves'"));
  CHECK(contains(error_of([&] { (void)CurveWriter::open(tmp.file("missing.h5"), kMetrics); }), "does not exist"));
}

TEST_CASE("curves: write_curves writes a finished file compactly; it reads back equal, and a failed write leaves nothing") {
  const TempDir tmp;
  const std::string live = tmp.file("live.h5"), packed = tmp.file("packed.h5");
  CurveGrid grid;
  grid.bins_x = 50;
  grid.bins_y = 40;
  grid.x_hi = 1.0;
  grid.y_lo = -0.5;
  {
    CurveWriter writer = CurveWriter::create(live, kMetrics, test_stamp(), {}, grid);
    std::vector<std::int64_t> counts(grid.cells(), 0);
    for (int k = 1; k <= 60; ++k) {
      counts[static_cast<size_t>(k * 7) % counts.size()] += k;
      CurveRow row{{"eval/return_mean", 0.5 * k}, {"train/alpha", 1.0 / k}};
      if (k % 2) row.erase("eval/return_mean");  // NaN rows too
      writer.append(1000 * k, row, counts);
    }
    writer.close();
  }
  const Curves a = read_curves(live);
  write_curves(packed, a);
  const Curves b = read_curves(packed);
  CHECK(b.global_step == a.global_step);
  CHECK(b.metrics == a.metrics);
  CHECK(b.stamp.config == a.stamp.config);
  CHECK(b.stamp.created_utc == a.stamp.created_utc);
  for (const auto& [name, v] : a.series) {
    CAPTURE(name);
    const std::vector<double>& w = b.series.at(name);
    REQUIRE(w.size() == v.size());
    for (size_t i = 0; i < v.size(); ++i) CHECK((w[i] == v[i] || (std::isnan(w[i]) && std::isnan(v[i]))));
  }
  REQUIRE(b.grid.has_value());
  CHECK(b.grid->bins_y == 40);
  CHECK(b.grid->y_lo == -0.5);
  CHECK(b.grid_counts == a.grid_counts);
  // no chunk of mostly empty rows: a tenth of the appended file or less
  CHECK(std::filesystem::file_size(packed) * 10 < std::filesystem::file_size(live));
  for (const auto& e : std::filesystem::directory_iterator(tmp.dir))
    CHECK_MESSAGE(e.path().string().find(".tmp") == std::string::npos, e.path().string());
  // inconsistent input is named and writes nothing
  Curves bad = a;
  bad.series.at("train/alpha").pop_back();
  const std::string refused = tmp.file("refused.h5");
  CHECK(contains(error_of([&] { write_curves(refused, bad); }), "series 'train/alpha' is missing or not 60 rows long"));
  CHECK(!std::filesystem::exists(refused));
  // a write that fails part-way (past a file size limit, as on a full disk) is named and leaves
  // neither the file nor its temporary (past a file size limit HDF5 1.10 keeps the handle of the
  // file whose metadata it could not write: checkpoint_test.cpp's tmpfs test counts handles)
  const std::string cut = tmp.file("cut.h5");
  std::string err;
  {
    const curio::test::FileSizeLimit guard(4000);
    err = error_of([&] { write_curves(cut, a); });
  }
  CHECK(storage_problem(err) == "file size limit exceeded");
  CHECK(!std::filesystem::exists(cut));
  for (const auto& e : std::filesystem::directory_iterator(tmp.dir))
    CHECK_MESSAGE(e.path().string().find("cut.h5") == std::string::npos, e.path().string());
}

TEST_CASE("curves: h5py reads the series back (when /usr/bin/python3 has h5py)") {
  if (std::system("/usr/bin/python3 -c 'import h5py' >/dev/null 2>&1") != 0) {
    MESSAGE("skipped: /usr/bin/python3 with h5py is not available (apt-get install python3-h5py)");
    return;
  }
  const TempDir tmp;
  const std::string path = tmp.file("curves.h5");
  CurveWriter writer = CurveWriter::create(path, kMetrics, test_stamp());
  writer.append(1000, {{"eval/return_mean", -1234.5}, {"train/alpha", 0.2}});
  writer.append(2000, {{"eval/return_mean", -160.25}});

  // read the live file (the writer is still open, so file locking is off for the reader)
  const std::string script = tmp.file("check.py");
  std::ofstream(script) << R"(import math, sys
import h5py
with h5py.File(sys.argv[1], "r") as f:
    assert f.attrs["format"] == "curio.curves", f.attrs["format"]
    assert f.attrs["mujoco_version"] == "2.2.2"
    names = [str(n) for n in f.attrs["metrics"]]
    assert names == ["eval/return_mean", "eval/return_std", "train/qf1_loss", "train/alpha"], names
    assert f["global_step"].dtype == "int64"
    assert f["global_step"][:].tolist() == [1000, 2000]
    assert f["eval/return_mean"][:].tolist() == [-1234.5, -160.25]
    alpha = f["train/alpha"][:].tolist()
    assert alpha[0] == 0.2 and math.isnan(alpha[1]), alpha
    series = {k: f[k][:] for k in f.attrs["metrics"]}
    assert len(series) == 4
print("h5py ok")
)";
  const std::string command = "HDF5_USE_FILE_LOCKING=FALSE /usr/bin/python3 " + script + " " + path;
  CHECK(std::system(command.c_str()) == 0);
  writer.close();
  CHECK(std::system(("/usr/bin/python3 " + script + " " + path).c_str()) == 0);
}
