#pragma once
// The tables of `iaplan counterfactual` (iaplan/experiment/counterfactual.hpp) from its part files: summary.json
// (ADE/FDE per model over candidate, driven and responsive branches, plan sensitivity, paired differences, errors by
// plan kind and plan, the worst plans) and branches.csv. counterfactual_report.hpp turns the summary into
// summary.md.

#include "iaplan/experiment/app_config.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace iaplan::experiment {

struct CounterfactualTables {
  nlohmann::json summary;    ///< summary.json
  std::string branches_csv;  ///< one row per (scene, plan, model) of the scored scenes
  int scenes_ok = 0;
  int scenes_failed = 0;
  std::vector<std::string> failures;  ///< "scene k: reason", one per failed scene
};

/// The tables of the part files `parts` (in scene order) for `models` (cv included by name), of a run that
/// asked for `requested` scenes; the bootstrap settings come from `config`.
CounterfactualTables counterfactual_tables(const std::vector<nlohmann::json>& parts,
                                           const std::vector<std::string>& models, const AppConfig& config,
                                           int requested);

}  // namespace iaplan::experiment
