// iaplan: interaction-aware motion planning in SUMO co-simulation. Subcommands are in cmd_*.cpp.
#include "iaplan/runs/batch.hpp"
#include "app/command_registry.hpp"
#include "iaplan/common/error.hpp"

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>
#include <utility>

namespace iaplan::app {
namespace {
std::map<std::string, std::function<void(CLI::App&)>>& registry() {
  static std::map<std::string, std::function<void(CLI::App&)>> commands;
  return commands;
}

/// "iaplan" followed by the subcommands CLI11 had reached when it stopped, e.g. "iaplan generate".
std::string command_path(const CLI::App& app) {
  std::string path = "iaplan";
  const CLI::App* current = &app;
  while (!current->get_subcommands().empty()) {
    current = current->get_subcommands().front();
    path += " " + current->get_name();
  }
  return path;
}

std::string command_list(CLI::App& app) {
  std::string list;
  for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    list += (list.empty() ? "" : ", ") + sub->get_name();
  }
  return list;
}

/// A readable message for a command-line error. Arguments CLI11 could not place are reported first, even
/// when CLI11 stopped at a missing required option: a misspelt `--confg` explains a missing `--config`.
std::string describe_parse_error(CLI::App& app, const CLI::ParseError& e) {
  const std::string path = command_path(app);
  const std::vector<std::string> extras = app.remaining(true);
  if (!extras.empty()) {
    if (path == "iaplan" && extras.front().rfind('-', 0) != 0) {
      return "unknown command '" + extras.front() + "' (commands: " + command_list(app) + ")";
    }
    std::string list;
    for (const auto& x : extras) {
      list += (list.empty() ? "" : " ") + x;
    }
    return "unknown option or unexpected argument: " + list;
  }
  if (path == "iaplan" && dynamic_cast<const CLI::RequiredError*>(&e) != nullptr) {
    return "no command given (commands: " + command_list(app) + ")";
  }
  // CLI11 words these two as "--x: 1 required INT missing" and "--x: At Most 1 required but received 2".
  std::string text = e.what();
  const auto colon = text.find(": ");
  if (dynamic_cast<const CLI::ArgumentMismatch*>(&e) != nullptr && colon != std::string::npos) {
    const std::string option = text.substr(0, colon);
    if (text.find(" missing", colon) != std::string::npos) {
      return option + ": expects a value";
    }
    if (text.find("At Most 1 required", colon) != std::string::npos) {
      return option + ": given more than once";
    }
  }
  return text;
}
}  // namespace

CommandRegistration::CommandRegistration(std::string name, std::function<void(CLI::App&)> setup) {
  registry().emplace(std::move(name), std::move(setup));
}

void setup_all_commands(CLI::App& app) {
  for (auto& [name, setup] : registry()) {
    setup(app);
  }
}

}  // namespace iaplan::app

int main(int argc, char** argv) {
  CLI::App app{"iaplan: interaction-aware motion planning of an AV among SUMO-driven HDVs"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "iaplan 0.1.0");
  iaplan::app::setup_all_commands(app);
  iaplan::runs::set_command_line(argc, argv);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) {
      return app.exit(e);  // --help, --version
    }
    // Every other command-line error is bad input: exit 2 like a bad config (README).
    std::cerr << "iaplan: error: " << iaplan::app::describe_parse_error(app, e) << "\n"
              << "Run '" << iaplan::app::command_path(app) << " --help' for the options.\n";
    return 2;
  } catch (const iaplan::app::ExitWith& e) {
    if (*e.what() != '\0') {
      std::cerr << "iaplan: " << e.what() << '\n';
    }
    return e.code();
  } catch (const iaplan::InputError& e) {
    std::cerr << "iaplan: error: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "iaplan: error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
