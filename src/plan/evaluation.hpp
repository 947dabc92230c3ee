#pragma once
// Steps 3 and 4 of a planning cycle (docs/planning_control.md, "Constraints" and "Indicators"): a candidate's
// kinematic checks and indicators, and its distance constraint and O_saf against the HDVs' predictions.
// Internal to src/plan (planner.cpp is the user; the geometry helpers also serve its reference).

#include "iaplan/common/prediction.hpp"
#include "iaplan/plan/planner.hpp"
#include "iaplan/uq/ellipse.hpp"

#include <vector>

namespace iaplan::plan::detail {

/// Clearance between two road-aligned boxes whose centres are (ds, dd) apart (half lengths summing to hl,
/// half widths to hw) [m]; 0 when they overlap.
double box_gap_m(double ds, double dd, double hl, double hw);

/// Path curvature from the road-frame kinematics: road curvature plus that of the (s, d) curve [1/m];
/// unbounded for a plan that moves sideways without moving along.
double path_curvature_1pm(const CandidateState& k, double road_curvature_1pm);

/// The part of steps 3–4 that needs no prediction: the 5 Hz plan path, side slip (Eq. 9), O_sta, O_com,
/// O_eff, the drivable-area check; sets c.path, c.indicators (but O_saf), c.max_abs_side_slip_rad and
/// c.rejection. `beta_limit` is |atan(c μ g)|, `theta0` the direction of travel now.
void evaluate_kinematics(Candidate& c, const PlannerInput& in, const ReferenceLine& line,
                         const vehicle::VehicleParams& veh, double beta_limit, double theta0);

/// Steps 3–4 against the predictions of candidate `index`: the distance constraint (Eq. 10, the regions up
/// to region_horizon_s) and O_saf; `ellipse_shapes[h]` holds HDV h's prepared regions (empty: none).
void evaluate_safety(Candidate& c, int index, const PlannerInput& in, const std::vector<PredictionResult>& predictions,
                     std::vector<std::vector<uq::PreparedEllipse>>& ellipse_shapes, const PlannerConfig& cfg,
                     const vehicle::VehicleParams& veh);

}  // namespace iaplan::plan::detail
