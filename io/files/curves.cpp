// curves.h5 writer and reader (see curves.hpp for the layout).
#include "io/files/curves.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "engine/error.hpp"
#include "io/files/atomic_file.hpp"

namespace curio {
namespace {

constexpr h5::Size kChunkRows = 1024;  // 8 KiB per chunk of float64 / int64

std::string list_text(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) out += (i > 0 ? ", " : "") + names[i];
  return out.empty() ? "(none)" : out;
}

h5::WriteOptions series_options() {
  h5::WriteOptions options;
  options.chunked = true;
  options.extendible = true;
  options.chunk_rows = kChunkRows;
  return options;
}

// the /visitation group with the grid's attributes (its counts dataset is the caller's)
void write_grid(h5::File& file, const CurveGrid& grid) {
  h5::Group g = file.create_group("visitation");
  g.write_int_attr("bins_x", grid.bins_x);
  g.write_int_attr("bins_y", grid.bins_y);
  g.write_int_attr("x_index", grid.x_index);
  g.write_int_attr("y_index", grid.y_index);
  g.write_real_attr("x_lo", grid.x_lo);
  g.write_real_attr("x_hi", grid.x_hi);
  g.write_real_attr("y_lo", grid.y_lo);
  g.write_real_attr("y_hi", grid.y_hi);
  if (!grid.x_label.empty()) g.write_string_attr("x_label", grid.x_label);
  if (!grid.y_label.empty()) g.write_string_attr("y_label", grid.y_label);
}

// the visitation grid's attributes and a check of its dataset's shape (none without one)
std::optional<CurveGrid> read_grid(const h5::File& file, const std::string& path) {
  if (!file.exists("visitation/counts")) return std::nullopt;
  const h5::Group g = file.open_group("visitation");
  CurveGrid grid;
  grid.bins_x = static_cast<int>(g.read_int_attr("bins_x"));
  grid.bins_y = static_cast<int>(g.read_int_attr("bins_y"));
  grid.x_index = static_cast<int>(g.read_int_attr("x_index"));
  grid.y_index = static_cast<int>(g.read_int_attr("y_index"));
  grid.x_lo = g.read_real_attr("x_lo");
  grid.x_hi = g.read_real_attr("x_hi");
  grid.y_lo = g.read_real_attr("y_lo");
  grid.y_hi = g.read_real_attr("y_hi");
  if (g.has_attr("x_label")) grid.x_label = g.read_string_attr("x_label");
  if (g.has_attr("y_label")) grid.y_label = g.read_string_attr("y_label");
  if (grid.bins_x < 1 || grid.bins_y < 1) throw Error("file " + path + ": /visitation has bins < 1");
  file.open_dataset("visitation/counts").check(h5::Dtype::kInt64, {h5::kAnyDim, grid.cells()});
  return grid;
}

}  // namespace

void check_metric_names(const std::vector<std::string>& metrics) {
  for (std::size_t i = 0; i < metrics.size(); ++i) {
    const std::string& name = metrics[i];
    // path of bare words: no empty, "." or ".." component, no leading or trailing '/'
    bool ok = !name.empty() && name.front() != '/' && name.back() != '/' && name.find("//") == std::string::npos;
    ok = ok && std::all_of(name.begin(), name.end(), [](char c) {
           return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.' ||
                  c == '-' || c == '/';
         });
    for (std::size_t start = 0; ok && start <= name.size();) {
      const std::size_t slash = std::min(name.find('/', start), name.size());
      const std::string part = name.substr(start, slash - start);
      ok = part != "." && part != "..";
      start = slash + 1;
    }
    if (!ok)
      throw Error("curve metric '" + name + "' is not a valid name (words of letters, digits, '_', '.', '-' joined by '/')");
    if (name == "global_step") throw Error("curve metric 'global_step' is reserved for the step column");
    for (std::size_t j = 0; j < metrics.size(); ++j) {
      if (i != j && metrics[j] == name) throw Error("curve metric '" + name + "' is listed twice");
      if (metrics[j].size() > name.size() && metrics[j].starts_with(name) && metrics[j][name.size()] == '/')
        throw Error("curve metric '" + name + "' is also the group of metric '" + metrics[j] + "'");
    }
  }
}

CurveWriter::CurveWriter(std::string path, std::vector<std::string> metrics, h5::File file)
    : path_(std::move(path)), metrics_(std::move(metrics)), file_(std::move(file)) {}

