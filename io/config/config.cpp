// Configuration schema and resolver (see config.hpp): TOML parsing with toml++, type/range/choice
// checks with messages naming the key and the source, closest-key suggestions, TOML output.
#include "io/config/config.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "engine/error.hpp"
#include "io/config/config_text.hpp"
#include "io/files/atomic_file.hpp"

namespace curio {

using namespace config_text;
// ---- Config ----------------------------------------------------------------------------------

std::string config_value_toml(const ConfigValue& value) { return value_toml(value); }

Config::Config(std::vector<ConfigKey> schema) : keys_(std::move(schema)) {
  // names: dotted bare keys, unique, never a section of another key
  std::vector<std::string> names;
  for (const ConfigKey& key : keys_) {
    if (key.name.find('.') == std::string::npos)
      throw Error("config schema: key '" + key.name + "' has no section (expected section.key)");
    std::string_view rest = key.name;
    while (true) {
      const std::size_t dot = rest.find('.');
      if (!valid_bare_key(rest.substr(0, dot)))
        throw Error("config schema: key '" + key.name + "' is not made of bare TOML keys (letters, digits, _ and -)");
      if (dot == std::string_view::npos) break;
      rest.remove_prefix(dot + 1);
    }
    if (std::find(names.begin(), names.end(), key.name) != names.end())
      throw Error("config schema: key '" + key.name + "' is declared twice");
    names.push_back(key.name);
  }
  for (const ConfigKey& key : keys_)
    for (const std::string& other : names)
      if (other.size() > key.name.size() && other.starts_with(key.name) && other[key.name.size()] == '.')
        throw Error("config schema: key '" + key.name + "' is also the section of '" + other + "'");

  // defaults: right type, within range / choices
  entries_.reserve(keys_.size());
  for (const ConfigKey& key : keys_) {
    if (!holds_type(key.value, key.type))
      throw Error("config schema: default of '" + key.name + "' is not " + std::string(type_expected(key.type)));
    if (key.type == ConfigType::kEnum && key.choices.empty())
      throw Error("config schema: enum key '" + key.name + "' has no choices");
    entries_.push_back(Entry{});
  }
  for (std::size_t i = 0; i < keys_.size(); ++i) assign(entries_, i, keys_[i].value, ConfigOrigin::kDefault, "the schema");
}

std::size_t Config::index_of(std::string_view key, std::string_view where) const {
  for (std::size_t i = 0; i < keys_.size(); ++i)
    if (keys_[i].name == key) return i;
  std::vector<std::string> names;
  for (const ConfigKey& k : keys_) names.push_back(k.name);
  throw Error("unknown key " + std::string(key) + " " + std::string(where) + "; did you mean " + closest(key, names) + "?");
}

bool Config::has(std::string_view key) const {
  return std::any_of(keys_.begin(), keys_.end(), [&](const ConfigKey& k) { return k.name == key; });
}

void Config::assign(std::vector<Entry>& entries, std::size_t index, ConfigValue value, ConfigOrigin origin,
                    std::string_view where) const {
  const ConfigKey& key = keys_[index];
  const std::string prefix = "key " + key.name + " " + std::string(where) + ": ";

  // an integer for a real key is widened
  if (key.type == ConfigType::kReal && std::holds_alternative<std::int64_t>(value))
    value = static_cast<double>(std::get<std::int64_t>(value));
  if (!holds_type(value, key.type)) throw Error(prefix + "expected " + std::string(type_expected(key.type)));

  // ranges and choices
  const std::string range = "[" + number_text(key.lo) + ", " + number_text(key.hi) + "]";
  switch (key.type) {
    case ConfigType::kInteger: {
      const auto v = std::get<std::int64_t>(value);
      if (static_cast<double>(v) < key.lo || static_cast<double>(v) > key.hi)
        throw Error(prefix + key.name + " = " + std::to_string(v) + " is out of range " + range);
      break;
    }
    case ConfigType::kReal: {
      const double v = std::get<double>(value);
      if (std::isnan(v)) throw Error(prefix + key.name + " = nan is not a number; expected a value in " + range);
      if (v < key.lo || v > key.hi) throw Error(prefix + key.name + " = " + real_text(v) + " is out of range " + range);
      break;
    }
    case ConfigType::kEnum: {
      const auto& v = std::get<std::string>(value);
      if (std::find(key.choices.begin(), key.choices.end(), v) == key.choices.end())
        throw Error(prefix + key.name + " = " + toml_string(v) + " is not one of: " + join(key.choices, ", "));
      break;
    }
    case ConfigType::kIntList: {
      const auto& list = std::get<std::vector<std::int64_t>>(value);
      for (std::size_t i = 0; i < list.size(); ++i)
        if (static_cast<double>(list[i]) < key.lo || static_cast<double>(list[i]) > key.hi)
          throw Error(prefix + key.name + " = " + int_list_text(list) + ": element " + std::to_string(i) + " (" +
                      std::to_string(list[i]) + ") is out of range " + range);
      break;
    }
    case ConfigType::kBool:
    case ConfigType::kString: break;
  }
  entries[index] = Entry{std::move(value), origin};
}

namespace {

// the value of a TOML node for a key of the given type, or an error naming the key
ConfigValue from_node(const ConfigKey& key, const toml::node& node, std::string_view where) {
  const std::string prefix = "key " + key.name + " " + std::string(where) + ": ";
  const auto wrong = [&]() {
    return Error(prefix + "expected " + std::string(type_expected(key.type)) + ", got " + describe(node));
  };
  switch (key.type) {
    case ConfigType::kInteger:
      if (const auto* v = node.as_integer()) return v->get();
      throw wrong();
    case ConfigType::kReal:
      if (const auto* v = node.as_floating_point()) return v->get();
      if (const auto* v = node.as_integer()) return static_cast<double>(v->get());
      throw wrong();
    case ConfigType::kBool:
      if (const auto* v = node.as_boolean()) return v->get();
      throw wrong();
    case ConfigType::kString:
    case ConfigType::kEnum:
      if (const auto* v = node.as_string()) return v->get();
      throw wrong();
    case ConfigType::kIntList: {
      const auto* array = node.as_array();
      if (array == nullptr) throw wrong();
      std::vector<std::int64_t> list;
      for (std::size_t i = 0; i < array->size(); ++i) {
        const auto* v = (*array)[i].as_integer();
        if (v == nullptr)
          throw Error(prefix + "expected a list of integers, got " + describe((*array)[i]) + " at index " + std::to_string(i));
        list.push_back(v->get());
      }
      return list;
    }
  }
  throw wrong();
}

toml::table parse_toml(std::string_view text, std::string_view source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& begin = e.source().begin;
    throw Error("malformed TOML in " + std::string(source) + " at line " + std::to_string(begin.line) + ", column " +
                std::to_string(begin.column) + ": " + std::string(e.description()));
  }
}

}  // namespace

