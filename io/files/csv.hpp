#pragma once
// Reading numeric CSV (the rollout command's action files).
#include <string>
#include <vector>

namespace curio {

// read rows of comma-separated numbers (no header); every row must have `width` values.
// Blank lines are skipped. Errors name the file, the row (1-based) and the expected width.
std::vector<float> read_numeric_csv(const std::string& path, int width, const std::string& what);

}  // namespace curio