CurveWriter CurveWriter::create(const std::string& path, const std::vector<std::string>& metrics, h5::RootStamp stamp,
                                const h5::FileOptions& options, const std::optional<CurveGrid>& grid) {
  check_metric_names(metrics);
  CurveWriter writer(path, metrics, h5::File::create(path, options));

  // root attributes, then empty extendible series
  stamp.format = std::string(kCurvesFormat);
  stamp.schema_version = kCurvesSchemaVersion;
  h5::stamp_root(writer.file_, stamp);
  writer.file_.write_string_list_attr("metrics", metrics);
  writer.file_.create_dataset("global_step", h5::Dtype::kInt64, {0}, series_options());
  for (const std::string& name : metrics) writer.file_.create_dataset(name, h5::Dtype::kFloat64, {0}, series_options());
  if (grid) {
    if (grid->bins_x < 1 || grid->bins_y < 1) throw Error("file " + path + ": a visitation grid needs bins >= 1");
    write_grid(writer.file_, *grid);
    h5::WriteOptions o = series_options();
    o.chunk_rows = 16;
    writer.file_.create_dataset("visitation/counts", h5::Dtype::kInt64, {0, grid->cells()}, o);
    writer.grid_ = grid;
    writer.grid_counts_ = writer.file_.open_dataset("visitation/counts");
  }
  writer.open_series();
  writer.flush();
  return writer;
}

CurveWriter CurveWriter::open(const std::string& path, const std::vector<std::string>& metrics,
                              const h5::FileOptions& options) {
  check_metric_names(metrics);
  h5::File file = h5::File::open_rw(path, options);
  h5::expect_format(file, kCurvesFormat, kCurvesSchemaVersion);

  // the file's metrics must be the ones this run logs
  const std::vector<std::string> stored = file.read_string_list_attr("metrics");
  if (stored != metrics)
    throw Error("file " + path + ": curves hold metrics [" + list_text(stored) + "], expected [" + list_text(metrics) + "]");
  CurveWriter writer(path, metrics, std::move(file));
  writer.open_series();

  // a visitation grid continues too
  if ((writer.grid_ = read_grid(writer.file_, path))) writer.grid_counts_ = writer.file_.open_dataset("visitation/counts");

  // a kill between two series' extends leaves unequal lengths: cut back to the shortest
  std::size_t rows = writer.steps_.shape()[0];
  for (const h5::Dataset& ds : writer.series_) rows = std::min<std::size_t>(rows, ds.shape()[0]);
  if (writer.grid_) {
    rows = std::min<std::size_t>(rows, writer.grid_counts_.shape()[0]);
    if (writer.grid_counts_.shape()[0] != rows) writer.grid_counts_.resize_rows(rows);
  }
  if (writer.steps_.shape()[0] != rows) writer.steps_.resize_rows(rows);
  for (h5::Dataset& ds : writer.series_)
    if (ds.shape()[0] != rows) ds.resize_rows(rows);
  writer.rows_ = rows;

  // steps must increase strictly; the last one bounds the next append
  const std::vector<std::int64_t> steps = writer.steps_.read_all<std::int64_t>();
  for (std::size_t i = 1; i < steps.size(); ++i)
    if (steps[i] <= steps[i - 1])
      throw Error("file " + path + ": global_step is not increasing at row " + std::to_string(i) + " (" +
                  std::to_string(steps[i - 1]) + " then " + std::to_string(steps[i]) + ")");
  if (!steps.empty()) writer.last_step_ = steps.back();
  writer.flush();
  return writer;
}

void CurveWriter::open_series() {
  steps_ = file_.open_dataset("global_step");
  steps_.check(h5::Dtype::kInt64, {h5::kAnyDim});
  series_.clear();
  for (const std::string& name : metrics_) {
    series_.push_back(file_.open_dataset(name));
    series_.back().check(h5::Dtype::kFloat64, {h5::kAnyDim});
  }
}

void CurveWriter::require_open() const {
  if (!file_.valid()) throw Error("curves file " + path_ + " is closed");
}

void CurveWriter::append(std::int64_t step, const CurveRow& values, std::span<const std::int64_t> grid) {
  require_open();
  if (grid.size() != (grid_ ? grid_->cells() : 0))
    throw Error("file " + path_ + ": a row's visitation grid has " + std::to_string(grid.size()) + " cells, expected " +
                std::to_string(grid_ ? grid_->cells() : 0));
  // check the whole row before writing any of it
  if (last_step_ && step <= *last_step_)
    throw Error("file " + path_ + ": step " + std::to_string(step) + " is not after the last step " +
                std::to_string(*last_step_) + " (rows must have increasing global_step)");
  for (const auto& [name, value] : values)
    if (std::find(metrics_.begin(), metrics_.end(), name) == metrics_.end())
      throw Error("file " + path_ + ": metric '" + name + "' is not a series of this file; known: " + list_text(metrics_));

  // one value per series (NaN where missing), then the step, then flush
  for (std::size_t i = 0; i < metrics_.size(); ++i) {
    const auto it = values.find(metrics_[i]);
    const double value = it == values.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
    series_[i].append_rows<double>(std::span<const double>(&value, 1));
  }
  if (grid_) grid_counts_.append_rows<std::int64_t>(grid);
  steps_.append_rows<std::int64_t>(std::span<const std::int64_t>(&step, 1));
  ++rows_;
  last_step_ = step;
  flush();
}

