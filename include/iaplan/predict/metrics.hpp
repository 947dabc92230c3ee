#pragma once
// Displacement metrics (ADE, FDE, and per-second ADE/FDE/RMSE as in the NGSIM/highD literature) and the
// kinematic baselines every comparison table includes.

#include "iaplan/common/prediction.hpp"

#include <array>
#include <cstdint>

namespace iaplan::predict {

inline constexpr int kMetricSeconds = 5;  ///< metrics are reported at 1, 2, 3, 4, 5 s

/// Metrics over a set of predictions [m]. `ade_at_s[i]`: mean displacement over the steps up to (i+1) s;
/// `fde_at_s[i]`: mean displacement at (i+1) s; `rmse_at_s[i]`: root of the mean squared displacement at
/// (i+1) s. All zero when samples == 0.
struct TrajectoryMetrics {
  double ade_m = 0.0;
  double fde_m = 0.0;
  std::array<double, kMetricSeconds> ade_at_s{};
  std::array<double, kMetricSeconds> fde_at_s{};
  std::array<double, kMetricSeconds> rmse_at_s{};
  std::int64_t samples = 0;
};

/// Accumulates Euclidean displacement errors in the (s, d) predictor frame.
class MetricsAccumulator {
 public:
  void add(const PredictedPath& prediction, const PredictedPath& truth);
  TrajectoryMetrics result() const;

 private:
  std::array<double, kHorizonPoints> sum_error_m_{};
  std::array<double, kHorizonPoints> sum_squared_m2_{};
  std::int64_t samples_ = 0;
};

/// Constant velocity from the last history point (its s, d and vs, vd): X(t) = X0 + v0 t.
PredictedPath constant_velocity_prediction(const PredictionScene& scene);
/// Constant acceleration: X(t) = X0 + v0 t + a t²/2 with a = (v0 − v(−0.2 s)) / 0.2 s from the last two
/// history velocities; falls back to constant velocity when the previous point is not valid.
PredictedPath constant_acceleration_prediction(const PredictionScene& scene);

}  // namespace iaplan::predict
