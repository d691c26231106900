#pragma once
// curio's error type: thrown at boundaries (configuration, files, env ids) with a message that
// names the offending thing and what was expected. Inner kernels trust their inputs.
#include <stdexcept>
#include <string>

namespace curio {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace curio
