#pragma once
// One row per vehicle per step of an episode (DESIGN.md §10), shared by sim/ (producer) and data/ (CSV
// files, datasets). World frame, vehicle centre, SI units.

#include "iaplan/common/prediction.hpp"

#include <limits>
#include <string>
#include <vector>

namespace iaplan {

enum class Role { kAv, kHdv, kBackground };

/// "AV", "HDV", "BG".
const char* to_string(Role role);
/// Inverse of to_string; false if `text` is none of them.
bool role_from_string(const std::string& text, Role& role);

struct VehicleRecord {
  double time_s = 0.0;
  std::string vehicle_id;
  Role role = Role::kHdv;
  double x_m = 0.0;  ///< centre, world frame
  double y_m = 0.0;
  double vx_mps = 0.0;       ///< body frame, longitudinal
  double vy_mps = 0.0;       ///< body frame, lateral (0 for SUMO-driven vehicles)
  double ax_mps2 = 0.0;      ///< longitudinal acceleration
  double heading_rad = 0.0;  ///< counter-clockwise from +x
  double yaw_rate_radps = 0.0;
  int lane_index = -1;  ///< SUMO lane index (0 rightmost), -1 off any lane
  double length_m = 0.0;
  double width_m = 0.0;
  // AV planner/controller state; empty/-1/NaN on other rows and where the policy has none.
  int selected_candidate = -1;
  int feasible_candidates = -1;
  std::string mpc_status;
  int mpc_iterations = -1;  ///< solver iterations of the step's MPC solve (-1: none)
  int candidates = -1;
  double closeness = std::numeric_limits<double>::quiet_NaN();
  int rejected_side_slip = -1;
  int rejected_off_road = -1;
  int rejected_safety_distance = -1;
  int rejected_no_prediction = -1;
  std::string planner_status;
  double tracking_error_m = std::numeric_limits<double>::quiet_NaN();
  int prediction_fallbacks = -1;
};

/// What the policy predicted at a replanning instant for the HDV nearest to the AV, for the chosen plan
/// (the figures and the closed-loop coverage). Predictor frame of that instant: origin at the AV's arc
/// length `origin_s_m` along the road's reference line.
struct PredictionRecord {
  std::string hdv_id;
  double origin_s_m = 0.0;
  std::string predictor;  ///< which predictor answered (the interactive one, or the fallback)
  PredictedPath predicted{};
  std::vector<StepUncertainty> regions;  ///< empty without uncertainty
};

/// The ids of the two encounter vehicles of every episode.
inline constexpr const char* kEgoId = "ego";        ///< the AV (av_hdv) or the ego HDV (hdv_hdv)
inline constexpr const char* kTargetId = "target";  ///< the target HDV

}  // namespace iaplan