void Config::load_file(const std::string& path, bool skip_unknown) {
  load_toml(read_regular_file(path, "config file"), path, skip_unknown);
}

void Config::load_toml(std::string_view text, std::string_view source, bool skip_unknown) {
  const toml::table root = parse_toml(text, source);
  const std::string where = "in " + std::string(source);

  // known sections: every prefix of every key's section
  std::vector<std::string> sections;
  for (const ConfigKey& key : keys_) {
    std::string section = section_of(key.name);
    while (true) {
      if (std::find(sections.begin(), sections.end(), section) == sections.end()) sections.push_back(section);
      const std::size_t dot = section.rfind('.');
      if (dot == std::string::npos) break;
      section.resize(dot);
    }
  }
  const auto is_section = [&](const std::string& p) {
    return std::find(sections.begin(), sections.end(), p) != sections.end();
  };

  // walk the tree; tables must be known sections, leaves known keys. Work on a copy so a
  // failing file changes nothing.
  std::vector<Entry> entries = entries_;
  const auto walk = [&](const auto& self, const toml::table& table, const std::string& path) -> void {
    for (const auto& [name, node] : table) {
      const std::string full = path.empty() ? std::string(name.str()) : path + "." + std::string(name.str());
      if (has(full)) {
        const std::size_t index = index_of(full, where);
        assign(entries, index, from_node(keys_[index], node, where), ConfigOrigin::kFile, where);
      } else if (is_section(full)) {
        if (const auto* sub = node.as_table()) {
          self(self, *sub, full);
        } else {
          throw Error("key " + full + " " + where + ": [" + full + "] is a section, expected a table, got " + describe(node));
        }
      } else if (skip_unknown) {
        continue;
      } else if (node.is_table()) {
        // an unknown table: name the section, suggest the closest one
        throw Error("unknown section [" + full + "] " + where + "; did you mean [" + closest(full, sections) +
                    "]? known sections: " + join(sections, ", "));
      } else {
        index_of(full, where);  // throws "unknown key ... did you mean ..."
      }
    }
  };
  walk(walk, root, "");
  entries_ = std::move(entries);
}

