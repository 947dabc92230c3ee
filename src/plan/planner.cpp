#include "iaplan/plan/planner.hpp"

#include "braking.hpp"
#include "candidate.hpp"
#include "evaluation.hpp"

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

using detail::choose_braking;
using detail::evaluate_kinematics;
using detail::evaluate_safety;
using detail::generate_candidate_set;
using detail::make_candidate;
using detail::path_curvature_1pm;

constexpr double kHorizon_s = kHorizonPoints * kPredictorStep_s;

bool finite(const RoadState& s) {
  return std::isfinite(s.s_m) && std::isfinite(s.d_m) && std::isfinite(s.vs_mps) && std::isfinite(s.vd_mps);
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
  result.candidates = generate_candidate_set(input, config);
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
void choose(const PlannerInput& input, int braking, const PlannerConfig& config, double av_length_m,
            PlannerResult& result) {
  for (int i = 0; i < braking; ++i) {
    result.feasible_count += result.candidates[i].feasible() ? 1 : 0;
  }
  const std::vector<int> ranked = ranked_set(result, braking, config);
  if (ranked.empty()) {
    result.status = PlannerStatus::kFallbackBraking;
    result.message += (result.message.empty() ? "" : "; ") + std::string("no feasible candidate; braking");
    result.chosen = choose_braking(result.candidates, braking, input, config, av_length_m);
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
  choose(input, braking, config, vehicle.length_m, result);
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
  section.read("braking_quick_lateral_share", c.braking_quick_lateral_share, Range{0.0, 1.0, false, true});
  section.read("braking_quick_min_lateral_s", c.braking_quick_min_lateral_s, Range::positive());
  section.read("braking_switch_margin_m", c.braking_switch_margin_m, Range::non_negative());
  section.read("braking_max_escape_heading_rad", c.braking_max_escape_heading_rad, Range{0.0, 1.5, true, false});
  section.read("braking_escape_follower_decel_mps2", c.braking_escape_follower_decel_mps2, Range::non_negative());
  section.read("braking_escape_reaction_s", c.braking_escape_reaction_s, Range::non_negative());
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
