#pragma once
// The prediction errors that calibration and coverage are computed from (DESIGN.md §7): on a data set
// (each window's own ego future as the plan), and on the closed loop's own logs (what the policy predicted
// for the nearest HDV at each replanning instant against what that HDV then did).

#include "iaplan/pipeline/predictors.hpp"
#include "iaplan/predict/dataset.hpp"
#include "iaplan/uq/calibration.hpp"

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace iaplan::pipeline {

/// Errors truth − prediction of the predictor (no calibration needed) on every record of `data`, and the
/// index of the episode each record belongs to. Throws InputError for unusable model files, and
/// std::runtime_error if the predictor fails on a record.
struct DatasetErrors {
  std::vector<uq::TrajectoryError> errors;
  std::vector<int> episode;  ///< data.episodes index of each error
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
/// regions it reported). Instants whose 5 s horizon runs past the episode's end are skipped.
struct LoggedErrors {
  std::vector<uq::TrajectoryError> errors;
  std::vector<StepUncertainty> regions;  ///< the regions logged with them (constant per predictor)
};
std::map<std::string, LoggedErrors> closed_loop_errors(const std::filesystem::path& run_dir);

/// The coverage report as a Markdown table (per step: inside fraction and area; whole-trajectory share).
std::string coverage_markdown(const std::vector<std::pair<std::string, uq::CoverageReport>>& reports);

}  // namespace iaplan::pipeline
