#pragma once
// The paper's "search method" for the MPC weights Q and R (Section IV-C; DESIGN.md §9): a derivative-free
// search (NLopt, kept out of this header) over the log-weights, each trial a closed-loop reference lane change
// on the nonlinear plant.

#include "iaplan/control/mpc.hpp"

#include <string>
#include <vector>

namespace iaplan::config {
class Section;
}

namespace iaplan::control {

/// The reference manoeuvre and the search settings (YAML section `tune_mpc:`).
struct WeightSearchConfig {
  std::vector<double> speeds_mps{20.0, 30.0};  ///< one closed-loop run per speed; the objective averages them
  double lane_change_offset_m = 3.5;           ///< H of the quintic lane change
  double lane_change_time_s = 4.5;             ///< T of the quintic lane change
  double start_time_s = 1.0;                   ///< when the lane change starts
  double duration_s = 8.0;                     ///< simulated time per run
  double effort_accel_weight = 0.01;           ///< objective weight of mean a_x² [m²/(m/s²)²]
  double effort_steer_rate_weight = 1.0;       ///< objective weight of mean (dδ/dt)² [m²/(rad/s)²]
  double fallback_penalty = 10.0;              ///< objective added per fallback step [m²]
  std::string algorithm = "bobyqa";            ///< "bobyqa" (NLopt LN_BOBYQA) or "neldermead" (LN_NELDERMEAD)
  int max_evaluations = 40;
  double log10_range = 1.5;  ///< each log10-weight searched within ± this of its starting value
};

/// Reads the `tune_mpc:` section; errors are collected in the document.
void load(config::Section section, WeightSearchConfig& config);

/// Closed-loop metrics of one reference lane change.
struct LaneChangeMetrics {
  double rms_lateral_error_m = 0.0;
  double rms_longitudinal_error_m = 0.0;
  double mean_accel_sq = 0.0;       ///< mean a_x² [(m/s²)²]
  double mean_steer_rate_sq = 0.0;  ///< mean (dδ/dt)² [(rad/s)²]
  double max_abs_steer_rad = 0.0;
  int fallbacks = 0;
  int steps = 0;
};

/// Runs the MPC (weights from `mpc`) at its step on the nonlinear plant (vehicle::step_plant) through the
/// quintic lane change of `search` at constant speed `speed_mps`, starting on the reference. Deterministic
/// except where a solve hits `mpc.deadline_s`.
LaneChangeMetrics run_reference_lane_change(const MpcConfig& mpc, const vehicle::VehicleParams& vehicle,
                                            const WeightSearchConfig& search, double speed_mps);

struct WeightTrial {
  double weight_vx = 0.0;
  double weight_x = 0.0;
  double weight_y = 0.0;
  double weight_ax = 0.0;
  double weight_steer = 0.0;
  double objective = 0.0;            ///< mean over speeds of e_y² + e_x² + effort terms + fallback penalty [m²]
  double rms_lateral_error_m = 0.0;  ///< mean over speeds
  int fallbacks = 0;
};

struct WeightSearchResult {
  std::vector<WeightTrial> trials;  ///< in evaluation order; the first is the starting weights
  int best = -1;                    ///< index of the lowest objective
  std::string status;               ///< NLopt's termination reason (or its error message)
};

/// Searches weight_vx, weight_y, weight_ax and weight_steer in log10 space around the values in `start`;
/// weight_x stays fixed as the scale (the MPC solution is invariant to scaling all weights together).
/// Never throws for a failed search: the trials so far are returned with the reason in `status`.
WeightSearchResult search_mpc_weights(const MpcConfig& start, const vehicle::VehicleParams& vehicle,
                                      const WeightSearchConfig& search);

}  // namespace iaplan::control
