#include "io/files/csv.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string_view>

#include "engine/error.hpp"

namespace curio {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

}  // namespace

std::vector<float> read_numeric_csv(const std::string& path, int width, const std::string& what) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
    throw Error(what + " file '" + path + "' is not a regular file");
  std::ifstream in(path);
  if (!in) throw Error("cannot open " + what + " file '" + path + "'");
  std::vector<float> values;
  std::string line;
  int row = 0;
  while (std::getline(in, line)) {
    ++row;
    std::string_view rest = trim(line);
    if (rest.empty()) continue;
    int count = 0;
    std::vector<float> row_values;
    while (true) {
      const auto comma = rest.find(',');
      const std::string_view cell = trim(rest.substr(0, comma));
      float v = 0;
      auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
      if (cell.empty() || ec != std::errc() || ptr != cell.data() + cell.size() || !std::isfinite(v))
        throw Error(what + " file '" + path + "', row " + std::to_string(row) + ", column " +
                    std::to_string(count + 1) + ": '" + std::string(cell) + "' is not a finite number");
      row_values.push_back(v);
      ++count;
      if (comma == std::string_view::npos) break;
      rest = rest.substr(comma + 1);
    }
    if (count != width)
      throw Error(what + " file '" + path + "', row " + std::to_string(row) + " has " + std::to_string(count) +
                  " values, expected " + std::to_string(width));
    values.insert(values.end(), row_values.begin(), row_values.end());
  }
  return values;
}

}  // namespace curio