void Config::set_int(std::string_view key, std::int64_t value) {
  const std::size_t index = index_of(key, "from the command line");
  assign(entries_, index, value, ConfigOrigin::kFlag, "from the command line");
}

void Config::set_real(std::string_view key, double value) {
  const std::size_t index = index_of(key, "from the command line");
  assign(entries_, index, value, ConfigOrigin::kFlag, "from the command line");
}

void Config::set_bool(std::string_view key, bool value) {
  const std::size_t index = index_of(key, "from the command line");
  assign(entries_, index, value, ConfigOrigin::kFlag, "from the command line");
}

void Config::set_string(std::string_view key, std::string value) {
  const std::size_t index = index_of(key, "from the command line");
  assign(entries_, index, std::move(value), ConfigOrigin::kFlag, "from the command line");
}

void Config::set_int_list(std::string_view key, std::vector<std::int64_t> value) {
  const std::size_t index = index_of(key, "from the command line");
  assign(entries_, index, std::move(value), ConfigOrigin::kFlag, "from the command line");
}

void Config::apply_set(std::string_view assignment) {
  // split "section.key=value"
  const std::string quoted = "'" + std::string(assignment) + "'";
  const std::size_t eq = assignment.find('=');
  const std::string_view key = eq == std::string_view::npos ? std::string_view{} : trim(assignment.substr(0, eq));
  const std::string_view text = eq == std::string_view::npos ? std::string_view{} : trim(assignment.substr(eq + 1));
  if (eq == std::string_view::npos || key.empty() || text.empty() || key.find('.') == std::string_view::npos ||
      assignment.find('\n') != std::string_view::npos)
    throw Error("malformed --set " + quoted + ": expected section.key=value (e.g. --set train.batch_size=256)");
  const std::string where = "in --set " + quoted;
  const std::size_t index = index_of(key, where);
  const ConfigKey& schema_key = keys_[index];

  // bare text for string and enum keys
  const bool textual = schema_key.type == ConfigType::kString || schema_key.type == ConfigType::kEnum;
  if (textual && text.front() != '"' && text.front() != '\'') {
    assign(entries_, index, std::string(text), ConfigOrigin::kSet, where);
    return;
  }

  // otherwise the value is a TOML literal; lists may omit their brackets
  std::string literal(text);
  if (schema_key.type == ConfigType::kIntList && literal.front() != '[') literal = "[" + literal + "]";
  toml::table parsed;
  try {
    const std::string document = "value = " + literal;
    parsed = toml::parse(std::string_view(document), std::string_view("--set"));
  } catch (const toml::parse_error&) {
    // a real like ".5" that TOML refuses but from_chars reads
    if (schema_key.type == ConfigType::kReal) {
      double v = 0;
      const auto [ptr, ec] = std::from_chars(literal.data(), literal.data() + literal.size(), v);
      if (ec == std::errc() && ptr == literal.data() + literal.size()) {
        assign(entries_, index, v, ConfigOrigin::kSet, where);
        return;
      }
    }
    throw Error("key " + schema_key.name + " " + where + ": expected " + std::string(type_expected(schema_key.type)) +
                ", got " + toml_string(text));
  }
  if (parsed.size() != 1 || parsed.get("value") == nullptr)
    throw Error("malformed --set " + quoted + ": expected one value after '='");
  assign(entries_, index, from_node(schema_key, *parsed.get("value"), where), ConfigOrigin::kSet, where);
}

const ConfigKey& Config::declared(std::string_view key, ConfigType type) const {
  for (const ConfigKey& k : keys_) {
    if (k.name != key) continue;
    const bool ok = k.type == type || (type == ConfigType::kString && k.type == ConfigType::kEnum);
    if (!ok) throw Error("config key '" + k.name + "' is a " + std::string(type_word(k.type)) + " key, read as " +
                         std::string(type_word(type)));
    return k;
  }
  throw Error("config key '" + std::string(key) + "' is not declared in the schema");
}

std::int64_t Config::get_int(std::string_view key) const {
  const ConfigKey& k = declared(key, ConfigType::kInteger);
  return std::get<std::int64_t>(entries_[static_cast<std::size_t>(&k - keys_.data())].value);
}

double Config::get_real(std::string_view key) const {
  const ConfigKey& k = declared(key, ConfigType::kReal);
  return std::get<double>(entries_[static_cast<std::size_t>(&k - keys_.data())].value);
}

