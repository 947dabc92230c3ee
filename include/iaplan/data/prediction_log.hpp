#pragma once
// The closed loop's prediction log: OUT/predictions/<episode>.csv, what the policy predicted for the HDV
// nearest to the AV at each replanning instant (for the chosen plan), with its calibrated error regions, one
// row per horizon step. The figures draw it; `iaplan coverage --logs` scores it against what happened.
//
// Columns: time_s, hdv_id, predictor, origin_s_m, step, horizon_s, pred_s_m, pred_d_m (predictor frame of
// that instant: s from origin_s_m along the reference line, d left of it), pred_x_m, pred_y_m (world frame),
// then the region: centre_s_m, centre_d_m (prediction + bias), cov_ss_m2, cov_sd_m2, cov_dd_m2, radius,
// semi_major_m, semi_minor_m, angle_rad (major axis, CCW from the road direction); region columns empty
// without uncertainty.

#include "iaplan/common/road.hpp"
#include "iaplan/common/episode_log.hpp"

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace iaplan::data {

/// Path of an episode's prediction log inside a run directory.
std::filesystem::path prediction_log_path(const std::filesystem::path& run_dir, const std::string& name);

/// The CSV text (fixed formatting: equal records give equal bytes).
std::string prediction_log_csv(const std::vector<std::pair<double, PredictionRecord>>& records,
                               const RoadGeometry& road);

/// One replanning instant read back.
struct LoggedPrediction {
  double time_s = 0.0;
  std::string hdv_id;
  std::string predictor;
  double origin_s_m = 0.0;
  PredictedPath predicted{};
  std::vector<StepUncertainty> regions;  ///< empty or kHorizonPoints
};

/// Reads a prediction log. Throws InputError naming the file, line and column on malformed content.
std::vector<LoggedPrediction> read_prediction_log(const std::filesystem::path& path);

}  // namespace iaplan::data