void CurveWriter::truncate_to(std::int64_t step) {
  require_open();
  const std::vector<std::int64_t> steps = steps_.read_all<std::int64_t>();
  const auto keep = static_cast<std::size_t>(std::upper_bound(steps.begin(), steps.end(), step) - steps.begin());
  if (keep == rows_) return;
  for (h5::Dataset& ds : series_) ds.resize_rows(keep);
  if (grid_) grid_counts_.resize_rows(keep);
  steps_.resize_rows(keep);
  rows_ = keep;
  last_step_ = keep == 0 ? std::nullopt : std::optional<std::int64_t>(steps[keep - 1]);
  flush();
}

void CurveWriter::flush() {
  require_open();
  file_.flush();
}

void CurveWriter::close() {
  if (!file_.valid()) return;
  file_.flush();
  series_.clear();
  grid_counts_ = h5::Dataset();
  steps_.close();
  file_.close();
}

Curves read_curves(const std::string& path, const h5::FileOptions& options) {
  h5::read_in_child_first(path, [&] { (void)read_curves_in_process(path, options); });
  return read_curves_in_process(path, options);
}

Curves read_curves_in_process(const std::string& path, const h5::FileOptions& options) {
  const h5::File file = h5::File::open_read(path, options);
  h5::expect_format(file, kCurvesFormat, kCurvesSchemaVersion);
  Curves curves;
  curves.stamp = h5::read_root_stamp(file);
  curves.metrics = file.read_string_list_attr("metrics");
  check_metric_names(curves.metrics);

  // every series, cut to the shortest (a killed writer may leave one row of difference)
  curves.global_step = file.read<std::int64_t>("global_step", {h5::kAnyDim});
  std::size_t rows = curves.global_step.size();
  for (const std::string& name : curves.metrics) {
    std::vector<double> values = file.read<double>(name, {h5::kAnyDim});
    rows = std::min(rows, values.size());
    curves.series.emplace(name, std::move(values));
  }
  if ((curves.grid = read_grid(file, path))) {
    const h5::Dataset ds = file.open_dataset("visitation/counts");
    rows = std::min<std::size_t>(rows, ds.shape()[0]);
    curves.grid_counts = ds.read_rows<std::int64_t>(0, rows);
  }
  curves.global_step.resize(rows);
  for (auto& [name, values] : curves.series) values.resize(rows);
  return curves;
}

void write_curves(const std::string& path, const Curves& curves) {
  check_metric_names(curves.metrics);
  const std::size_t rows = curves.global_step.size();
  for (const std::string& name : curves.metrics) {
    const auto it = curves.series.find(name);
    if (it == curves.series.end() || it->second.size() != rows)
      throw Error("curves for " + path + ": series '" + name + "' is missing or not " + std::to_string(rows) + " rows long");
  }
  if (curves.grid && curves.grid_counts.size() != rows * curves.grid->cells())
    throw Error("curves for " + path + ": the visitation counts are not rows x cells");
  // a name of this process's own: two processes archiving one run (shards) write the same bytes
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  try {
    h5::FileOptions scratch;
    scratch.scratch = true;  // freed and closed if a full disk fails it (hdf5.hpp)
    h5::File file = h5::File::create(tmp, scratch);
    h5::RootStamp stamp = curves.stamp;
    stamp.format = std::string(kCurvesFormat);
    stamp.schema_version = kCurvesSchemaVersion;
    h5::stamp_root(file, stamp);
    file.write_string_list_attr("metrics", curves.metrics);
    const h5::WriteOptions packed = h5::WriteOptions::compressed(6);
    file.write<std::int64_t>("global_step", curves.global_step, {rows}, packed);
    for (const std::string& name : curves.metrics)
      file.write<double>(name, curves.series.at(name), {rows}, packed);
    if (const auto& grid = curves.grid) {
      write_grid(file, *grid);
      file.write<std::int64_t>("visitation/counts", curves.grid_counts, {rows, grid->cells()}, packed);
    }
    file.close();
  } catch (...) {
    // nothing half-written stays behind (a full disk): the handles closed with `file`
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
  publish_file(tmp, path);
}

}  // namespace curio
