#include "iaplan/plan/planner.hpp"

#include "braking.hpp"
#include "candidate.hpp"

#include "iaplan/config/reader.hpp"
#include "iaplan/plan/topsis.hpp"
#include "iaplan/uq/ellipse.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <sstream>

namespace iaplan::plan {

namespace {

using detail::braking_candidates;
using detail::choose_braking;
using detail::make_candidate;

constexpr double kHorizon_s = kHorizonPoints * kPredictorStep_s;
constexpr double kAtRestLateral = 0.05;  // |ḋ| [m/s] and |d̈| [m/s²] below which a start delay is allowed

bool finite(const RoadState& s) {
  return std::isfinite(s.s_m) && std::isfinite(s.d_m) && std::isfinite(s.vs_mps) && std::isfinite(s.vd_mps);
}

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

// Step 1: the candidate set, in a fixed order (lane keeping per speed, then lane changes per target lane,
// speed, lateral time and delay; braking last; speeds by increasing |offset|). Ties in TOPSIS go to the
// earliest.
std::vector<Candidate> generate(const PlannerInput& in, const PlannerConfig& cfg) {
  // Speeds closest to the current one first, so that ties (equal indicators) keep the current speed.
  std::vector<double> offsets = cfg.target_speed_offsets_mps;
  std::stable_sort(offsets.begin(), offsets.end(), [](double a, double b) {
    return std::abs(a) < std::abs(b) || (std::abs(a) == std::abs(b) && a < b);
  });
  std::vector<double> speeds;
  for (double offset : offsets) {
    const double v = std::clamp(in.av.vs_mps + offset, 0.0, in.speed_limit_mps);
    if (std::none_of(speeds.begin(), speeds.end(), [v](double u) { return std::abs(u - v) < 1e-9; })) {
      speeds.push_back(v);
    }
  }
  const bool at_rest_laterally =
      std::abs(in.av.vd_mps) < kAtRestLateral && std::abs(in.av_accel_d_mps2) < kAtRestLateral;
  std::vector<Candidate> out;
  out.reserve(speeds.size() *
                  (1 + in.target_lane_centres_d_m.size() * cfg.lane_change_times_s.size() * cfg.start_delays_s.size()) +
              1 + in.target_lane_centres_d_m.size() + in.escape_lane_centres_d_m.size());
  // A manoeuvre in progress keeps its end time for the candidates that continue it.
  auto lateral_times = [&](double target) {
    if (in.manoeuvre_time_s > 0.0 && std::abs(target - in.manoeuvre_target_d_m) < 1e-6) {
      return std::vector<double>{in.manoeuvre_time_s};
    }
    return cfg.lane_change_times_s;
  };
  const double keep_time = lateral_times(in.current_lane_centre_d_m).front();
  for (double v : speeds) {
    out.push_back(make_candidate(CandidateKind::kLaneKeep, in, in.current_lane_centre_d_m, v, 0.0, keep_time,
                                 cfg.max_accel_mps2, cfg.max_jerk_mps3, cfg.lateral_start_speed_mps));
  }
  for (double target : in.target_lane_centres_d_m) {
    for (double v : speeds) {
      for (double time : lateral_times(target)) {
        for (double delay : cfg.start_delays_s) {
          if (delay > 0.0 && !at_rest_laterally) {
            continue;
          }
          out.push_back(make_candidate(CandidateKind::kLaneChange, in, target, v, delay, time, cfg.max_accel_mps2,
                                       cfg.max_jerk_mps3, cfg.lateral_start_speed_mps));
        }
      }
    }
  }
  const auto braking = braking_candidates(in, cfg, [&](double target) { return lateral_times(target).front(); });
  out.insert(out.end(), braking.begin(), braking.end());
  return out;
}

bool prediction_usable(const PredictionResult& p, std::size_t plans, bool need_uncertainty, std::string& why) {
  if (!p.ok()) {
    why = std::string(to_string(p.status)) + ": " + p.message;
    return false;
  }
  if (p.hdv.size() != plans) {
    why = "predictor returned " + std::to_string(p.hdv.size()) + " paths for " + std::to_string(plans) + " plans";
    return false;
  }
  if (!p.step_uncertainty.empty() && static_cast<int>(p.step_uncertainty.size()) != kHorizonPoints) {
    why = "predictor returned " + std::to_string(p.step_uncertainty.size()) + " error regions";
    return false;
  }
  if (need_uncertainty && p.step_uncertainty.empty()) {
    why = "planner.use_uncertainty is true but the predictor gave no error regions (attach a calibration)";
    return false;
  }
  for (const PredictedPath& path : p.hdv) {
    for (const RoadPoint2& q : path) {
      if (!std::isfinite(q.s_m) || !std::isfinite(q.d_m)) {
        why = "non-finite predicted position";
        return false;
      }
    }
  }
  for (const StepUncertainty& u : p.step_uncertainty) {
    const Covariance2& c = u.covariance;
    if (!std::isfinite(c.ss) || !std::isfinite(c.sd) || !std::isfinite(c.dd) || !std::isfinite(u.radius) ||
        !std::isfinite(u.bias.s_m) || !std::isfinite(u.bias.d_m)) {
      why = "non-finite error region";
      return false;
    }
  }
  return true;
}

// Step 2: every HDV's response to every plan. The interactive HDVs in one batched call, the others by the
// fallback; an interactive prediction that is unusable is replaced by the fallback's. Returns false (with
// `why`) when some HDV has no usable prediction at all.
bool predict_all(const PlannerInput& in, const std::vector<PlanPath>& plans, const PlannerPredictors& predictors,
                 bool need_uncertainty, PlannerResult& result, std::string& why) {
  const std::size_t count = in.hdvs.size();
  result.predictions.assign(count, PredictionResult{});
  result.prediction_source.assign(count, std::string());
  for (const bool interactive : {true, false}) {
    std::vector<std::size_t> members;
    std::vector<PredictionScene> scenes;
    for (std::size_t h = 0; h < count; ++h) {
      if (in.hdvs[h].interactive == interactive) {
        members.push_back(h);
        scenes.push_back(in.hdvs[h].scene);
      }
    }
    if (members.empty()) {
      continue;
    }
    const HdvPredictor& predictor = interactive ? predictors.interactive : predictors.fallback;
    std::vector<PredictionResult> answers = predictor.predict_many(scenes, plans);
    answers.resize(members.size());  // a predictor answering too few scenes leaves failed results
    for (std::size_t i = 0; i < members.size(); ++i) {
      const std::size_t h = members[i];
      std::string problem;
      if (!prediction_usable(answers[i], plans.size(), need_uncertainty, problem) && interactive) {
        result.message += (result.message.empty() ? "" : "; ") + std::string("HDV ") + in.hdvs[h].id + ": " +
                          predictor.name() + " failed (" + problem + "), " + predictors.fallback.name() + " used";
        ++result.prediction_fallbacks;
        answers[i] = predictors.fallback.predict(scenes[i], plans);
        result.prediction_source[h] = predictors.fallback.name();
        problem.clear();
      } else {
        result.prediction_source[h] = predictor.name();
      }
      if (!problem.empty() || !prediction_usable(answers[i], plans.size(), need_uncertainty, problem)) {
        why = "HDV " + in.hdvs[h].id + ": " + problem;
        return false;
      }
      result.predictions[h] = std::move(answers[i]);
    }
  }
  return true;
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
      if (in.road != nullptr) {
        const double s_line = in.origin_arc_length_m + st.s_m;
        on_road = on_road && st.d_m - half_width >= in.road->right_edge_d_m(s_line) - 1e-6 &&
                  st.d_m + half_width <= in.road->left_edge_d_m(s_line) + 1e-6;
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
      const double gap = box_gap_m(ds, dd, av_hl + hl, av_hw + hw);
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

// Step 6.
std::vector<ReferencePoint> world_reference(const Candidate& c, const PlannerInput& in, const ReferenceLine& line,
                                            const PlannerConfig& cfg) {
  const int n = static_cast<int>(std::lround(kHorizon_s / cfg.reference_step_s));
  std::vector<ReferencePoint> out(n + 1);
  for (int i = 0; i <= n; ++i) {
    const double t = i * cfg.reference_step_s;
    const CandidateState st = sample(c, t);
    const double s_line = in.origin_arc_length_m + st.s_m;
    const ReferenceLinePoint road = line.evaluate(s_line);
    const Point2 w = line.to_world(s_line, st.d_m);
    const double scale = 1.0 - road.curvature_1pm * st.d_m;  // ds on the offset curve per ds on the line
    ReferencePoint& r = out[i];
    r.t_s = t;
    r.x_m = w.x_m;
    r.y_m = w.y_m;
    r.heading_rad = road.heading_rad + std::atan2(st.vd_mps, std::max(st.vs_mps, 0.0) * scale);
    r.speed_mps = std::hypot(st.vs_mps * scale, st.vd_mps);
    r.curvature_1pm = path_curvature_1pm(st, road.curvature_1pm);
    r.s_m = st.s_m;
    r.d_m = st.d_m;
  }
  return out;
}

bool input_valid(const PlannerInput& in, std::string& why) {
  if (!finite(in.av) || !std::isfinite(in.av_accel_s_mps2) || !std::isfinite(in.av_accel_d_mps2) ||
      !std::isfinite(in.current_lane_centre_d_m) || !std::isfinite(in.origin_arc_length_m)) {
    why = "non-finite AV state";
    return false;
  }
  if (!(in.speed_limit_mps > 0.0) || !std::isfinite(in.speed_limit_mps) || !std::isfinite(in.desired_speed_mps)) {
    why = "speed limit must be positive";
    return false;
  }
  for (double d : in.target_lane_centres_d_m) {
    if (!std::isfinite(d)) {
      why = "non-finite target lane";
      return false;
    }
  }
  for (double d : in.escape_lane_centres_d_m) {
    if (!std::isfinite(d)) {
      why = "non-finite escape lane";
      return false;
    }
  }
  for (const HdvInput& h : in.hdvs) {
    if (!(h.length_m > 0.0) || !(h.width_m > 0.0)) {
      why = "HDV footprint must be positive";
      return false;
    }
  }
  return true;
}

}  // namespace

const char* to_string(RejectionReason reason) {
  switch (reason) {
    case RejectionReason::kNone:
      return "none";
    case RejectionReason::kOffRoad:
      return "off_road";
    case RejectionReason::kSideSlip:
      return "side_slip";
    case RejectionReason::kSafetyDistance:
      return "safety_distance";
    case RejectionReason::kNoPrediction:
      return "no_prediction";
  }
  return "unknown";
}

const char* to_string(CandidateKind kind) {
  switch (kind) {
    case CandidateKind::kLaneKeep:
      return "lane_keep";
    case CandidateKind::kLaneChange:
      return "lane_change";
    case CandidateKind::kBraking:
      return "braking";
  }
  return "unknown";
}

const char* to_string(PlannerStatus status) {
  switch (status) {
    case PlannerStatus::kPredictionFallback:
      return "prediction_fallback";
    case PlannerStatus::kOk:
      return "ok";
    case PlannerStatus::kFallbackBraking:
      return "fallback_braking";
    case PlannerStatus::kPredictionFailed:
      return "prediction_failed";
    case PlannerStatus::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

CandidateState sample(const Candidate& candidate, double t_s) {
  const Kinematics1d lon = candidate.longitudinal.at(t_s);
  const Kinematics1d lat = candidate.lateral.at(t_s);
  return {lon.position, lat.position, lon.velocity, lat.velocity, lon.acceleration, lat.acceleration};
}

PlannerResult plan_cycle(const PlannerInput& input, const HdvPredictor& predictor, const ReferenceLine& reference_line,
                         const PlannerConfig& config, const vehicle::VehicleParams& vehicle) {
  return plan_cycle(input, PlannerPredictors{predictor, predictor}, reference_line, config, vehicle);
}

namespace {

// Invalid input: brake from a sanitised state so the caller still gets a usable reference.
PlannerResult braking_for_invalid_input(const PlannerInput& input, const std::string& why,
                                        const ReferenceLine& reference_line, const PlannerConfig& config) {
  PlannerResult result;
  PlannerInput safe;
  safe.av.d_m = std::isfinite(input.av.d_m) ? input.av.d_m : 0.0;
  safe.av.vs_mps = std::isfinite(input.av.vs_mps) ? std::max(0.0, input.av.vs_mps) : 0.0;
  safe.current_lane_centre_d_m = safe.av.d_m;
  safe.origin_arc_length_m = std::isfinite(input.origin_arc_length_m) ? input.origin_arc_length_m : 0.0;
  Candidate brake =
      make_candidate(CandidateKind::kBraking, safe, safe.av.d_m, 0.0, 0.0, config.lane_change_times_s.front(),
                     config.braking_decel_mps2, config.braking_jerk_mps3);
  brake.rejection = RejectionReason::kNoPrediction;
  result.status = PlannerStatus::kInvalidInput;
  result.message = why;
  result.candidates.push_back(brake);
  result.chosen = 0;
  result.rejection_counts[static_cast<int>(RejectionReason::kNoPrediction)] = 1;
  result.reference = world_reference(brake, safe, reference_line, config);
  return result;
}

// Step 1: the candidates with their kinematic indicators and side-slip check; returns the index of the first
// braking candidate (the braking ones are last).
int generate_candidates(const PlannerInput& input, const ReferenceLine& reference_line, const PlannerConfig& config,
                        const vehicle::VehicleParams& vehicle, PlannerResult& result) {
  result.candidates = generate(input, config);
  const auto first_braking = std::find_if(result.candidates.begin(), result.candidates.end(),
                                          [](const Candidate& c) { return c.kind == CandidateKind::kBraking; });
  const double beta_limit =
      std::abs(std::atan(config.side_slip_coefficient * vehicle.friction_mu * vehicle::kGravity_mps2));
  const double theta0 = reference_line.evaluate(input.origin_arc_length_m + input.av.s_m).heading_rad +
                        std::atan2(input.av.vd_mps, std::max(input.av.vs_mps, 0.0));
  for (Candidate& c : result.candidates) {
    evaluate_kinematics(c, input, reference_line, vehicle, beta_limit, theta0);
  }
  return static_cast<int>(first_braking - result.candidates.begin());
}

// Steps 3–4: the distance constraint and the safety indicator against every HDV's prediction (side slip and
// the other indicators were evaluated with the candidates), with the rejection counts.
void check_distances(const PlannerInput& input, const PlannerConfig& config, const vehicle::VehicleParams& vehicle,
                     PlannerResult& result) {
  std::vector<std::vector<uq::PreparedEllipse>> shapes(input.hdvs.size());
  if (config.use_uncertainty) {
    for (std::size_t h = 0; h < input.hdvs.size(); ++h) {
      for (const StepUncertainty& u : result.predictions[h].step_uncertainty) {
        shapes[h].emplace_back(uq::ellipse_from_uncertainty(u, {0.0, 0.0}));
      }
    }
  }
  for (int i = 0; i < static_cast<int>(result.candidates.size()); ++i) {
    Candidate& c = result.candidates[i];
    if (result.predictions.empty()) {
      c.min_distance_margin_m = std::numeric_limits<double>::infinity();
    } else {
      evaluate_safety(c, i, input, result.predictions, shapes, config, vehicle);
    }
    ++result.rejection_counts[static_cast<int>(c.rejection)];
  }
}

// The feasible regular candidates TOPSIS ranks: all of them, or with lane_change_priority the feasible lane
// changes that start earliest when there are any. (A delayed start is the fallback for when starting now is
// not feasible: its safety cost, summed over the prediction horizon only, is otherwise lower just for entering
// the target lane later, and a receding-horizon planner would postpone forever.)
std::vector<int> ranked_set(const PlannerResult& result, int braking, const PlannerConfig& config) {
  std::vector<int> feasible;
  for (int i = 0; i < braking; ++i) {
    if (result.candidates[i].feasible()) {
      feasible.push_back(i);
    }
  }
  if (!config.lane_change_priority) {
    return feasible;
  }
  std::vector<int> changes;
  std::copy_if(feasible.begin(), feasible.end(), std::back_inserter(changes),
               [&](int i) { return result.candidates[i].kind == CandidateKind::kLaneChange; });
  if (changes.empty()) {
    return feasible;
  }
  double earliest = std::numeric_limits<double>::infinity();
  for (int i : changes) {
    earliest = std::min(earliest, result.candidates[i].start_delay_s);
  }
  std::vector<int> out;
  std::copy_if(changes.begin(), changes.end(), std::back_inserter(out),
               [&](int i) { return result.candidates[i].start_delay_s <= earliest + 1e-9; });
  return out;
}

// Step 5: TOPSIS over the ranked set, or the braking candidate with the most room when none is feasible.
void choose(const PlannerInput& input, int braking, const PlannerConfig& config, PlannerResult& result) {
  for (int i = 0; i < braking; ++i) {
    result.feasible_count += result.candidates[i].feasible() ? 1 : 0;
  }
  const std::vector<int> ranked = ranked_set(result, braking, config);
  if (ranked.empty()) {
    result.status = PlannerStatus::kFallbackBraking;
    result.message += (result.message.empty() ? "" : "; ") + std::string("no feasible candidate; braking");
    result.chosen = choose_braking(result.candidates, braking, input, config);
    return;
  }
  std::vector<std::vector<double>> matrix;
  for (int i : ranked) {
    const Candidate& c = result.candidates[i];
    const double safety = c.indicators.safety < config.safety_negligible ? 0.0 : c.indicators.safety;
    matrix.push_back({safety, c.indicators.stability, c.indicators.comfort, c.indicators.efficiency});
  }
  const TopsisResult ranking =
      topsis(matrix, {config.weight_safety, config.weight_stability, config.weight_comfort, config.weight_efficiency},
             {CriterionKind::kCost, CriterionKind::kCost, CriterionKind::kCost, CriterionKind::kCost});
  for (std::size_t j = 0; j < ranked.size(); ++j) {
    result.candidates[ranked[j]].closeness = ranking.closeness[j];
  }
  result.chosen = ranked[ranking.best];
  // A plan made with a stand-in prediction for some HDV is not a plain "ok".
  result.status = result.prediction_fallbacks > 0 ? PlannerStatus::kPredictionFallback : PlannerStatus::kOk;
}

}  // namespace

PlannerResult plan_cycle(const PlannerInput& input, const PlannerPredictors& predictors,
                         const ReferenceLine& reference_line, const PlannerConfig& config,
                         const vehicle::VehicleParams& vehicle) {
  std::string why;
  if (!input_valid(input, why)) {
    return braking_for_invalid_input(input, why, reference_line, config);
  }
  PlannerResult result;
  // 1. Candidates (the braking ones last, the current lane's first among them).
  const int braking = generate_candidates(input, reference_line, config, vehicle, result);
  // 2. Predictions: all interactive HDVs in one batched call, the others by the fallback.
  std::vector<PlanPath> plans;
  plans.reserve(result.candidates.size());
  for (const Candidate& c : result.candidates) {
    plans.push_back(c.path);
  }
  if (!predict_all(input, plans, predictors, config.use_uncertainty, result, why)) {
    result.message += (result.message.empty() ? "" : "; ") + why;
    for (Candidate& c : result.candidates) {
      c.rejection = RejectionReason::kNoPrediction;
    }
    result.rejection_counts[static_cast<int>(RejectionReason::kNoPrediction)] =
        static_cast<int>(result.candidates.size());
    result.status = PlannerStatus::kPredictionFailed;
    result.chosen = braking;
    result.reference = world_reference(result.candidates[braking], input, reference_line, config);
    return result;
  }
  // 3–4. Distance constraint and safety indicator.
  check_distances(input, config, vehicle, result);
  // 5. TOPSIS (or the braking fallback).
  choose(input, braking, config, result);
  // 6. World-frame reference for the MPC.
  result.reference = world_reference(result.candidates[result.chosen], input, reference_line, config);
  return result;
}

void load(config::Section section, PlannerConfig& c) {
  using config::Range;
  section.read("lane_change_times_s", c.lane_change_times_s, Range::positive());
  section.read("target_speed_offsets_mps", c.target_speed_offsets_mps, Range::closed(-50.0, 50.0));
  section.read("start_delays_s", c.start_delays_s, Range::closed(0.0, 5.0));
  section.read("max_accel_mps2", c.max_accel_mps2, Range::positive());
  section.read("max_jerk_mps3", c.max_jerk_mps3, Range::positive());
  section.read("braking_decel_mps2", c.braking_decel_mps2, Range::positive());
  section.read("braking_jerk_mps3", c.braking_jerk_mps3, Range::positive());
  section.read("braking_lateral_share", c.braking_lateral_share, Range{0.0, 1.0, true, false});
  section.read("braking_min_lateral_s", c.braking_min_lateral_s, Range::positive());
  section.read("braking_switch_margin_m", c.braking_switch_margin_m, Range::non_negative());
  section.read("braking_max_escape_heading_rad", c.braking_max_escape_heading_rad, Range{0.0, 1.5, true, false});
  section.read("lateral_start_speed_mps", c.lateral_start_speed_mps, Range::non_negative());
  section.read("reference_step_s", c.reference_step_s, Range{0.0, kPredictorStep_s, true, false});
  section.read("side_slip_coefficient", c.side_slip_coefficient, Range::positive());
  section.read("safe_distance_m", c.safe_distance_m, Range::non_negative());
  section.read("use_uncertainty", c.use_uncertainty);
  section.read("region_horizon_s", c.region_horizon_s, Range::closed(0.0, kHorizonPoints * kPredictorStep_s));
  section.read("zeta_longitudinal_1pm2", c.zeta_longitudinal_1pm2, Range::non_negative());
  section.read("zeta_lateral_1pm2", c.zeta_lateral_1pm2, Range::non_negative());
  section.read("weight_safety", c.weight_safety, Range::non_negative());
  section.read("weight_stability", c.weight_stability, Range::non_negative());
  section.read("weight_comfort", c.weight_comfort, Range::non_negative());
  section.read("weight_efficiency", c.weight_efficiency, Range::non_negative());
  section.read("safety_negligible", c.safety_negligible, Range::non_negative());
  section.read("lane_change_priority", c.lane_change_priority);
  if (c.lane_change_times_s.empty()) {
    section.error("lane_change_times_s", "a non-empty list of durations");
  }
  if (c.target_speed_offsets_mps.empty()) {
    section.error("target_speed_offsets_mps", "a non-empty list of speed offsets");
  }
  if (c.start_delays_s.empty()) {
    section.error("start_delays_s", "a non-empty list of delays (use [0.0] for none)");
  }
  const double ratio = kPredictorStep_s / c.reference_step_s;
  if (c.reference_step_s > 0.0 && std::abs(ratio - std::round(ratio)) > 1e-9) {
    section.error("reference_step_s", "a step that divides the predictor step 0.2 s (e.g. 0.1, 0.05)");
  }
  if (c.weight_safety + c.weight_stability + c.weight_comfort + c.weight_efficiency <= 0.0) {
    section.error("weight_safety", "at least one positive TOPSIS weight");
  }
}

}  // namespace iaplan::plan
