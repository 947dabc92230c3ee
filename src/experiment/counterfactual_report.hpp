#pragma once
// summary.md of `iaplan counterfactual` (iaplan/experiment/counterfactual.hpp) from its summary.json: the ADE/FDE and
// plan sensitivity table per model, sensitivity by the kinds of the two plans, the branches where the plan changed the
// target's response, paired differences between the models, errors by plan kind and the worst plans.

#include "iaplan/experiment/app_config.hpp"
#include "iaplan/experiment/counterfactual.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace iaplan::experiment {

/// `v` printed with `format` ("%.3f" by default); "–" when it is not finite (tables and branches.csv).
std::string format_number(double v, const char* format = "%.3f");

/// The Markdown summary of `summary` (the summary.json object) for `models` (besides cv), with the scenes
/// that failed (`failures`, one line each) at the end.
std::string counterfactual_markdown(const nlohmann::json& summary, const std::vector<std::string>& models,
                                    const AppConfig& config, const CounterfactualOptions& options,
                                    const std::vector<std::string>& failures);

}  // namespace iaplan::experiment
