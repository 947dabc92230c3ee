#include "iaplan/common/json_read.hpp"

#include "iaplan/common/error.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

namespace iaplan::json_read {
namespace {

using nlohmann::json;

std::string format_number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.12g", v);
  return text;
}

std::string integer_range(std::int64_t min, std::int64_t max) {
  const bool low = min != std::numeric_limits<std::int64_t>::min();
  const bool high = max != std::numeric_limits<std::int64_t>::max();
  if (low && high) {
    return "an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  }
  if (low) {
    return "an integer >= " + std::to_string(min);
  }
  if (high) {
    return "an integer <= " + std::to_string(max);
  }
  return "an integer";
}

std::string number_range(double min, double max) {
  const bool low = std::isfinite(min);
  const bool high = std::isfinite(max);
  if (low && high) {
    return "a number in [" + format_number(min) + ", " + format_number(max) + "]";
  }
  if (low) {
    return "a number >= " + format_number(min);
  }
  if (high) {
    return "a number <= " + format_number(max);
  }
  return "a finite number";
}

[[noreturn]] void fail(const std::string& where, const std::string& key, const std::string& expected,
                       const json& found) {
  throw InputError(where + ": key '" + key + "': expected " + expected + ", found " + shown(found));
}

}  // namespace

std::string shown(const json& value) {
  std::string text = value.dump(-1, ' ', false, json::error_handler_t::replace);
  if (text.size() > 40) {
    text = text.substr(0, 37) + "...";
  }
  return text;
}

const json& object(const json& value, const std::string& where) {
  if (!value.is_object()) {
    throw InputError(where + ": expected a JSON object, found " + shown(value));
  }
  return value;
}

const json& member(const json& obj, const std::string& key, const std::string& where) {
  object(obj, where);
  const auto it = obj.find(key);
  if (it == obj.end()) {
    throw InputError(where + ": key '" + key + "' is missing");
  }
  return *it;
}

std::int64_t integer(const json& obj, const std::string& key, const std::string& where, std::int64_t min,
                     std::int64_t max) {
  const json& v = member(obj, key, where);
  std::int64_t out = 0;
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      fail(where, key, integer_range(min, max), v);
    }
    out = static_cast<std::int64_t>(u);
  } else if (v.is_number_integer()) {
    out = v.get<std::int64_t>();
  } else {
    fail(where, key, integer_range(min, max), v);
  }
  if (out < min || out > max) {
    fail(where, key, integer_range(min, max), v);
  }
  return out;
}

std::uint64_t unsigned_integer(const json& obj, const std::string& key, const std::string& where) {
  const json& v = member(obj, key, where);
  if (v.is_number_unsigned()) {
    return v.get<std::uint64_t>();
  }
  if (v.is_number_integer() && v.get<std::int64_t>() >= 0) {
    return static_cast<std::uint64_t>(v.get<std::int64_t>());
  }
  fail(where, key, "an integer >= 0", v);
}

double number(const json& obj, const std::string& key, const std::string& where, double min, double max) {
  const json& v = member(obj, key, where);
  if (!v.is_number()) {
    fail(where, key, number_range(min, max), v);
  }
  const double out = v.get<double>();
  if (!std::isfinite(out) || out < min || out > max) {
    fail(where, key, number_range(min, max), v);
  }
  return out;
}

double number_value(const json& value, const std::string& what, const std::string& where) {
  if (!value.is_number() || !std::isfinite(value.get<double>())) {
    throw InputError(where + ": " + what + ": expected a finite number, found " + shown(value));
  }
  return value.get<double>();
}

std::string string(const json& obj, const std::string& key, const std::string& where) {
  const json& v = member(obj, key, where);
  if (!v.is_string()) {
    fail(where, key, "a string", v);
  }
  return v.get<std::string>();
}

std::string string_or(const json& obj, const std::string& key, const std::string& where, const std::string& fallback) {
  object(obj, where);
  if (!obj.contains(key)) {
    return fallback;
  }
  return string(obj, key, where);
}

bool boolean(const json& obj, const std::string& key, const std::string& where) {
  const json& v = member(obj, key, where);
  if (!v.is_boolean()) {
    fail(where, key, "true or false", v);
  }
  return v.get<bool>();
}

const json& array(const json& obj, const std::string& key, const std::string& where) {
  const json& v = member(obj, key, where);
  if (!v.is_array()) {
    fail(where, key, "an array", v);
  }
  return v;
}

}  // namespace iaplan::json_read
