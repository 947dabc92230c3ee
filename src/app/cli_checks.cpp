#include "app/cli_checks.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <charconv>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace iaplan::app::checks {
namespace {

namespace fs = std::filesystem;

/// "<value> is not <what>", with "an empty value" for an empty string.
std::string rejection(const std::string& value, const std::string& what) {
  return (value.empty() ? std::string("an empty value") : value) + " is not " + what;
}

std::string format_number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

bool parse_number(const std::string& value, double& out) {
  char* end = nullptr;
  out = std::strtod(value.c_str(), &end);
  return !value.empty() && end == value.c_str() + value.size() && std::isfinite(out);
}

/// `tag` is what --help shows after the type, e.g. "INT:POSITIVE".
CLI::Validator integer_check(long long min, long long max, const std::string& what, const std::string& tag) {
  return CLI::Validator(
      [min, max, what](std::string& value) -> std::string {
        long long v = 0;
        const char* begin = value.data();
        const char* end = value.data() + value.size();
        if (begin != end && *begin == '+') {
          ++begin;
        }
        const auto [ptr, ec] = std::from_chars(begin, end, v);
        if (value.empty() || ec != std::errc() || ptr != end || v < min || v > max) {
          return rejection(value, what);
        }
        return {};
      },
      tag);
}

}  // namespace

CLI::Validator integer_in(long long min, long long max, const std::string& what) {
  return integer_check(min, max, what, "in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
}

CLI::Validator positive_integer() { return integer_check(1, INT_MAX, "a positive integer", "POSITIVE"); }

CLI::Validator unsigned_integer() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        unsigned long long v = 0;
        const char* end = value.data() + value.size();
        const auto [ptr, ec] = std::from_chars(value.data(), end, v);
        if (value.empty() || ec != std::errc() || ptr != end) {
          return rejection(value, "an integer in [0, 18446744073709551615]");
        }
        return {};
      },
      "NON-NEGATIVE");
}

CLI::Validator number_in(double min, double max, const std::string& what) {
  return CLI::Validator(
      [min, max, what](std::string& value) -> std::string {
        double v = 0.0;
        if (!parse_number(value, v) || v < min || v > max) {
          return rejection(value, what);
        }
        return {};
      },
      "in [" + format_number(min) + ", " + format_number(max) + "]");
}

CLI::Validator positive_number(const std::string& what) {
  return CLI::Validator(
      [what](std::string& value) -> std::string {
        double v = 0.0;
        if (!parse_number(value, v) || !(v > 0.0)) {
          return rejection(value, what);
        }
        return {};
      },
      "POSITIVE");
}

CLI::Validator one_of(const std::vector<std::string>& allowed) {
  std::string list;
  for (const auto& a : allowed) {
    list += (list.empty() ? "" : ", ") + a;
  }
  return CLI::Validator(
      [allowed, list](std::string& value) -> std::string {
        for (const auto& a : allowed) {
          if (value == a) {
            return {};
          }
        }
        return "'" + value + "' is not one of " + list;
      },
      "{" + list + "}");
}

CLI::Validator existing_file() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        std::error_code ec;
        const auto status = fs::status(value, ec);
        if (!fs::exists(status)) {
          return "file '" + value + "' does not exist";
        }
        if (fs::is_directory(status)) {
          return "'" + value + "' is a directory, expected a file";
        }
        return {};
      },
      "FILE");
}

CLI::Validator existing_directory() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        std::error_code ec;
        const auto status = fs::status(value, ec);
        if (!fs::exists(status)) {
          return "directory '" + value + "' does not exist";
        }
        if (!fs::is_directory(status)) {
          return "'" + value + "' is a file, expected a directory";
        }
        return {};
      },
      "DIR");
}

CLI::Validator output_file() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        std::error_code ec;
        if (value.empty()) {
          return "an empty path is not a file name";
        }
        if (fs::is_directory(value, ec)) {
          return "'" + value + "' is a directory, expected a file name";
        }
        return {};
      },
      "FILE");
}

CLI::Validator output_directory() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        std::error_code ec;
        if (value.empty()) {
          return "an empty path is not a directory name";
        }
        const auto status = fs::status(value, ec);
        if (fs::exists(status) && !fs::is_directory(status)) {
          return "'" + value + "' is a file, expected a directory";
        }
        // The nearest existing ancestor must be a directory this process can write to (EROFS on a
        // read-only file system, also for root).
        fs::path existing = fs::absolute(value, ec);
        while (!existing.empty() && !fs::exists(existing, ec) && existing.has_parent_path() &&
               existing != existing.parent_path()) {
          existing = existing.parent_path();
        }
        if (!fs::is_directory(existing, ec)) {
          return "'" + value + "' cannot be created: '" + existing.string() + "' is not a directory";
        }
        if (::access(existing.c_str(), W_OK) != 0) {
          return "'" + value + "' cannot be written: '" + existing.string() + "': " + std::strerror(errno);
        }
        return {};
      },
      "DIR");
}

CLI::Validator model_spec() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        const auto eq = value.find('=');
        if (eq == std::string::npos || eq == 0 || eq + 1 == value.size()) {
          return "'" + value + "' is not NAME=FILE";
        }
        std::string file = value.substr(eq + 1);
        return existing_file()(file);
      },
      "NAME=FILE");
}

}  // namespace iaplan::app::checks
