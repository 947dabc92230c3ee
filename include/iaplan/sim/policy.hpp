#pragma once
// The AV policy interface the co-simulation driver calls every step, and the scripted policy shipped with
// the driver (a quintic lane change at a configured speed, tracked by a feedback law through the plant).
// The predictor–TOPSIS–MPC policy implements the same interface.

#include "iaplan/common/episode_log.hpp"
#include "iaplan/common/prediction.hpp"
#include "iaplan/common/road.hpp"
#include "iaplan/sim/sim_config.hpp"
#include "iaplan/vehicle/bicycle.hpp"

#include <array>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace iaplan::sim {

/// Another vehicle as the AV perceives it (world frame, vehicle centre, and road-aligned).
struct OtherVehicle {
  std::string id;
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;
  double speed_mps = 0.0;
  double accel_mps2 = 0.0;
  Frenet frenet;
  int lane_index = -1;
  double length_m = 0.0;
  double width_m = 0.0;
  bool is_target = false;  ///< the encounter's target HDV
};

/// What the policy sees each step.
struct AvObservation {
  double time_s = 0.0;
  vehicle::State av;  ///< the plant state (world frame, centre of gravity)
  Frenet av_frenet;
  int av_lane = -1;
  int target_lane = -1;  ///< the lane the AV is asked to reach (SUMO index where the AV is)
  /// Centre offset of that lane (NaN: none). Indices shift where lanes are added on the right; the offset
  /// of a continuing lane does not.
  double target_lane_centre_d_m = std::numeric_limits<double>::quiet_NaN();
  bool lane_change_requested = false;  ///< true from the ego trigger time on
  double speed_change_mps = 0.0;       ///< asked change of the AV's desired speed so far (ego decisions)
  const RoadGeometry* road = nullptr;
  std::vector<OtherVehicle> others;
  /// AV and target-HDV histories at 5 Hz and the road ahead, in the predictor frame at this instant.
  PredictionScene scene;
  /// The same for every other vehicle: other_scenes[i] pairs the AV with others[i] (its history and the
  /// road samples along its lane).
  std::vector<PredictionScene> other_scenes;
  double step_s = 0.1;
};

/// Planner/controller state for the log (DESIGN.md §10); -1, NaN or empty where not applicable.
struct AvDiagnostics {
  int selected_candidate = -1;
  int feasible_candidates = -1;
  int candidates = -1;  ///< candidates of the last planning cycle (including the braking fallback)
  double closeness = std::numeric_limits<double>::quiet_NaN();  ///< TOPSIS closeness of the chosen candidate
  /// Candidates of the planning cycle rejected, per reason (the planner's RejectionReason); -1 without one.
  struct Rejections {
    int side_slip = -1;
    int off_road = -1;
    int safety_distance = -1;
    int no_prediction = -1;
  } rejections;
  std::string planner_status;
  std::string mpc_status;
  double solve_time_s = 0.0;  ///< wall time of the MPC solve: for the timing report only, never logged with results
  int mpc_iterations = -1;    ///< solver iterations of this step's MPC solve (-1: no MPC)
  int mpc_unchecked_constraints = 0;  ///< left-out soft constraints the MPC's command violates (MpcResult)
  double tracking_error_m = std::numeric_limits<double>::quiet_NaN();  ///< AV CoG to the reference now
  int prediction_fallbacks = 0;               ///< HDVs predicted by the fallback in this step's planning cycle
  int hdvs_beyond_perception = 0;             ///< HDVs this step's planning cycle left out as too far away
  bool replanned = false;                     ///< a planning cycle ran at this step
  bool planner_fallback = false;              ///< the reference is the planner's braking fallback
  bool mpc_fallback = false;                  ///< the command came from the MPC's fallback
  bool fallback = false;                      ///< any fallback (planner or controller)
  std::vector<PredictionRecord> predictions;  ///< logged at replanning instants (PipelineConfig::log_predictions)
};

struct AvCommand {
  vehicle::Input input;
  AvDiagnostics diagnostics;
};

class AvPolicy {
 public:
  virtual ~AvPolicy() = default;
  /// Called once per episode before the first step.
  virtual void reset() = 0;
  /// The control input to apply over the next step. Must not throw for expected failures.
  virtual AvCommand step(const AvObservation& observation) = 0;
};

/// Quintic lane change from the current lateral offset to the target lane's centre over
/// `lane_change_time_s`, starting when the lane change is requested (again from where the AV is when a new
/// target lane is asked for); cruise speed `target_speed_factor` × the speed at the first step plus the asked
/// speed change; feedback on heading and lateral offset.
class ScriptedLaneChangePolicy : public AvPolicy {
 public:
  ScriptedLaneChangePolicy(ScriptedPolicyConfig config, vehicle::VehicleParams vehicle);
  void reset() override;
  AvCommand step(const AvObservation& observation) override;

 private:
  ScriptedPolicyConfig config_;
  vehicle::VehicleParams vehicle_;
  bool started_ = false;
  double target_centre_d_m_ = std::numeric_limits<double>::quiet_NaN();  ///< of the lane being reached
  double start_time_s_ = 0.0;
  double start_d_m_ = 0.0;
  double end_d_m_ = 0.0;
  double cruise_speed_mps_ = -1.0;
};

}  // namespace iaplan::sim
