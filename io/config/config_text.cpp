// The configuration's text helpers (config_text.hpp).
#include "io/config/config_text.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace curio::config_text {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '\n')) s.remove_suffix(1);
  return s;
}

// shortest text that reads back to the same double ("0.1", "1e-05", "inf")
std::string real_text(double v) {
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, ec == std::errc() ? end : buf);
}

// a bound or value for messages: integral values without exponent ("1000000", not "1e+06")
std::string number_text(double v) {
  if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 1e15) return std::to_string(static_cast<std::int64_t>(v));
  return real_text(v);
}

// a TOML float literal: always carries a '.', an exponent, or inf/nan, so it reads back as float
std::string toml_real(double v) {
  if (std::isnan(v)) return "nan";
  std::string text = real_text(v);
  if (text.find_first_of(".eEn") == std::string::npos) text += ".0";
  return text;
}

// a TOML basic string with escapes
std::string toml_string(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\b': out += "\\b"; break;
      case '\t': out += "\\t"; break;
      case '\n': out += "\\n"; break;
      case '\f': out += "\\f"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04X", static_cast<unsigned>(static_cast<unsigned char>(c)));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string int_list_text(const std::vector<std::int64_t>& list) {
  std::string out = "[";
  for (std::size_t i = 0; i < list.size(); ++i) out += (i > 0 ? ", " : "") + std::to_string(list[i]);
  return out + "]";
}

std::string value_toml(const ConfigValue& value) {
  struct Visitor {
    std::string operator()(std::int64_t v) const { return std::to_string(v); }
    std::string operator()(double v) const { return toml_real(v); }
    std::string operator()(bool v) const { return v ? "true" : "false"; }
    std::string operator()(const std::string& v) const { return toml_string(v); }
    std::string operator()(const std::vector<std::int64_t>& v) const { return int_list_text(v); }
  };
  return std::visit(Visitor{}, value);
}

std::string join(const std::vector<std::string>& parts, std::string_view sep) {
  std::string out;
  for (std::size_t i = 0; i < parts.size(); ++i) out += (i > 0 ? std::string(sep) : "") + parts[i];
  return out;
}

std::string_view type_expected(ConfigType type) {
  switch (type) {
    case ConfigType::kInteger: return "an integer";
    case ConfigType::kReal: return "a real number";
    case ConfigType::kBool: return "a boolean (true or false)";
    case ConfigType::kString: return "a string";
    case ConfigType::kEnum: return "a string";
    case ConfigType::kIntList: return "a list of integers";
  }
  return "a value";
}

std::string_view type_word(ConfigType type) {
  switch (type) {
    case ConfigType::kInteger: return "integer";
    case ConfigType::kReal: return "real";
    case ConfigType::kBool: return "boolean";
    case ConfigType::kString: return "string";
    case ConfigType::kEnum: return "one of";
    case ConfigType::kIntList: return "list of integers";
  }
  return "value";
}

bool holds_type(const ConfigValue& value, ConfigType type) {
  switch (type) {
    case ConfigType::kInteger: return std::holds_alternative<std::int64_t>(value);
    case ConfigType::kReal: return std::holds_alternative<double>(value);
    case ConfigType::kBool: return std::holds_alternative<bool>(value);
    case ConfigType::kString:
    case ConfigType::kEnum: return std::holds_alternative<std::string>(value);
    case ConfigType::kIntList: return std::holds_alternative<std::vector<std::int64_t>>(value);
  }
  return false;
}

// edit distance, for "did you mean"
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string closest(std::string_view name, const std::vector<std::string>& known) {
  // a key moved to another section (algo.alpha -> sac.alpha) is found by its last part
  const std::string_view leaf = name.substr(name.rfind('.') + 1);
  std::string same_leaf;
  for (const std::string& k : known)
    if (std::string_view(k).substr(k.rfind('.') + 1) == leaf) same_leaf += (same_leaf.empty() ? "" : " or ") + k;
  if (!same_leaf.empty()) return same_leaf;
  std::string best;
  std::size_t best_distance = ~std::size_t{0};
  for (const std::string& k : known) {
    const std::size_t d = edit_distance(name, k);
    if (d < best_distance) {
      best_distance = d;
      best = k;
    }
  }
  return best;
}

// "section" of "a.b.c" is "a.b"; every prefix of a key's section is a known section
std::string section_of(std::string_view key) { return std::string(key.substr(0, key.rfind('.'))); }

bool valid_bare_key(std::string_view part) {
  if (part.empty()) return false;
  return std::all_of(part.begin(), part.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
}

// what a TOML node holds, for "got ..." in messages
std::string describe(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::string: return "string " + toml_string(node.as_string()->get());
    case toml::node_type::integer: return "integer " + std::to_string(node.as_integer()->get());
    case toml::node_type::floating_point: return "float " + real_text(node.as_floating_point()->get());
    case toml::node_type::boolean: return std::string("boolean ") + (node.as_boolean()->get() ? "true" : "false");
    case toml::node_type::array: return "an array";
    case toml::node_type::table: return "a table";
    case toml::node_type::date:
    case toml::node_type::time:
    case toml::node_type::date_time: return "a date/time";
    default: return "nothing";
  }
}

}  // namespace curio::config_text
