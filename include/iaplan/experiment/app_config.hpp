#pragma once
// The application's configuration: every stage's config struct, read from one YAML file with all errors
// reported together (STYLE.md). Every command reads the same file, so configs/default.yaml works with all
// of them; each command uses the sections it needs.

#include "iaplan/experiment/experiment_config.hpp"
#include "iaplan/config/reader.hpp"
#include "iaplan/control/mpc.hpp"
#include "iaplan/control/weight_search.hpp"
#include "iaplan/pipeline/pipeline_policy.hpp"
#include "iaplan/pipeline/predictors.hpp"
#include "iaplan/plan/planner.hpp"
#include "iaplan/predict/config.hpp"
#include "iaplan/sim/policy.hpp"
#include "iaplan/sim/sim_config.hpp"

#include <map>
#include <memory>
#include <string>

namespace iaplan::experiment {

struct AppConfig {
  sim::SimConfig sim;  ///< seed, scenario, encounter, driver, background, av_response, scripted_policy, vehicle
  /// Who drives the AV in av_hdv mode: scripted (the quintic scripted policy), pipeline (predictor, planner
  /// and MPC) or sumo_driver (SUMO's own models, the reference).
  std::string policy = "scripted";
  pipeline::PipelineConfig pipeline;
  std::map<std::string, pipeline::PredictorFiles> predictors;  ///< `predictors:` plus the built-in `cv`
  plan::PlannerConfig planner;
  control::MpcConfig mpc;
  control::WeightSearchConfig tune_mpc;
  predict::PredictorConfig predictor;
  predict::TrainingConfig training;
  ExperimentConfig experiment;
  std::string source;       ///< the config file path ("<defaults>" without one)
  std::string config_hash;  ///< hash of the file's text
};

/// Loads `path` (empty: defaults only). Throws InputError listing every unknown key, wrong type and
/// out-of-range value, each with file, key and value.
AppConfig load_app_config(const std::string& path);

/// Sets the AV policy (scripted, pipeline, sumo_driver) and what follows from it; throws InputError naming
/// `what` for another value or a pipeline predictor the config does not define.
void set_policy(AppConfig& config, const std::string& policy, const std::string& what);

/// The AV policy the config asks for, with its models loaded: null for the scripted policy (the episode
/// runner's default) and for sumo_driver (SUMO drives the AV). Throws InputError naming unusable files.
std::unique_ptr<sim::AvPolicy> make_policy(const AppConfig& config);

/// The same from a parsed document (a file, or text for the fuzzer: tests/fuzz/fuzz_config.cpp); relative
/// scenario paths resolve against `config_dir`. Calls doc.finish(), so it throws the same InputError.
AppConfig load_app_config(config::Document& doc, const std::string& config_dir);

}  // namespace iaplan::experiment
