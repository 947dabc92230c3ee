#pragma once
// The application's configuration: every stage's config struct, read from one YAML file with all errors
// reported together (STYLE.md).

#include "iaplan/sim/sim_config.hpp"

#include <string>

namespace iaplan::app {

struct AppConfig {
  sim::SimConfig sim;
  std::string source;       ///< the config file path ("<defaults>" without one)
  std::string config_hash;  ///< hash of the file's text
};

/// Loads `path` (empty: defaults only). Throws InputError listing every unknown key, wrong type and
/// out-of-range value, each with file, key and value.
AppConfig load_app_config(const std::string& path);

}  // namespace iaplan::app
