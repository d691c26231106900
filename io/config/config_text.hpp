#pragma once
// Internal to io/config/: the text helpers of the configuration parser and printer (config.cpp):
// number and TOML spelling, type names, closest-key suggestions.
#include <toml++/toml.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "engine/settings.hpp"

namespace curio::config_text {

std::string_view trim(std::string_view s);
// shortest text that reads back to the same double ("0.1", "1e-05", "inf")
std::string real_text(double v);
// a bound or value for messages: integral values without exponent ("1000000", not "1e+06")
std::string number_text(double v);
// a TOML float literal: always carries a '.', an exponent, or inf/nan, so it reads back as float
std::string toml_real(double v);
// a TOML basic string with escapes
std::string toml_string(std::string_view s);
std::string int_list_text(const std::vector<std::int64_t>& list);
std::string value_toml(const ConfigValue& value);
std::string join(const std::vector<std::string>& parts, std::string_view sep);
std::string_view type_expected(ConfigType type);
std::string_view type_word(ConfigType type);
bool holds_type(const ConfigValue& value, ConfigType type);
// edit distance, for "did you mean"
std::size_t edit_distance(std::string_view a, std::string_view b);
std::string closest(std::string_view name, const std::vector<std::string>& known);
bool valid_bare_key(std::string_view part);
// "section" of "a.b.c" is "a.b"; every prefix of a key's section is a known section
std::string section_of(std::string_view key);
// what a TOML node holds, for "got ..." in messages
std::string describe(const toml::node& node);

}  // namespace curio::config_text
