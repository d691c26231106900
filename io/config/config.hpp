#pragma once
// A documented configuration: a schema of `section.key` entries (type, default, allowed range or
// choices, one doc line) supplied by the caller, resolved from
//     defaults  <-  TOML file  <-  command-line flags (typed setters)  <-  `--set section.key=value`
// Every rejection throws curio::Error naming the key and where the value came from (file name,
// "command line" or the --set text): unknown key (with the closest known key), unknown section,
// wrong type, out of range, value not among the choices, malformed TOML (line:column), malformed
// --set. to_toml() writes the resolved values back as TOML with each key's doc as a comment.
// toml++ stays inside io/config/config.cpp.
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "engine/settings.hpp"

namespace curio {

// where a key's current value came from
enum class ConfigOrigin { kDefault, kFile, kFlag, kSet };

class Config {
 public:
  // validates the schema itself (names, defaults within range); a bad schema is a programming
  // error and throws curio::Error too
  explicit Config(std::vector<ConfigKey> schema);

  // layer 2: a TOML file, or TOML text with a name for messages. All-or-nothing: on error
  // nothing changes.
  // skip_unknown: keys and sections the schema does not declare are passed over instead of
  // rejected (a file written by another build; wrong types and ranges are still errors)
  void load_file(const std::string& path, bool skip_unknown = false);
  void load_toml(std::string_view text, std::string_view source, bool skip_unknown = false);
  // layer 3: typed values from command-line flags (set_int on a real key is accepted)
  void set_int(std::string_view key, std::int64_t value);
  void set_real(std::string_view key, double value);
  void set_bool(std::string_view key, bool value);
  void set_string(std::string_view key, std::string value);  // string and enum keys
  void set_int_list(std::string_view key, std::vector<std::int64_t> value);
  // layer 4: "section.key=value"; the value is TOML (`0.5`, `true`, `[256, 256]`, `"x"`) and, for
  // string/enum keys, may also be bare text (`env.id=Hopper-v4`); lists may omit brackets
  void apply_set(std::string_view assignment);

  // typed getters; asking for an undeclared key or the wrong type is a programming error
  std::int64_t get_int(std::string_view key) const;
  double get_real(std::string_view key) const;
  bool get_bool(std::string_view key) const;
  const std::string& get_string(std::string_view key) const;  // string and enum keys
  const std::vector<std::int64_t>& get_int_list(std::string_view key) const;
  ConfigOrigin origin(std::string_view key) const;
  const ConfigValue& value(std::string_view key) const;  // any type; throws for an undeclared key
  bool has(std::string_view key) const;

  // the resolved configuration as TOML: grouped by section in schema order, each key preceded
  // by its doc and its type/range as comments; parses back to the same values
  std::string to_toml() const;
  // the schema as a Markdown reference: one table per section, every key with its type, allowed
  // values, default and documentation (`curio train --print-config --markdown`, docs/config.md)
  std::string to_markdown() const;

  const std::vector<ConfigKey>& schema() const { return keys_; }

 private:
  struct Entry {
    ConfigValue value;
    ConfigOrigin origin = ConfigOrigin::kDefault;
  };
  std::size_t index_of(std::string_view key, std::string_view source) const;  // throws unknown key
  const ConfigKey& declared(std::string_view key, ConfigType type) const;
  // check type/range/choices, then store
  void assign(std::vector<Entry>& entries, std::size_t index, ConfigValue value, ConfigOrigin origin,
              std::string_view source) const;

  std::vector<ConfigKey> keys_;
  std::vector<Entry> entries_;  // parallel to keys_
};

// the four layers at once, in their fixed order
struct ConfigSources {
  std::string file;                                          // empty: no file
  std::vector<std::pair<std::string, ConfigValue>> flags;    // typed command-line values
  std::vector<std::string> sets;                             // "section.key=value" strings
};
Config resolve_config(std::vector<ConfigKey> schema, const ConfigSources& sources);

// a value as to_toml() writes it ("0.98", "[128, 128]", "\"step\"")
std::string config_value_toml(const ConfigValue& value);

}  // namespace curio
