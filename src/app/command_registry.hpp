#pragma once
// Subcommands register themselves here (one cmd_<name>.cpp each), so adding a command never edits main.cpp.

#include <CLI/CLI.hpp>

#include <functional>
#include <stdexcept>
#include <string>

namespace iaplan::app {

/// Adds one subcommand to the CLI. `setup` creates the subcommand on `parent` and sets its callback; the
/// callback throws iaplan::InputError (or std::exception) on bad input, which main() reports and exits 2.
struct CommandRegistration {
  CommandRegistration(std::string name, std::function<void(CLI::App& parent)> setup);
};

/// Ends a command with a given exit code after its outputs are written: main() prints the message (if any)
/// on stderr and exits with `code` — 3 when a batch finished with more failed episodes than allowed,
/// 128 + signal when a run was interrupted (130 for SIGINT, 143 for SIGTERM).
class ExitWith : public std::runtime_error {
 public:
  ExitWith(int code, const std::string& message) : std::runtime_error(message), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

/// Calls every registered setup function, in name order.
void setup_all_commands(CLI::App& app);

}  // namespace iaplan::app
