// progress.csv writer and the terminal progress line (see progress.hpp).
#include "io/files/progress.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/error.hpp"

namespace curio {
namespace {

// a cell: integral values without a fraction, others shortest round-trip, nan/inf spelled out
std::string cell_text(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (v == std::floor(v) && std::fabs(v) < 9007199254740992.0) return std::to_string(static_cast<std::int64_t>(v));
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, ec == std::errc() ? end : buf);
}

std::string system_error_text() { return std::strerror(errno); }

void check_columns(const std::string& path, const std::vector<std::string>& columns, const std::string& step_column) {
  if (columns.empty()) throw Error("progress file " + path + ": no columns");
  for (std::size_t i = 0; i < columns.size(); ++i) {
    const std::string& c = columns[i];
    if (c.empty() || c.find_first_of(",\"\r\n") != std::string::npos)
      throw Error("progress file " + path + ": column name '" + c + "' is empty or holds a comma, quote or newline");
    for (std::size_t j = 0; j < i; ++j)
      if (columns[j] == c) throw Error("progress file " + path + ": column '" + c + "' is listed twice");
  }
  if (std::find(columns.begin(), columns.end(), step_column) == columns.end())
    throw Error("progress file " + path + ": step column '" + step_column + "' is not among the columns");
}

// the whole file as lines; `complete` tells whether it ended with a newline
std::vector<std::string> read_lines(const std::string& path, bool& complete) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("progress file " + path + " cannot be read");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  complete = text.empty() || text.back() == '\n';
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
    start = end + 1;
  }
  return lines;
}

}  // namespace

std::string csv_header(const std::vector<std::string>& columns) {
  std::string header;
  for (std::size_t i = 0; i < columns.size(); ++i) header += (i > 0 ? "," : "") + columns[i];
  return header;
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    cells.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return cells;
}

// ---- ProgressCsv -----------------------------------------------------------------------------

ProgressCsv::ProgressCsv(std::string path, std::vector<std::string> columns, std::string step_column)
    : path_(std::move(path)), columns_(std::move(columns)), step_column_(std::move(step_column)) {
  check_columns(path_, columns_, step_column_);
  step_index_ = static_cast<std::size_t>(std::find(columns_.begin(), columns_.end(), step_column_) - columns_.begin());
}

ProgressCsv ProgressCsv::create(const std::string& path, std::vector<std::string> columns, std::string step_column) {
  ProgressCsv csv(path, std::move(columns), std::move(step_column));
  csv.file_.reset(std::fopen(path.c_str(), "wb"));
  if (!csv.file_) throw Error("progress file " + path + " cannot be created: " + system_error_text());
  const std::string header = csv_header(csv.columns_) + "\n";
  if (std::fputs(header.c_str(), csv.file_.get()) < 0 || std::fflush(csv.file_.get()) != 0)
    throw Error("progress file " + path + ": writing the header failed: " + system_error_text());
  return csv;
}

ProgressCsv ProgressCsv::open_append(const std::string& path, std::vector<std::string> columns, std::string step_column) {
  ProgressCsv csv(path, std::move(columns), std::move(step_column));
  bool complete = true;
  std::vector<std::string> lines = read_lines(path, complete);
  const std::string expected = csv_header(csv.columns_);
  if (lines.empty()) {
    // an empty file: start it over with the header
    csv.rewrite({});
  } else {
    if (lines.front() != expected)
      throw Error("progress file " + path + ": header differs from this run's columns: file has '" + lines.front() +
                  "', expected '" + expected + "'");
    // a partial last line (killed mid-write) is dropped
    if (!complete) {
      lines.pop_back();
      lines.erase(lines.begin());
      csv.rewrite(lines);
    }
  }
  csv.open_for_append();
  return csv;
}

void ProgressCsv::open_for_append() {
  file_.reset(std::fopen(path_.c_str(), "ab"));
  if (!file_) throw Error("progress file " + path_ + " cannot be opened for appending: " + system_error_text());
}

void ProgressCsv::append(const ProgressRow& values) {
  if (!file_) throw Error("progress file " + path_ + " is closed");
  for (const auto& [name, value] : values)
    if (std::find(columns_.begin(), columns_.end(), name) == columns_.end())
      throw Error("progress file " + path_ + ": column '" + name + "' is not in the header '" + csv_header(columns_) + "'");
  // one line, empty cells for missing values, then flush
  std::string line;
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    if (i > 0) line += ',';
    const auto it = values.find(columns_[i]);
    if (it != values.end()) line += cell_text(it->second);
  }
  line += '\n';
  if (std::fputs(line.c_str(), file_.get()) < 0 || std::fflush(file_.get()) != 0)
    throw Error("progress file " + path_ + ": writing a row failed: " + system_error_text());
}

void ProgressCsv::truncate_to(double step) {
  if (!file_) throw Error("progress file " + path_ + " is closed");
  file_.reset();
  // keep the rows whose step cell is empty, unreadable or <= step
  bool complete = true;
  std::vector<std::string> lines = read_lines(path_, complete);
  if (!complete && !lines.empty()) lines.pop_back();
  std::vector<std::string> kept;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string> cells = split_csv_line(lines[i]);
    bool keep = true;
    if (step_index_ < cells.size() && !cells[step_index_].empty()) {
      const std::string& cell = cells[step_index_];
      double v = 0;
      const auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
      if (ec == std::errc() && ptr == cell.data() + cell.size()) keep = v <= step;
    }
    if (keep) kept.push_back(lines[i]);
  }
  rewrite(kept);
  open_for_append();
}

