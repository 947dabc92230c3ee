#pragma once
// Calibrated error regions of a predictor (DESIGN.md §7, issue "calibrated uncertainty"): per horizon step
// an error covariance, a mean error (bias) and a Mahalanobis radius chosen so that the stated share of
// calibration errors falls inside (split-conformal), or the paper's single χ² ellipse. Pure functions of the
// errors; the application computes the errors from a predictor and a data set (iaplan calibrate).

#include "iaplan/common/prediction.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace iaplan::uq {

/// Errors truth − prediction of one sample at the 25 horizon steps, in (s, d) [m].
using TrajectoryError = std::array<RoadPoint2, kHorizonPoints>;

enum class CalibrationMethod {
  kConformalPerStep,  ///< per step: covariance and bias from the fit half, radius = conformal quantile of
                      ///< the Mahalanobis radii of the quantile half (coverage ≥ confidence on exchangeable data)
  kGaussianPerStep,   ///< per step: covariance and bias, radius √χ²₂(confidence)
  kPaperSingle,       ///< the paper's Eq. 7: one covariance of all steps' errors, √χ²₂ radius, no bias
};
enum class BiasHandling {
  kShiftCentre,  ///< the region is centred at prediction + mean error
  kInRadius,     ///< centred at the prediction; the covariance is the second moment E[e eᵀ], so the bias widens it
};

const char* to_string(CalibrationMethod method);
const char* to_string(BiasHandling bias);
/// Inverse of to_string; throws InputError naming `what` and the accepted values.
CalibrationMethod parse_calibration_method(const std::string& text, const std::string& what);
BiasHandling parse_bias_handling(const std::string& text, const std::string& what);

struct CalibrationOptions {
  double confidence = 0.95;
  CalibrationMethod method = CalibrationMethod::kConformalPerStep;
  BiasHandling bias = BiasHandling::kShiftCentre;
  /// Speed classes (a Mondrian calibration): ascending edges [m/s] of the speed limit of the HDV's lane at the
  /// prediction instant; each class gets regions fitted on its own errors (ErrorRegions). Empty: one pooled fit.
  std::vector<double> speed_limit_edges_mps;
};

/// The fewest fit and quantile errors a speed class needs (the conformal rank ⌈(n+1)·0.95⌉ ≤ n needs n ≥ 19).
inline constexpr std::int64_t kMinClassSamples = 20;

/// One speed class of a calibration: [min_speed_limit_mps, max_speed_limit_mps) with its own regions.
struct SpeedClassCalibration {
  double min_speed_limit_mps = 0.0;
  double max_speed_limit_mps = 0.0;  ///< +infinity for the last class (written as null)
  std::int64_t samples_fit = 0;
  std::int64_t samples_quantile = 0;
  std::vector<StepUncertainty> steps;  ///< kHorizonPoints entries
};

/// A calibration file's content.
struct Calibration {
  std::string predictor;       ///< "constant_velocity" or the model file's name
  std::string model_checksum;  ///< FNV-1a of the model file's bytes; empty for constant velocity
  std::string data_source;     ///< the calibration data set
  CalibrationOptions options;
  std::int64_t samples_fit = 0;                      ///< errors the covariance and bias were fitted on
  std::int64_t samples_quantile = 0;                 ///< errors the conformal radius was taken from (0 for the others)
  std::vector<StepUncertainty> steps;                ///< kHorizonPoints entries: the pooled fit over every class
  std::vector<SpeedClassCalibration> speed_classes;  ///< options.speed_limit_edges_mps.size() + 1 classes, or none
};

/// The regions a predictor reports with this calibration (its classes, if any, and the pooled fit).
ErrorRegions error_regions(const Calibration& calibration);

/// Checks speed-class edges: finite, positive, strictly ascending. Throws InputError naming `what`.
void check_speed_edges(const std::vector<double>& edges_mps, const std::string& what);

/// Fits a calibration's pooled regions and, with options.speed_limit_edges_mps, those of each speed class from
/// the errors of each half and the speed limit of the HDV's lane at each error's prediction instant
/// (fit_speed_limit_mps and quantile_speed_limit_mps parallel to fit and quantile). Sets steps, samples_*, options and
/// speed_classes of `out`. Throws InputError naming `what`, the class and its counts if a class has fewer than
/// kMinClassSamples errors in a half.
void fit_calibration(const std::vector<TrajectoryError>& fit, const std::vector<double>& fit_speed_limit_mps,
                     const std::vector<TrajectoryError>& quantile, const std::vector<double>& quantile_speed_limit_mps,
                     const CalibrationOptions& options, const std::string& what, Calibration& out);

/// Fits the regions. `fit` gives covariance and bias; `quantile` the conformal radius (method
/// kConformalPerStep; ignored by the others, which may pass it empty). Preconditions: `fit` has at least 3
/// errors and, for the conformal method, `quantile` at least 1; confidence in (0, 1).
std::vector<StepUncertainty> fit_step_uncertainty(const std::vector<TrajectoryError>& fit,
                                                  const std::vector<TrajectoryError>& quantile,
                                                  const CalibrationOptions& options);

/// Gaussian regions from given covariances: zero bias, radius √χ²₂(confidence) (tests, benchmarks and the
/// paper's form).
std::vector<StepUncertainty> gaussian_regions(const std::vector<Covariance2>& covariances, double confidence);

/// Whether the error e (truth − prediction) lies inside the step's region.
bool inside(const StepUncertainty& step, RoadPoint2 error);
/// Area of the step's region [m²]: π r² √det Σ.
double area_m2(const StepUncertainty& step);

/// Empirical coverage of the regions on a set of errors.
struct CoverageReport {
  std::int64_t samples = 0;
  std::array<double, kHorizonPoints> inside_fraction{};  ///< per step
  double whole_trajectory = 0.0;                         ///< share of samples inside at every step
  std::array<double, kHorizonPoints> area_m2{};          ///< region area per step
  double mean_area_m2 = 0.0;
};
CoverageReport coverage(const std::vector<TrajectoryError>& errors, const std::vector<StepUncertainty>& steps);
/// Coverage of errors whose regions differ (speed classes): error i is scored against region_sets[set_of[i]];
/// the area is the mean over the errors.
CoverageReport coverage(const std::vector<TrajectoryError>& errors,
                        const std::vector<std::vector<StepUncertainty>>& region_sets, const std::vector<int>& set_of);

/// The calibration as JSON text (the calibration file).
std::string to_json(const Calibration& calibration);
/// Parses a calibration file's text. Throws InputError naming `source` and the key for anything malformed.
Calibration calibration_from_json(const std::string& text, const std::string& source);
/// Reads a calibration file; throws InputError naming the file.
Calibration read_calibration(const std::string& path);

}  // namespace iaplan::uq
