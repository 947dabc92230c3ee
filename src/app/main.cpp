// iaplan: interaction-aware motion planning in SUMO co-simulation. Subcommands are in cmd_*.cpp.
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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const iaplan::InputError& e) {
    std::cerr << "iaplan: error: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "iaplan: error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
