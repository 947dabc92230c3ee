#include "evaluation.hpp"

#include "iaplan/uq/ellipse.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace iaplan::plan::detail {

// Clearance between two road-aligned boxes whose centres are (ds, dd) apart, with half lengths summing to
// hl and half widths to hw: the distance between the rectangles (0 when they overlap). Exact for boxes
// aligned with the road; the distance along the line between the centres overestimates it for diagonal
// positions (a car ahead in the next lane) by up to the box size.
double box_gap_m(double ds, double dd, double hl, double hw) {
  const double gs = std::max(0.0, std::abs(ds) - hl);
  const double gd = std::max(0.0, std::abs(dd) - hw);
  return std::hypot(gs, gd);
}

// Path curvature from the road-frame kinematics: road curvature plus the curvature of the (s, d) curve.
double path_curvature_1pm(const CandidateState& k, double road_curvature_1pm) {
  // Without speed along the road, the plan moves the car sideways (or turns it on the spot), which it cannot:
  // unbounded curvature. Standing still has none beyond the road's.
  if (k.vs_mps < 1e-3) {
    const bool sideways = std::abs(k.vd_mps) > 1e-6 || std::abs(k.ad_mps2) > 1e-9;
    return sideways ? std::numeric_limits<double>::infinity() : road_curvature_1pm;
  }
  const double v2 = k.vs_mps * k.vs_mps + k.vd_mps * k.vd_mps;
  return road_curvature_1pm + (k.vs_mps * k.ad_mps2 - k.vd_mps * k.as_mps2) / (v2 * std::sqrt(v2));
}

// Steps 3 and 4, the part that needs no prediction: the 5 Hz plan path, side slip (Eq. 9), O_sta, O_com, O_eff.
void evaluate_kinematics(Candidate& c, const PlannerInput& in, const ReferenceLine& line,
                         const vehicle::VehicleParams& veh, double beta_limit, double theta0) {
  // Steady-state side slip β = κ (l_r − m l_f v² / (2 c_r L)) = κ (l_r − k v²) (vehicle::steady_state_side_slip_rad).
  const double slip_k = veh.mass_kg * veh.cg_to_front_m / (2.0 * veh.cornering_rear_npr * vehicle::wheelbase_m(veh));
  double theta_prev = theta0;
  bool slip_ok = true;
  bool on_road = true;
  const double half_width = 0.5 * veh.width_m;
  const double half_length = 0.5 * veh.length_m;
  Indicators ind;
  double max_beta = 0.0;
  // Over the predictor horizon, and on to the end of the lateral manoeuvre when it ends later: a delayed
  // manoeuvre must not look cheaper for having part of itself beyond the horizon.
  const int samples =
      std::max(kHorizonPoints, static_cast<int>(std::ceil(c.lateral.end_time_s() / kPredictorStep_s - 1e-9)));
  for (int k = 0; k < samples; ++k) {
    const CandidateState st = sample(c, (k + 1) * kPredictorStep_s);
    if (k < kHorizonPoints) {
      c.path[k] = {st.s_m, st.d_m};
      c.path_yaw_rad[k] = std::atan2(st.vd_mps, std::max(st.vs_mps, 0.0));
      if (in.road != nullptr) {
        // The centre's and the front's cross-sections: a lane's end is reached by the front bumper first, and
        // where it tapers away (a junction) its drivable width shrinks before the next layout begins.
        const double s_centre = in.origin_arc_length_m + st.s_m;
        for (const double s_line : {s_centre, s_centre + half_length}) {
          on_road = on_road && st.d_m - half_width >= in.road->drivable_right_edge_d_m(s_line) - 1e-6 &&
                    st.d_m + half_width <= in.road->drivable_left_edge_d_m(s_line) + 1e-6;
        }
      }
    }
    const ReferenceLinePoint road = line.evaluate(in.origin_arc_length_m + st.s_m);
    const double kappa = path_curvature_1pm(st, road.curvature_1pm);
    const double speed2 = st.vs_mps * st.vs_mps + st.vd_mps * st.vd_mps;
    const double speed = std::sqrt(speed2);
    const double beta = kappa * (veh.cg_to_rear_m - slip_k * speed2);
    max_beta = std::max(max_beta, std::abs(beta));
    slip_ok = slip_ok && std::abs(beta) <= beta_limit;
    ind.stability += beta * beta;
    ind.efficiency += (speed - in.desired_speed_mps) * (speed - in.desired_speed_mps);
    const double theta = road.heading_rad + std::atan2(st.vd_mps, std::max(st.vs_mps, 0.0));
    const double dtheta = theta - theta_prev;
    ind.comfort += dtheta * dtheta;
    theta_prev = theta;
  }
  c.indicators = ind;
  c.max_abs_side_slip_rad = max_beta;
  c.leaves_road = !on_road;
  c.rejection = !slip_ok ? RejectionReason::kSideSlip : !on_road ? RejectionReason::kOffRoad : RejectionReason::kNone;
}