bool Config::get_bool(std::string_view key) const {
  const ConfigKey& k = declared(key, ConfigType::kBool);
  return std::get<bool>(entries_[static_cast<std::size_t>(&k - keys_.data())].value);
}

const std::string& Config::get_string(std::string_view key) const {
  const ConfigKey& k = declared(key, ConfigType::kString);
  return std::get<std::string>(entries_[static_cast<std::size_t>(&k - keys_.data())].value);
}

const std::vector<std::int64_t>& Config::get_int_list(std::string_view key) const {
  const ConfigKey& k = declared(key, ConfigType::kIntList);
  return std::get<std::vector<std::int64_t>>(entries_[static_cast<std::size_t>(&k - keys_.data())].value);
}

const ConfigValue& Config::value(std::string_view key) const {
  for (std::size_t i = 0; i < keys_.size(); ++i)
    if (keys_[i].name == key) return entries_[i].value;
  throw Error("config key '" + std::string(key) + "' is not declared in the schema");
}

ConfigOrigin Config::origin(std::string_view key) const {
  for (std::size_t i = 0; i < keys_.size(); ++i)
    if (keys_[i].name == key) return entries_[i].origin;
  throw Error("config key '" + std::string(key) + "' is not declared in the schema");
}

namespace {

// sections in order of first appearance
std::vector<std::string> sections_of(const std::vector<ConfigKey>& keys) {
  std::vector<std::string> sections;
  for (const ConfigKey& key : keys) {
    const std::string section = section_of(key.name);
    if (std::find(sections.begin(), sections.end(), section) == sections.end()) sections.push_back(section);
  }
  return sections;
}

// "real in [0, 1]", "enum step, episode", "integer list, each in [1, 65536]", "bool"
std::string type_and_range(const ConfigKey& key) {
  std::string info(type_word(key.type));
  if (key.type == ConfigType::kEnum) {
    info += " " + join(key.choices, ", ");
  } else if (key.type == ConfigType::kInteger || key.type == ConfigType::kReal || key.type == ConfigType::kIntList) {
    if (std::isfinite(key.lo) || std::isfinite(key.hi))
      info += (key.type == ConfigType::kIntList ? ", each in [" : " in [") + number_text(key.lo) + ", " +
              number_text(key.hi) + "]";
  }
  return info;
}

std::string markdown_cell(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

std::string Config::to_toml() const {
  std::string out = "# curio configuration: every key with its resolved value.\n";
  for (const std::string& section : sections_of(keys_)) {
    out += "\n[" + section + "]\n";
    for (std::size_t i = 0; i < keys_.size(); ++i) {
      const ConfigKey& key = keys_[i];
      if (section_of(key.name) != section) continue;
      // doc, then type / range / default
      if (!key.doc.empty()) out += "# " + key.doc + "\n";
      out += "# " + type_and_range(key) + "; default " + value_toml(key.value) + "\n";
      out += key.name.substr(section.size() + 1) + " = " + value_toml(entries_[i].value) + "\n";
    }
  }
  return out;
}

std::string Config::to_markdown() const {
  std::string out;
  for (const std::string& section : sections_of(keys_)) {
    out += "\n## [" + section + "]\n\n| key | type and allowed values | default | meaning |\n| --- | --- | --- | --- |\n";
    for (const ConfigKey& key : keys_) {
      if (section_of(key.name) != section) continue;
      out += "| `" + key.name + "` | " + markdown_cell(type_and_range(key)) + " | `" + markdown_cell(value_toml(key.value)) +
             "` | " + markdown_cell(key.doc) + " |\n";
    }
  }
  return out;
}

Config resolve_config(std::vector<ConfigKey> schema, const ConfigSources& sources) {
  Config config(std::move(schema));
  if (!sources.file.empty()) config.load_file(sources.file);
  for (const auto& [key, value] : sources.flags) {
    struct Setter {
      Config& config;
      const std::string& key;
      void operator()(std::int64_t v) const { config.set_int(key, v); }
      void operator()(double v) const { config.set_real(key, v); }
      void operator()(bool v) const { config.set_bool(key, v); }
      void operator()(const std::string& v) const { config.set_string(key, v); }
      void operator()(const std::vector<std::int64_t>& v) const { config.set_int_list(key, v); }
    };
    std::visit(Setter{config, key}, value);
  }
  for (const std::string& set : sources.sets) config.apply_set(set);
  return config;
}

}  // namespace curio
