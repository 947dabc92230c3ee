#pragma once
// `iaplan evaluate`: ADE/FDE/RMSE of trained models and of the kinematic baselines on the same samples.

#include "iaplan/predict/dataset.hpp"
#include "iaplan/predict/metrics.hpp"

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace iaplan::predict {

struct ModelSpec {
  std::string name;
  std::filesystem::path file;
};

/// Rows in order: the given models, then `constant_velocity` and `constant_acceleration`.
struct EvaluationTable {
  std::vector<std::pair<std::string, TrajectoryMetrics>> rows;
};

/// Parses "NAME=FILE". Throws InputError for a missing '=', an empty name or file, or the reserved
/// baseline names.
ModelSpec parse_model_spec(const std::string& text);

/// Metrics of every model (loaded with TransformerPredictor::load; each record's ego future is its plan)
/// and of the two baselines over all samples of `data`. Throws InputError for unusable model files (named)
/// and duplicate names; std::runtime_error if a model produces non-finite output.
EvaluationTable evaluate_models(const Dataset& data, const std::vector<ModelSpec>& models, int threads = 1);

/// Metrics of one model file over all samples of `data` (each record's ego future as its plan). Throws
/// InputError for an unusable file, std::runtime_error for non-finite output.
TrajectoryMetrics evaluate_model(const Dataset& data, const std::filesystem::path& file, int threads = 1);

/// Metrics of the two baselines only.
EvaluationTable evaluate_baselines(const Dataset& data);

/// A Markdown table: model, samples, ADE, FDE, RMSE at 1..5 s [m].
std::string to_markdown(const EvaluationTable& table);
/// {"models": {NAME: {"ade_m", "fde_m", "ade_at_s": {"1".."5"}, "fde_at_s", "rmse_at_s", "samples"}}}.
std::string to_json(const EvaluationTable& table);

}  // namespace iaplan::predict
