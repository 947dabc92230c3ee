#pragma once
// The paper's AV pipeline as an AvPolicy (DESIGN.md §2, §8, §9): every replan_period_s the candidate
// planner asks the predictors how each HDV responds to every candidate (one batch), applies the side-slip
// and distance constraints and ranks by TOPSIS; every step the MPC tracks the selected reference and its
// input drives the plant. Pure function of its observations and configuration (no SUMO, no clocks; the MPC's
// real-time mode is the one exception, off by default). Computation delay is modelled in simulated steps
// (PipelineConfig::plan_latency_steps).

#include "iaplan/common/prediction.hpp"
#include "iaplan/control/mpc.hpp"
#include "iaplan/plan/planner.hpp"
#include "iaplan/sim/policy.hpp"

#include <deque>
#include <memory>
#include <string>
#include <vector>

namespace iaplan::config {
class Section;
}

namespace iaplan::pipeline {

struct PipelineConfig {
  std::string predictor = "teacher";  ///< entry of `predictors:` that predicts HDVs within the interaction range
  double replan_period_s = 0.2;       ///< planning cycle; a multiple of the simulation step
  double interaction_range_m = 60.0;  ///< HDVs within this arc-length distance get the interactive predictor
  double perception_range_m = 150.0;  ///< HDVs farther away are not considered at all
  double desired_speed_factor = 1.0;  ///< desired speed = this × the AV's speed at the first step (≤ the limit)
  /// A lateral manoeuvre in progress keeps its end time when replanned, but never less than this [s].
  double min_manoeuvre_time_s = 1.5;
  /// Modelled computation delay in simulated steps: a planning cycle's reference takes effect this many steps
  /// after the observation it was planned from (the MPC tracks the previous plan meanwhile). 0: at once. The
  /// first plan of an episode takes effect at once (there is no earlier one).
  int plan_latency_steps = 0;
  /// Which predictions a planning cycle logs (for the chosen plan): "nearest", the HDV nearest to the AV (the
  /// figures), or "interactive", every HDV within interaction_range_m (closed-loop calibration and coverage:
  /// `iaplan calibrate --logs`, `iaplan coverage --logs`; about as many times larger as there are such HDVs).
  std::string log_predictions = "nearest";
};

/// Reads the `pipeline:` section; errors are collected in the document.
void load(config::Section section, PipelineConfig& config);

/// Counters since reset().
struct PipelineStatistics {
  int steps = 0;
  int replans = 0;
  int planner_fallbacks = 0;     ///< cycles whose reference is the braking fallback
  int prediction_fallbacks = 0;  ///< HDV predictions replaced by the fallback predictor
  int mpc_fallbacks = 0;         ///< steps whose command came from the MPC's fallback
};

class PipelinePolicy final : public sim::AvPolicy {
 public:
  /// `interactive` answers for HDVs within the interaction range, `fallback` (constant velocity) for the
  /// others and when `interactive` fails. Throws InputError when planner.use_uncertainty is on and either
  /// predictor gives no error regions (no calibration attached), naming the predictor.
  PipelinePolicy(const PipelineConfig& config, const plan::PlannerConfig& planner, const control::MpcConfig& mpc,
                 const vehicle::VehicleParams& vehicle, std::shared_ptr<const HdvPredictor> interactive,
                 std::shared_ptr<const HdvPredictor> fallback);

  void reset() override;
  sim::AvCommand step(const sim::AvObservation& observation) override;

  const PipelineStatistics& statistics() const { return stats_; }
  /// The last planning cycle's full result (tests, figures).
  const plan::PlannerResult& last_plan() const { return plan_; }

 private:
  plan::PlannerInput planner_input(const sim::AvObservation& obs) const;
  void replan(const sim::AvObservation& obs, sim::AvDiagnostics& diagnostics);
  void log_predictions(const plan::PlannerInput& in, const plan::PlannerResult& planned,
                       sim::AvDiagnostics& diagnostics) const;

  PipelineConfig config_;
  plan::PlannerConfig planner_config_;
  vehicle::VehicleParams vehicle_;
  std::shared_ptr<const HdvPredictor> interactive_;
  std::shared_ptr<const HdvPredictor> fallback_;
  control::MpcController mpc_;
  PipelineStatistics stats_;
  plan::PlannerResult plan_;
  bool have_plan_ = false;
  double plan_time_s_ = 0.0;
  // Planning cycles' results waiting for their modelled latency (plan_latency_steps), oldest first.
  struct Pending {
    plan::PlannerResult plan;
    double planned_s = 0.0;  // the observation it was planned from
    double active_s = 0.0;   // when it takes effect
  };
  std::deque<Pending> pending_;
  double last_replan_s_ = 0.0;
  // The lateral manoeuvre in progress (its target lane centre and when it ends), kept across replans.
  bool manoeuvre_ = false;
  double manoeuvre_target_d_m_ = 0.0;
  double manoeuvre_end_s_ = 0.0;
  double desired_speed_mps_ = -1.0;
};

}  // namespace iaplan::pipeline