// Steps 3 and 4 against the predictions: distance constraint (Eq. 10) and O_saf.
void evaluate_safety(Candidate& c, int index, const PlannerInput& in, const std::vector<PredictionResult>& predictions,
                     std::vector<std::vector<uq::PreparedEllipse>>& ellipse_shapes, const PlannerConfig& cfg,
                     const vehicle::VehicleParams& veh) {
  // Eq. 10: box gap S ≥ L_ell + S_saf, L_ell the region's radius from its centre (prediction + bias) towards
  // the AV (for the steps up to region_horizon_s; 0 later); O_saf from the AV point to the region's nearest point.
  const double av_hl = 0.5 * veh.length_m;
  const double av_hw = 0.5 * veh.width_m;
  constexpr double kNegligibleExponent = 50.0;
  const double zeta_min = std::min(cfg.zeta_longitudinal_1pm2, cfg.zeta_lateral_1pm2);
  // Steps whose region enters the constraint: those at or before region_horizon_s.
  const int region_steps = static_cast<int>(std::floor(cfg.region_horizon_s / kPredictorStep_s + 1e-9));
  double margin = std::numeric_limits<double>::infinity();
  double safety = 0.0;
  for (std::size_t h = 0; h < predictions.size(); ++h) {
    const PredictedPath& hdv = predictions[h].hdv[index];
    const double hl = 0.5 * in.hdvs[h].length_m;
    const double hw = 0.5 * in.hdvs[h].width_m;
    const bool with_ellipse = !ellipse_shapes[h].empty();
    for (int k = 0; k < kHorizonPoints; ++k) {
      const RoadPoint2& p = c.path[k];
      // The HDV's centre: the prediction, shifted by the mean error when the calibrated region is used.
      RoadPoint2 q = hdv[k];
      if (with_ellipse) {
        const RoadPoint2& bias = predictions[h].step_uncertainty[k].bias;
        q = {q.s_m + bias.s_m, q.d_m + bias.d_m};
      }
      const double ds = p.s_m - q.s_m;
      const double dd = p.d_m - q.d_m;
      const double dist = std::sqrt(ds * ds + dd * dd);
      const double ux = dist > 0.0 ? ds / dist : 1.0;
      const double uy = dist > 0.0 ? dd / dist : 0.0;
      // The AV's box turned by its direction of travel, as the road-aligned box around it: during a lane
      // change its front corner reaches past the road-aligned box (0.35 m at 0.16 rad, the violation of
      // merge episode 463, docs/results.md).
      const double yaw = std::abs(c.path_yaw_rad[k]);
      const double av_hl_k = av_hl * std::cos(yaw) + av_hw * std::sin(yaw);
      const double av_hw_k = av_hl * std::sin(yaw) + av_hw * std::cos(yaw);
      const double gap = box_gap_m(ds, dd, av_hl_k + hl, av_hw_k + hw);
      double l_ell = 0.0;
      double es = ds;
      double ed = dd;
      bool negligible = false;
      if (with_ellipse) {
        uq::PreparedEllipse& e = ellipse_shapes[h][k];
        e.set_centre({q.s_m, q.d_m});
        l_ell = e.radius_along(ux, uy);
        // Far from the region, its O_saf term is below e^-50 (every ellipse point is at least dist − a away):
        // it cannot change the sum of any candidate that is not negligible as a whole, so the exact nearest
        // point (the cycle's costliest part) is skipped.
        const double largest_axis = std::max(e.ellipse().semi_major_m, e.ellipse().semi_minor_m);
        const double clear = std::max(0.0, dist - largest_axis);
        negligible = zeta_min * clear * clear > kNegligibleExponent;
        if (!negligible) {
          const uq::Vec2 n = e.nearest_point({p.s_m, p.d_m});
          es = p.s_m - n.x;
          ed = p.d_m - n.y;
        }
      }
      margin = std::min(margin, gap - ((k < region_steps ? l_ell : 0.0) + cfg.safe_distance_m));
      if (!negligible) {
        safety += std::exp(-(cfg.zeta_longitudinal_1pm2 * es * es + cfg.zeta_lateral_1pm2 * ed * ed));
      }
    }
  }
  c.indicators.safety = safety;
  c.min_distance_margin_m = margin;
  if (c.rejection == RejectionReason::kNone && margin < 0.0) {
    c.rejection = RejectionReason::kSafetyDistance;
  }
}

}  // namespace iaplan::plan::detail
