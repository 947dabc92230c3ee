#pragma once
// Typed reads of JSON members (manifest.json, road.json, meta.json, model architecture) with errors that name
// the file, the key, the value found and what was expected. nlohmann's own get<int>() on a float is a
// float-to-int cast (undefined behaviour out of range) and its messages do not name the key: read through
// these instead.

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>

namespace iaplan::json_read {

/// Throws InputError "<where>: expected a JSON object, found <value>" unless `value` is an object.
const nlohmann::json& object(const nlohmann::json& value, const std::string& where);
/// The member `key` of `object`; throws InputError "<where>: key '<key>' is missing" when absent (or when
/// `object` is not an object).
const nlohmann::json& member(const nlohmann::json& object, const std::string& key, const std::string& where);
/// An integer member in [min, max]. Floats (even 3.0) and out-of-range values are errors.
std::int64_t integer(const nlohmann::json& object, const std::string& key, const std::string& where, std::int64_t min,
                     std::int64_t max);
/// An unsigned integer member (seeds).
std::uint64_t unsigned_integer(const nlohmann::json& object, const std::string& key, const std::string& where);
/// A finite number member in [min, max] (integers are accepted).
double number(const nlohmann::json& object, const std::string& key, const std::string& where, double min, double max);
/// A finite number element (for arrays of numbers); `what` names it in the message, e.g. "reference_line[3][0]".
double number_value(const nlohmann::json& value, const std::string& what, const std::string& where);
/// A string member.
std::string string(const nlohmann::json& object, const std::string& key, const std::string& where);
/// An optional string member: `fallback` when absent; an error when present and not a string.
std::string string_or(const nlohmann::json& object, const std::string& key, const std::string& where,
                      const std::string& fallback);
/// A boolean member.
bool boolean(const nlohmann::json& object, const std::string& key, const std::string& where);
/// An array member.
const nlohmann::json& array(const nlohmann::json& object, const std::string& key, const std::string& where);

/// The value as it would appear in the file, shortened to about 40 characters for messages.
std::string shown(const nlohmann::json& value);

}  // namespace iaplan::json_read
