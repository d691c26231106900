#include "engine/params.hpp"

#include <charconv>
#include <cmath>
#include <sstream>

#include "engine/error.hpp"

namespace curio {

const ParamDef* ParamSet::find(std::string_view name) const {
  for (const auto& d : defs_)
    if (d.name == name) return &d;
  return nullptr;
}

bool ParamSet::has(std::string_view name) const { return find(name) != nullptr; }

double ParamSet::get(std::string_view name) const {
  const ParamDef* d = find(name);
  if (!d) throw Error(owner_ + ": parameter '" + std::string(name) + "' is not declared");
  return d->value;
}

void ParamSet::set(std::string_view name, double value) {
  ParamDef* d = nullptr;
  for (auto& p : defs_)
    if (p.name == name) d = &p;
  if (!d) {
    std::ostringstream msg;
    msg << owner_ << ": unknown parameter '" << name << "'; known:";
    for (const auto& p : defs_) msg << ' ' << p.name;
    throw Error(msg.str());
  }
  if (std::isnan(value) || value < d->lo || value > d->hi) {
    std::ostringstream msg;
    msg << owner_ << ": parameter '" << name << "' = " << value << " is out of range [" << d->lo << ", "
        << d->hi << "]";
    throw Error(msg.str());
  }
  if (d->kind != ParamKind::kReal && value != std::floor(value)) {
    std::ostringstream msg;
    msg << owner_ << ": parameter '" << name << "' = " << value << " must be "
        << (d->kind == ParamKind::kFlag ? "0 or 1 (or true/false)" : "a whole number");
    throw Error(msg.str());
  }
  d->value = value;
}

void ParamSet::set_from_string(std::string_view assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0)
    throw Error(owner_ + ": parameter assignment '" + std::string(assignment) + "' is not of the form name=value");
  const std::string_view name = assignment.substr(0, eq);
  std::string text(assignment.substr(eq + 1));
  double value = 0;
  if (text == "true") {
    value = 1;
  } else if (text == "false") {
    value = 0;
  } else {
    const char* first = text.data();
    const char* last = text.data() + text.size();
    auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec != std::errc() || ptr != last || text.empty())
      throw Error(owner_ + ": parameter '" + std::string(name) + "' has value '" + text + "', which is not a number");
  }
  set(name, value);
}

}  // namespace curio
