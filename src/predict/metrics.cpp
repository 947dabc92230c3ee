#include "iaplan/predict/metrics.hpp"

#include <cmath>

namespace iaplan::predict {

namespace {
constexpr int kStepsPerSecond = 5;
static_assert(kStepsPerSecond * kPredictorStep_s > 1.0 - 1e-12 && kStepsPerSecond * kPredictorStep_s < 1.0 + 1e-12,
              "metrics assume 5 Hz predictor samples");
static_assert(kStepsPerSecond * kMetricSeconds == kHorizonPoints, "metrics assume a 5 s horizon at 5 Hz");
}  // namespace

void MetricsAccumulator::add(const PredictedPath& prediction, const PredictedPath& truth) {
  for (int k = 0; k < kHorizonPoints; ++k) {
    const double ds = prediction[k].s_m - truth[k].s_m;
    const double dd = prediction[k].d_m - truth[k].d_m;
    const double sq = ds * ds + dd * dd;
    sum_error_m_[k] += std::sqrt(sq);
    sum_squared_m2_[k] += sq;
  }
  ++samples_;
}

TrajectoryMetrics MetricsAccumulator::result() const {
  TrajectoryMetrics m;
  m.samples = samples_;
  if (samples_ == 0) return m;
  const double n = static_cast<double>(samples_);
  double cumulative = 0.0;
  for (int k = 0; k < kHorizonPoints; ++k) {
    cumulative += sum_error_m_[k];
    if ((k + 1) % kStepsPerSecond == 0) {
      const int second = (k + 1) / kStepsPerSecond - 1;
      m.ade_at_s[second] = cumulative / (n * (k + 1));
      m.fde_at_s[second] = sum_error_m_[k] / n;
      m.rmse_at_s[second] = std::sqrt(sum_squared_m2_[k] / n);
    }
  }
  m.ade_m = cumulative / (n * kHorizonPoints);
  m.fde_m = sum_error_m_[kHorizonPoints - 1] / n;
  return m;
}

PredictedPath constant_velocity_prediction(const PredictionScene& scene) {
  const RoadState& now = scene.hdv_history[kHistoryPoints - 1];
  PredictedPath p;
  for (int k = 0; k < kHorizonPoints; ++k) {
    const double t = (k + 1) * kPredictorStep_s;
    p[k] = {now.s_m + now.vs_mps * t, now.d_m + now.vd_mps * t};
  }
  return p;
}

PredictedPath constant_acceleration_prediction(const PredictionScene& scene) {
  const RoadState& now = scene.hdv_history[kHistoryPoints - 1];
  const RoadState& before = scene.hdv_history[kHistoryPoints - 2];
  double as = 0.0, ad = 0.0;
  if (scene.hdv_history_valid[kHistoryPoints - 2] && scene.hdv_history_valid[kHistoryPoints - 1]) {
    as = (now.vs_mps - before.vs_mps) / kPredictorStep_s;
    ad = (now.vd_mps - before.vd_mps) / kPredictorStep_s;
  }
  PredictedPath p;
  for (int k = 0; k < kHorizonPoints; ++k) {
    const double t = (k + 1) * kPredictorStep_s;
    p[k] = {now.s_m + now.vs_mps * t + 0.5 * as * t * t, now.d_m + now.vd_mps * t + 0.5 * ad * t * t};
  }
  return p;
}

}  // namespace iaplan::predict
