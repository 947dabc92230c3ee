#pragma once
// The application's configuration: every stage's config struct, read from one YAML file with all errors
// reported together (STYLE.md). Every command reads the same file, so configs/default.yaml works with all
// of them; each command uses the sections it needs.

#include "iaplan/config/reader.hpp"
#include "iaplan/control/mpc.hpp"
#include "iaplan/control/weight_search.hpp"
#include "iaplan/plan/planner.hpp"
#include "iaplan/predict/config.hpp"
#include "iaplan/sim/sim_config.hpp"

#include <string>

namespace iaplan::app {

struct AppConfig {
  sim::SimConfig sim;  ///< seed, scenario, encounter, driver, background, av_response, scripted_policy, vehicle
  plan::PlannerConfig planner;
  control::MpcConfig mpc;
  control::WeightSearchConfig tune_mpc;
  predict::PredictorConfig predictor;
  predict::TrainingConfig training;
  std::string source;       ///< the config file path ("<defaults>" without one)
  std::string config_hash;  ///< hash of the file's text
};

/// Loads `path` (empty: defaults only). Throws InputError listing every unknown key, wrong type and
/// out-of-range value, each with file, key and value.
AppConfig load_app_config(const std::string& path);

/// The same from a parsed document (a file, or text for the fuzzer: tests/fuzz/fuzz_config.cpp); relative
/// scenario paths resolve against `config_dir`. Calls doc.finish(), so it throws the same InputError.
AppConfig load_app_config(config::Document& doc, const std::string& config_dir);

}  // namespace iaplan::app