void ProgressCsv::rewrite(const std::vector<std::string>& rows) {
  // temporary in the same directory, fsync, rename over the file, fsync the directory
  const std::string temp = path_ + ".tmp";
  {
    std::unique_ptr<std::FILE, FileCloser> out(std::fopen(temp.c_str(), "wb"));
    if (!out) throw Error("progress file " + path_ + ": cannot create " + temp + ": " + system_error_text());
    std::string text = csv_header(columns_) + "\n";
    for (const std::string& row : rows) text += row + "\n";
    if (std::fwrite(text.data(), 1, text.size(), out.get()) != text.size() || std::fflush(out.get()) != 0 ||
        ::fsync(fileno(out.get())) != 0)
      throw Error("progress file " + path_ + ": writing " + temp + " failed: " + system_error_text());
  }
  if (std::rename(temp.c_str(), path_.c_str()) != 0)
    throw Error("progress file " + path_ + ": renaming " + temp + " failed: " + system_error_text());
  std::filesystem::path dir = std::filesystem::path(path_).parent_path();
  if (dir.empty()) dir = ".";
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

void ProgressCsv::close() {
  if (file_ && std::fflush(file_.get()) != 0)
    throw Error("progress file " + path_ + ": flush failed: " + system_error_text());
  file_.reset();
}

// ---- ProgressLine ----------------------------------------------------------------------------

ProgressLine::ProgressLine(std::int64_t total_steps, double tty_interval_s, double plain_interval_s, std::FILE* out,
                           std::optional<bool> tty)
    : total_steps_(total_steps),
      tty_interval_s_(tty_interval_s),
      plain_interval_s_(plain_interval_s),
      out_(out),
      tty_(tty.has_value() ? *tty : ::isatty(fileno(out)) != 0) {}

std::string ProgressLine::duration_text(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--";
  const auto s = static_cast<std::int64_t>(std::llround(seconds));
  char buf[32];
  if (s < 60) {
    std::snprintf(buf, sizeof buf, "%llds", static_cast<long long>(s));
  } else if (s < 3600) {
    std::snprintf(buf, sizeof buf, "%lldm%02llds", static_cast<long long>(s / 60), static_cast<long long>(s % 60));
  } else {
    std::snprintf(buf, sizeof buf, "%lldh%02lldm", static_cast<long long>(s / 3600),
                  static_cast<long long>((s % 3600) / 60));
  }
  return buf;
}

std::string ProgressLine::format(std::int64_t steps_done, std::int64_t total_steps, double steps_per_s,
                                 std::optional<double> last_eval_return) {
  char buf[160];
  // steps and percentage
  const double percent = total_steps > 0 ? 100.0 * static_cast<double>(steps_done) / static_cast<double>(total_steps) : 0.0;
  std::string line;
  std::snprintf(buf, sizeof buf, "step %lld/%lld (%.1f%%)", static_cast<long long>(steps_done),
                static_cast<long long>(total_steps), percent);
  line += buf;
  // speed
  if (std::isfinite(steps_per_s) && steps_per_s > 0) {
    std::snprintf(buf, sizeof buf, steps_per_s >= 100 ? " | %.0f steps/s" : " | %.1f steps/s", steps_per_s);
    line += buf;
  } else {
    line += " | -- steps/s";
  }
  // time left
  const std::int64_t left = std::max<std::int64_t>(0, total_steps - steps_done);
  const double eta = left == 0 ? 0.0 : (steps_per_s > 0 ? static_cast<double>(left) / steps_per_s : -1.0);
  line += " | ETA " + duration_text(eta);
  // last evaluation
  if (last_eval_return.has_value()) {
    std::snprintf(buf, sizeof buf, " | eval %.1f", *last_eval_return);
    line += buf;
  } else {
    line += " | eval --";
  }
  return line;
}

bool ProgressLine::update(std::int64_t steps_done, double steps_per_s, std::optional<double> last_eval_return,
                          double now_s) {
  // print at the first call, when the interval has passed, and once on completion
  const bool complete = steps_done >= total_steps_;
  const double interval = tty_ ? tty_interval_s_ : plain_interval_s_;
  const bool due = !last_print_s_ || now_s - *last_print_s_ >= interval || (complete && !completed_);
  if (!due) return false;
  last_print_s_ = now_s;
  completed_ = completed_ || complete;

  std::string line = format(steps_done, total_steps_, steps_per_s, last_eval_return);
  if (tty_) {
    // redraw in place; pad over a longer previous line
    const std::size_t width = line.size();
    if (width < last_width_) line.append(last_width_ - width, ' ');
    last_width_ = width;
    std::fprintf(out_, "\r%s", line.c_str());
  } else {
    std::fprintf(out_, "%s\n", line.c_str());
  }
  std::fflush(out_);
  drawn_ = true;
  return true;
}

bool ProgressLine::update(std::int64_t steps_done, double steps_per_s, std::optional<double> last_eval_return) {
  const double now_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  return update(steps_done, steps_per_s, last_eval_return, now_s);
}

void ProgressLine::finish() {
  if (tty_ && drawn_) {
    std::fputc('\n', out_);
    std::fflush(out_);
  }
  drawn_ = false;
  last_width_ = 0;
}

}  // namespace curio
