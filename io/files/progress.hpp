#pragma once
// progress.csv (SB3-style column names, e.g. time/env_steps, eval/return_mean) and the one-line
// terminal progress display.
//
// ProgressCsv writes the header once and one row per log interval; a missing value is an empty
// cell; every row is fflush'ed (no fsync: a killed process loses nothing already written, only a
// power cut could). Reopening for append checks the header; truncate_to(step) rewrites the file
// atomically (temporary file in the same directory, fsync, rename). A resumed run rewrites
// progress.csv and curves.h5 whole from its checkpoint's rows (io/cli/train_command.cpp).
//
// ProgressLine formats steps done / total, steps/s, ETA and the last evaluation return and
// prints it to stderr: refreshed in place with "\r" on a terminal, or as plain lines at a longer
// interval otherwise (CI logs).
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace curio {

// one row: column name -> value (columns not named are left empty)
using ProgressRow = std::map<std::string, double, std::less<>>;

class ProgressCsv {
 public:
  // a new file (truncating an existing one) with the header written and flushed. `step_column`
  // (one of `columns`) is what truncate_to() compares.
  static ProgressCsv create(const std::string& path, std::vector<std::string> columns,
                            std::string step_column = "time/env_steps");
  // reopen an existing file for appending: its header must equal `columns` (else curio::Error
  // naming both); a partial last line left by a kill is dropped
  static ProgressCsv open_append(const std::string& path, std::vector<std::string> columns,
                                 std::string step_column = "time/env_steps");

  // write one row and flush; unknown column names throw. Integral values print without a
  // fraction ("20000"), others in the shortest exact form; NaN prints as "nan".
  void append(const ProgressRow& values);
  // keep only rows whose step column is <= step (rows with an empty step cell are kept)
  void truncate_to(double step);
  void close();

  const std::vector<std::string>& columns() const { return columns_; }
  const std::string& path() const { return path_; }

 private:
  struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  ProgressCsv(std::string path, std::vector<std::string> columns, std::string step_column);
  void open_for_append();
  // rewrite the file through a temporary + rename, keeping `rows` (whole lines without '\n')
  void rewrite(const std::vector<std::string>& rows);

  std::string path_;
  std::vector<std::string> columns_;
  std::string step_column_;
  std::size_t step_index_ = 0;
  std::unique_ptr<std::FILE, FileCloser> file_;
};

// the header line of a column list ("a,b,c"), and the cells of one CSV line
std::string csv_header(const std::vector<std::string>& columns);
std::vector<std::string> split_csv_line(const std::string& line);

// the terminal progress line
class ProgressLine {
 public:
  // `tty`: nullopt asks isatty(fileno(out)). On a terminal the line is redrawn at most every
  // `tty_interval_s`; otherwise a plain line is printed at most every `plain_interval_s`.
  explicit ProgressLine(std::int64_t total_steps, double tty_interval_s = 0.5, double plain_interval_s = 30.0,
                        std::FILE* out = stderr, std::optional<bool> tty = std::nullopt);

  // print if the interval has passed (or the run is complete); returns whether it printed.
  // `now_s` is a monotonic time in seconds (the overload without it uses steady_clock).
  bool update(std::int64_t steps_done, double steps_per_s, std::optional<double> last_eval_return, double now_s);
  bool update(std::int64_t steps_done, double steps_per_s, std::optional<double> last_eval_return);
  // end the in-place line on a terminal (prints "\n" if something was drawn)
  void finish();

  bool tty() const { return tty_; }
  // the text of one line, e.g.
  //   "step 12000/100000 (12.0%) | 1530 steps/s | ETA 57s | eval -160.2"
  static std::string format(std::int64_t steps_done, std::int64_t total_steps, double steps_per_s,
                            std::optional<double> last_eval_return);
  // "45s", "3m12s", "2h05m", "--" for unknown
  static std::string duration_text(double seconds);

 private:
  std::int64_t total_steps_;
  double tty_interval_s_;
  double plain_interval_s_;
  std::FILE* out_;  // not owned (stderr by default)
  bool tty_;
  std::optional<double> last_print_s_;
  bool drawn_ = false;
  bool completed_ = false;
  std::size_t last_width_ = 0;
};

}  // namespace curio
