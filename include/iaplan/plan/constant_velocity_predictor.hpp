#pragma once
// The constant-velocity HDV predictor: the baseline of DESIGN.md §6 and the stand-in used by the planner's
// tests and benchmarks.

#include "iaplan/common/prediction.hpp"

#include <vector>

namespace iaplan::plan {

/// Predicts that the HDV keeps its current velocity (s and d rates of the last history sample), whatever the
/// AV plans. Optionally reports per-step error regions (its own calibration, `iaplan calibrate --model
/// cv`) for the planner's uncertainty constraint.
class ConstantVelocityPredictor final : public HdvPredictor {
 public:
  /// `step_uncertainty` empty (no uncertainty) or kHorizonPoints entries.
  explicit ConstantVelocityPredictor(std::vector<StepUncertainty> step_uncertainty = {});
  /// Regions conditioned on the HDV's speed: each scene gets those of its HDV's speed class.
  explicit ConstantVelocityPredictor(ErrorRegions regions);

  /// kInvalidInput if there are no plans, the HDV's current sample is not valid, or it is non-finite.
  PredictionResult predict(const PredictionScene& scene, const std::vector<PlanPath>& plans) const override;
  std::string name() const override { return "constant_velocity"; }
  bool has_uncertainty() const override { return !regions_.empty(); }

 private:
  ErrorRegions regions_;
};

}  // namespace iaplan::plan
