#pragma once
// A task's documented parameters: an ordered table of (name, value, allowed range, doc).
// Declared once per task; the registry applies user overrides through set(), which rejects unknown
// names and out-of-range values with a message listing what is valid.
#include <string>
#include <string_view>
#include <vector>

namespace curio {

enum class ParamKind { kReal, kInteger, kFlag };  // a flag is 0 or 1 ("true"/"false" accepted)

struct ParamDef {
  std::string name;
  double value;  // default, replaced by overrides
  double lo;     // allowed range, inclusive (may be -inf / +inf)
  double hi;
  std::string doc;
  ParamKind kind = ParamKind::kReal;
};

class ParamSet {
 public:
  ParamSet() = default;
  ParamSet(std::string owner, std::vector<ParamDef> defs) : owner_(std::move(owner)), defs_(std::move(defs)) {}

  // value of a declared parameter (throws curio::Error for an undeclared name: a programming error)
  double get(std::string_view name) const;
  bool flag(std::string_view name) const { return get(name) != 0.0; }
  // set a parameter; rejects unknown names, NaN and values outside [lo, hi] (infinite values are
  // accepted where the range includes them, e.g. Gymnasium's +inf health bounds)
  void set(std::string_view name, double value);
  // parse "name=value" and set it
  void set_from_string(std::string_view assignment);
  bool has(std::string_view name) const;
  const std::vector<ParamDef>& defs() const { return defs_; }
  const std::string& owner() const { return owner_; }

 private:
  const ParamDef* find(std::string_view name) const;
  std::string owner_;
  std::vector<ParamDef> defs_;
};

}  // namespace curio
