#pragma once
// The prediction errors that calibration and coverage are computed from (DESIGN.md §7): on a data set
// (each window's own ego future as the plan), and on the closed loop's own logs (what the policy predicted
// for the chosen plan at each replanning instant, for the nearest HDV or for every interactive one
// (pipeline.log_predictions), against what that HDV then did).

#include "iaplan/pipeline/predictors.hpp"
#include "iaplan/predict/dataset.hpp"
#include "iaplan/uq/calibration.hpp"

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace iaplan::pipeline {

/// Errors truth − prediction of the predictor (no calibration needed) on every record of `data`, the index
/// of the episode each record belongs to, and the speed limit of the target's lane now. Throws InputError for unusable
/// model files, and std::runtime_error if the predictor fails on a record.
struct DatasetErrors {
  std::vector<uq::TrajectoryError> errors;
  std::vector<int> episode;             ///< data.episodes index of each error
  std::vector<double> speed_limit_mps;  ///< of the target's lane at its position "now" (speed classes)
};
DatasetErrors prediction_errors(const PredictorFiles& files, const predict::Dataset& data);

/// The split-conformal calibration of a predictor on a data set that neither its training nor its early
/// stopping saw: covariance and bias on the even-numbered episodes, the radius on the odd ones (split by
/// episode, so windows of one episode never fall on both sides). Throws InputError if the data set is the
/// model's own training data or has fewer than two episodes.
uq::Calibration calibrate(const PredictorFiles& files, const predict::Dataset& data,
                          const uq::CalibrationOptions& options);

/// Reads a calibration file and checks that it belongs to the predictor; throws InputError naming both
/// files otherwise.
uq::Calibration read_matching_calibration(const std::string& name, const PredictorFiles& files);

/// The closed loop's errors of one run directory, per predictor that answered (its name → errors and the
/// regions it reported with each). Instants whose 5 s horizon runs past the episode's end are skipped.
struct LoggedErrors {
  std::vector<uq::TrajectoryError> errors;
  std::vector<std::vector<StepUncertainty>> region_sets;  ///< the distinct regions logged (one per speed class)
  std::vector<int> region_of;                             ///< per error: its logged regions, an index into region_sets
  std::vector<int> episode;                               ///< per error: the index of its episode in the run's manifest
  std::vector<double> speed_limit_mps;  ///< per error: of the HDV's lane where it was at the prediction instant
};
std::map<std::string, LoggedErrors> closed_loop_errors(const std::filesystem::path& run_dir);

/// The split-conformal calibration of a predictor on the closed loop's own logs (pipeline runs of `generate`
/// or `experiment`, ideally with log_predictions: interactive): the errors of every logged prediction made
/// by this predictor (model file name, or constant velocity), covariance and bias on the even-numbered
/// episodes of each run, the radius on the odd ones; with options.speed_limit_edges_mps also per speed class of
/// the speed limit of the HDV's lane at the prediction instant (a Mondrian calibration). The planner's behaviour shapes
/// these errors, so the calibration is iterated with the runs it protects (scripts/calibrate_closed_loop.sh). Throws
/// InputError if a run has no prediction log of this predictor or there are too few errors.
uq::Calibration calibrate_on_logs(const PredictorFiles& files, const std::vector<std::filesystem::path>& runs,
                                  const uq::CalibrationOptions& options);

/// The coverage report as a Markdown table (per step: inside fraction and area; whole-trajectory share).
std::string coverage_markdown(const std::vector<std::pair<std::string, uq::CoverageReport>>& reports);

}  // namespace iaplan::pipeline
