#pragma once
// Subcommands register themselves here (one cmd_<name>.cpp each), so adding a command never edits main.cpp.

#include <CLI/CLI.hpp>

#include <functional>
#include <string>

namespace iaplan::app {

/// Adds one subcommand to the CLI. `setup` creates the subcommand on `parent` and sets its callback; the
/// callback throws iaplan::InputError (or std::exception) on bad input, which main() reports and exits 2.
struct CommandRegistration {
  CommandRegistration(std::string name, std::function<void(CLI::App& parent)> setup);
};

/// Calls every registered setup function, in name order.
void setup_all_commands(CLI::App& app);

}  // namespace iaplan::app
