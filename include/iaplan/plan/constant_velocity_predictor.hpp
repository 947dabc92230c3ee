#pragma once
// The constant-velocity HDV predictor: the baseline of DESIGN.md §6 and the stand-in used by the planner's
// tests and benchmarks.

#include "iaplan/common/prediction.hpp"

#include <vector>

namespace iaplan::plan {

/// Predicts that the HDV keeps its current velocity (s and d rates of the last history sample), whatever the
/// AV plans. Optionally reports a fixed per-step error covariance (e.g. a calibrated one) so the planner's
/// uncertainty constraint can be exercised without the learned model.
class ConstantVelocityPredictor final : public HdvPredictor {
 public:
  /// `step_covariance` empty (no uncertainty) or kHorizonPoints entries.
  explicit ConstantVelocityPredictor(std::vector<Covariance2> step_covariance = {});

  /// kInvalidInput if there are no plans, the HDV's current sample is not valid, or it is non-finite.
  PredictionResult predict(const PredictionScene& scene, const std::vector<PlanPath>& plans) const override;
  std::string name() const override { return "constant_velocity"; }

 private:
  std::vector<Covariance2> step_covariance_;
};

}  // namespace iaplan::plan
