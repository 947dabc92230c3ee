#pragma once
// The `experiment:` and `variants:` sections of the application config (see app/experiment.hpp).

#include <map>
#include <string>
#include <vector>

namespace iaplan::config {
class Section;
}

namespace iaplan::experiment {

struct VariantSpec {
  std::string policy = "pipeline";  ///< pipeline, scripted or sumo_driver
  std::string predictor;            ///< entry of predictors: (pipeline); empty: pipeline.predictor
  bool use_uncertainty = true;      ///< planner.use_uncertainty (pipeline)
};

struct ScenarioSpec {
  std::string speed_class;  ///< the name in experiment.scenarios (e.g. low, high)
  std::string sumocfg;
};

struct ExperimentConfig {
  std::vector<std::string> variants{"with_uncertainty", "without_uncertainty"};
  /// Episode i runs on scenarios[i mod n]. Empty: the config's scenario (speed class from its limit).
  std::vector<ScenarioSpec> scenarios;
  std::string reference_variant = "with_uncertainty";  ///< paired differences are taken against it
  int bootstrap_resamples = 2000;
  unsigned long long bootstrap_seed = 1;
  /// Built-in variants (with_uncertainty, without_uncertainty, cv_predictor, no_plan_input, teacher, student,
  /// sumo_driver, scripted), plus or overridden by the config's `variants:` section.
  std::map<std::string, VariantSpec> definitions;
};

/// A road set (`iaplan experiment --roads FILE`, docs/roads.md): `roads:` maps each road's name to its .sumocfg,
/// relative to the file; an optional `description:`. The roads in file order, each its own class in the
/// tables. Throws InputError naming the file and every bad key (a missing file, an unknown key, no roads).
std::vector<ScenarioSpec> load_road_set(const std::string& path);

/// Reads `experiment:` and `variants:` of the root section; relative scenario paths against `config_dir`.
void load_experiment(config::Section root, ExperimentConfig& config, const std::string& config_dir);

}  // namespace iaplan::experiment
