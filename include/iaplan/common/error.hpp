#pragma once
// Error kinds shared by every stage (STYLE.md "Three kinds of failure, kept apart").

#include <stdexcept>
#include <string>

namespace iaplan {

/// Bad input at start-up: a config, scenario, model or data file that cannot be used. The message names the
/// file, key or value and what was expected. Caught once in main(), printed, exit code 2.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace iaplan
