#include "iaplan/plan/constant_velocity_predictor.hpp"

#include <cassert>
#include <cmath>
#include <utility>

namespace iaplan::plan {

ConstantVelocityPredictor::ConstantVelocityPredictor(std::vector<StepUncertainty> step_uncertainty) {
  assert(step_uncertainty.empty() || static_cast<int>(step_uncertainty.size()) == kHorizonPoints);
  regions_.pooled = std::move(step_uncertainty);
}

ConstantVelocityPredictor::ConstantVelocityPredictor(ErrorRegions regions) : regions_(std::move(regions)) {
  assert(regions_.empty() || static_cast<int>(regions_.pooled.size()) == kHorizonPoints);
}

PredictionResult ConstantVelocityPredictor::predict(const PredictionScene& scene,
                                                    const std::vector<PlanPath>& plans) const {
  PredictionResult result;
  if (plans.empty()) {
    result.status = PredictionStatus::kInvalidInput;
    result.message = "no candidate plans";
    return result;
  }
  const RoadState& now = scene.hdv_history[kHistoryPoints - 1];
  if (!scene.hdv_history_valid[kHistoryPoints - 1]) {
    result.status = PredictionStatus::kInvalidInput;
    result.message = "the HDV's current history sample is not valid";
    return result;
  }
  if (!std::isfinite(now.s_m) || !std::isfinite(now.d_m) || !std::isfinite(now.vs_mps) || !std::isfinite(now.vd_mps)) {
    result.status = PredictionStatus::kInvalidInput;
    result.message = "the HDV's current state is not finite";
    return result;
  }
  PredictedPath path;
  for (int k = 0; k < kHorizonPoints; ++k) {
    const double t = (k + 1) * kPredictorStep_s;
    path[k] = {now.s_m + now.vs_mps * t, now.d_m + now.vd_mps * t};
  }
  result.hdv.assign(plans.size(), path);
  result.step_uncertainty = regions_.for_speed_limit(hdv_speed_limit_mps(scene));
  return result;
}

}  // namespace iaplan::plan
