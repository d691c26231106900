#pragma once
// Documented settings as plain data: a key ("section.key"), its type, default, allowed range or
// choices and one doc line (ConfigKey), and Settings, a set of resolved values. The engine and the
// algorithms declare their keys with these; io/config/config.hpp resolves them from TOML files and the
// command line (toml++ stays in io/), and hands the values back as Settings.
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace curio {

enum class ConfigType {
  kInteger,  // TOML integer (int64)
  kReal,     // TOML float; an integer literal is accepted
  kBool,     // TOML boolean
  kString,   // TOML string
  kEnum,     // TOML string, one of `choices`
  kIntList,  // TOML array of integers (e.g. hidden sizes); each element within [lo, hi]
};

// a value of any ConfigType: integer, real, bool, string (also enum), list of integers
using ConfigValue = std::variant<std::int64_t, double, bool, std::string, std::vector<std::int64_t>>;

struct ConfigKey {
  std::string name;  // "section.key" (the section may itself be dotted: "algo.sac.tau")
  ConfigType type = ConfigType::kInteger;
  ConfigValue value;  // the default
  std::string doc;    // one line, written as a comment by to_toml()
  double lo = -std::numeric_limits<double>::infinity();  // inclusive range (numbers, list elements)
  double hi = std::numeric_limits<double>::infinity();
  std::vector<std::string> choices = {};  // kEnum only
  bool operator==(const ConfigKey&) const = default;
};

// schema builders, so a schema reads as a table
ConfigKey config_int(std::string name, std::int64_t value, double lo, double hi, std::string doc);
ConfigKey config_real(std::string name, double value, double lo, double hi, std::string doc);
ConfigKey config_bool(std::string name, bool value, std::string doc);
ConfigKey config_string(std::string name, std::string value, std::string doc);
ConfigKey config_enum(std::string name, std::string value, std::vector<std::string> choices, std::string doc);
ConfigKey config_int_list(std::string name, std::vector<std::int64_t> value, double lo, double hi, std::string doc);

// resolved values over a list of declared keys: a key that was never set reads as its declared
// default, so settings built in code get the same defaults as a configuration file. Setting or
// reading an undeclared key, or a value of the wrong type, throws curio::Error naming the key.
// set() checks ranges and choices like the configuration does.
class Settings {
 public:
  Settings() = default;
  explicit Settings(std::vector<ConfigKey> keys);

  void set(std::string_view key, ConfigValue value);
  std::int64_t get_int(std::string_view key) const;
  double get_real(std::string_view key) const;
  bool get_bool(std::string_view key) const;
  const std::string& get_string(std::string_view key) const;  // string and enum keys
  const std::vector<std::int64_t>& get_int_list(std::string_view key) const;
  bool has(std::string_view key) const;
  const std::vector<ConfigKey>& keys() const { return keys_; }

 private:
  const ConfigValue& value(std::string_view key, ConfigType type) const;
  std::vector<ConfigKey> keys_;  // declared keys; .value holds the current value
};

}  // namespace curio
