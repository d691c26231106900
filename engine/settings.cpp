#include "engine/settings.hpp"

#include <cmath>

#include "engine/error.hpp"

namespace curio {
namespace {

ConfigKey make_key(std::string name, ConfigType type, ConfigValue value, std::string doc, double lo, double hi) {
  ConfigKey key;
  key.name = std::move(name);
  key.type = type;
  key.value = std::move(value);
  key.doc = std::move(doc);
  key.lo = lo;
  key.hi = hi;
  return key;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

const char* type_name(ConfigType t) {
  switch (t) {
    case ConfigType::kInteger: return "an integer";
    case ConfigType::kReal: return "a real";
    case ConfigType::kBool: return "a boolean";
    case ConfigType::kString: return "a string";
    case ConfigType::kEnum: return "a choice";
    case ConfigType::kIntList: return "a list of integers";
  }
  return "?";
}

}  // namespace

ConfigKey config_int(std::string name, std::int64_t value, double lo, double hi, std::string doc) {
  return make_key(std::move(name), ConfigType::kInteger, ConfigValue(std::in_place_type<std::int64_t>, value),
                  std::move(doc), lo, hi);
}
ConfigKey config_real(std::string name, double value, double lo, double hi, std::string doc) {
  return make_key(std::move(name), ConfigType::kReal, ConfigValue(std::in_place_type<double>, value), std::move(doc), lo, hi);
}
ConfigKey config_bool(std::string name, bool value, std::string doc) {
  return make_key(std::move(name), ConfigType::kBool, ConfigValue(std::in_place_type<bool>, value), std::move(doc), -kInf,
                  kInf);
}
ConfigKey config_string(std::string name, std::string value, std::string doc) {
  return make_key(std::move(name), ConfigType::kString, ConfigValue(std::in_place_type<std::string>, std::move(value)),
                  std::move(doc), -kInf, kInf);
}
ConfigKey config_enum(std::string name, std::string value, std::vector<std::string> choices, std::string doc) {
  ConfigKey key = make_key(std::move(name), ConfigType::kEnum, ConfigValue(std::in_place_type<std::string>, std::move(value)),
                           std::move(doc), -kInf, kInf);
  key.choices = std::move(choices);
  return key;
}
ConfigKey config_int_list(std::string name, std::vector<std::int64_t> value, double lo, double hi, std::string doc) {
  return make_key(std::move(name), ConfigType::kIntList,
                  ConfigValue(std::in_place_type<std::vector<std::int64_t>>, std::move(value)), std::move(doc), lo, hi);
}

Settings::Settings(std::vector<ConfigKey> keys) : keys_(std::move(keys)) {}

bool Settings::has(std::string_view key) const {
  for (const ConfigKey& k : keys_)
    if (k.name == key) return true;
  return false;
}

void Settings::set(std::string_view key, ConfigValue v) {
  for (ConfigKey& k : keys_) {
    if (k.name != key) continue;
    const std::string what = "setting " + k.name + ": ";
    if (k.type == ConfigType::kReal && std::holds_alternative<std::int64_t>(v)) v = static_cast<double>(std::get<std::int64_t>(v));
    if (v.index() != k.value.index()) throw Error(what + "expected " + type_name(k.type));
    auto in_range = [&](double x) { return x >= k.lo && x <= k.hi; };
    if (const auto* i = std::get_if<std::int64_t>(&v); i && !in_range(static_cast<double>(*i)))
      throw Error(what + std::to_string(*i) + " is out of range");
    if (const auto* r = std::get_if<double>(&v); r && !(std::isnan(*r) ? false : in_range(*r)))
      throw Error(what + std::to_string(*r) + " is out of range");
    if (const auto* l = std::get_if<std::vector<std::int64_t>>(&v))
      for (auto x : *l)
        if (!in_range(static_cast<double>(x))) throw Error(what + "element " + std::to_string(x) + " is out of range");
    if (k.type == ConfigType::kEnum) {
      const std::string& s = std::get<std::string>(v);
      bool ok = false;
      for (const auto& c : k.choices) ok = ok || c == s;
      if (!ok) throw Error(what + "'" + s + "' is not one of the choices");
    }
    k.value = std::move(v);
    return;
  }
  throw Error("setting " + std::string(key) + " is not declared");
}

const ConfigValue& Settings::value(std::string_view key, ConfigType type) const {
  for (const ConfigKey& k : keys_) {
    if (k.name != key) continue;
    const bool same = k.type == type || (type == ConfigType::kString && k.type == ConfigType::kEnum);
    if (!same) throw Error("setting " + k.name + " is " + type_name(k.type) + ", read as " + type_name(type));
    return k.value;
  }
  throw Error("setting " + std::string(key) + " is not declared");
}

std::int64_t Settings::get_int(std::string_view key) const { return std::get<std::int64_t>(value(key, ConfigType::kInteger)); }
double Settings::get_real(std::string_view key) const { return std::get<double>(value(key, ConfigType::kReal)); }
bool Settings::get_bool(std::string_view key) const { return std::get<bool>(value(key, ConfigType::kBool)); }
const std::string& Settings::get_string(std::string_view key) const {
  return std::get<std::string>(value(key, ConfigType::kString));
}
const std::vector<std::int64_t>& Settings::get_int_list(std::string_view key) const {
  return std::get<std::vector<std::int64_t>>(value(key, ConfigType::kIntList));
}

}  // namespace curio
