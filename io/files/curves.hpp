#pragma once
// Learning curves in curves.h5: one extendible, chunked 1-D float64 dataset per metric plus an
// int64 `global_step`, one row per append, flushed (H5Fflush) after every append so a killed run
// leaves a file readable up to its last append (the default file format plus H5Fflush survives
// SIGKILL on libhdf5 1.10.8: tests/io/curves_test.cpp kills a writer).
//
// Layout (format "curio.curves", schema_version 1):
//   /global_step                 (rows,) int64
//   /<metric>                    (rows,) float64, NaN where a row had no value
//   root attribute `metrics`     the metric names in column order (1-D UTF-8 strings)
//   /visitation/counts           (rows, bins_x * bins_y) int64, optional: the cumulative
//                                state-visitation histogram at each row, cell (ix, iy) at column
//                                ix * bins_y + iy; group attributes bins_x, bins_y, x_index,
//                                y_index (-1: a plane computed from the observation), x_lo,
//                                x_hi, y_lo, y_hi, and x_label, y_label where the task names
//                                its plane's axes. In h5py:
//                                f["visitation/counts"][:].reshape(-1, bins_x, bins_y)
// A metric name's '/' is an HDF5 group separator, so "eval/return_mean" is the dataset
// /eval/return_mean in group /eval: h5py users read f["eval/return_mean"][:], and all series as
//   {k: f[k][:] for k in f.attrs["metrics"]}
// Names are checked to be paths of bare words ([A-Za-z0-9_.-]), none a prefix group of another,
// and none equal to "global_step".
//
// While a writer holds the file, HDF5 1.10's file lock makes other processes' opens fail
// (errno 11) unless they set HDF5_USE_FILE_LOCKING=FALSE; progress.csv is the live view.
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "io/files/hdf5.hpp"

namespace curio {

inline constexpr std::string_view kCurvesFormat = "curio.curves";
inline constexpr std::int64_t kCurvesSchemaVersion = 1;

// one row: metric name -> value (metrics not named get NaN)
using CurveRow = std::map<std::string, double, std::less<>>;

// the optional visitation histogram of a curves file: its shape and the plane it covers
struct CurveGrid {
  int bins_x = 0, bins_y = 0;
  int x_index = 0, y_index = 0;  // observation indices; -1: the task's plane computed from the observation
  double x_lo = 0, x_hi = 0, y_lo = 0, y_hi = 0;
  std::string x_label{}, y_label{};  // the axes' names (attributes x_label / y_label; empty: none)
  std::size_t cells() const { return static_cast<std::size_t>(bins_x) * static_cast<std::size_t>(bins_y); }
};

class CurveWriter {
 public:
  // a new file (an existing one is truncated) with the given metrics and root stamp
  // (stamp.format and schema_version are set by the writer)
  static CurveWriter create(const std::string& path, const std::vector<std::string>& metrics, h5::RootStamp stamp,
                            const h5::FileOptions& options = {}, const std::optional<CurveGrid>& grid = std::nullopt);
  // reopen an existing curves.h5 to continue it (resume): checks the format, that the file's
  // metrics equal `metrics`, and that every series has as many rows as global_step; a file left
  // by a kill with series of unequal length is cut back to the shortest
  static CurveWriter open(const std::string& path, const std::vector<std::string>& metrics,
                          const h5::FileOptions& options = {});

  // append one row; `step` must be greater than the last step (no duplicate rows). Unknown
  // metric names throw. With a grid, `grid` holds its cells (else it must be empty). Flushes.
  void append(std::int64_t step, const CurveRow& values, std::span<const std::int64_t> grid = {});
  // drop every row with global_step > step (resume from a checkpoint at `step`); flushes
  void truncate_to(std::int64_t step);
  void flush();
  void close();  // flush and close; later calls throw

  std::size_t rows() const { return rows_; }
  std::optional<std::int64_t> last_step() const { return last_step_; }
  const std::vector<std::string>& metrics() const { return metrics_; }
  const std::string& path() const { return path_; }

 private:
  CurveWriter(std::string path, std::vector<std::string> metrics, h5::File file);
  void open_series();
  void require_open() const;

  std::string path_;
  std::vector<std::string> metrics_;
  h5::File file_;
  h5::Dataset steps_;
  std::vector<h5::Dataset> series_;  // parallel to metrics_
  std::optional<CurveGrid> grid_;
  h5::Dataset grid_counts_;
  std::size_t rows_ = 0;
  std::optional<std::int64_t> last_step_;
};

// everything in a curves.h5, for tests and `curio info`
struct Curves {
  h5::RootStamp stamp;
  std::vector<std::int64_t> global_step;
  std::vector<std::string> metrics;
  std::map<std::string, std::vector<double>> series;  // each as long as global_step
  std::optional<CurveGrid> grid;
  std::vector<std::int64_t> grid_counts;  // (rows x cells) when grid
};
Curves read_curves(const std::string& path, const h5::FileOptions& options = {});
// the same without the child-process probe (h5::read_in_child_first): for files this build just wrote
Curves read_curves_in_process(const std::string& path, const h5::FileOptions& options = {});

// a finished curves file written in one go (`curio study --archive`): the same layout and root
// stamp, each dataset fixed-size and compressed (shuffle + gzip), so a run's curves take tens of
// kilobytes instead of a megabyte of mostly empty chunks; read_curves and h5py read it as any
// other. Written to `path`.tmp.<pid> and published over `path` (io/files/atomic_file.hpp); a failed write
// leaves neither.
void write_curves(const std::string& path, const Curves& curves);

// checks a metric list (names, uniqueness, no name inside another's group); throws naming the
// offending metric
void check_metric_names(const std::vector<std::string>& metrics);

}  // namespace curio
