#include "iaplan/pipeline/pipeline_policy.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/config/reader.hpp"

#include <algorithm>
#include <cmath>

namespace iaplan::pipeline {
namespace {

constexpr double kTimeEps_s = 1e-6;
// A lane counts as ending when it is gone this far ahead: the larger of a distance and the planning horizon
// at the current speed.
constexpr double kLaneEndLookahead_m = 60.0;
constexpr double kLaneEndLookahead_s = kHorizonPoints * kPredictorStep_s;

// Position on the world-frame reference at time t [s] after the plan (linear between samples).
Point2 reference_at(const std::vector<plan::ReferencePoint>& ref, double t) {
  if (ref.empty()) {
    return {};
  }
  if (t <= ref.front().t_s) {
    return {ref.front().x_m, ref.front().y_m};
  }
  for (std::size_t i = 1; i < ref.size(); ++i) {
    if (ref[i].t_s >= t) {
      const double w = (t - ref[i - 1].t_s) / (ref[i].t_s - ref[i - 1].t_s);
      return {ref[i - 1].x_m + w * (ref[i].x_m - ref[i - 1].x_m), ref[i - 1].y_m + w * (ref[i].y_m - ref[i - 1].y_m)};
    }
  }
  return {ref.back().x_m, ref.back().y_m};
}

}  // namespace

PipelinePolicy::PipelinePolicy(const PipelineConfig& config, const plan::PlannerConfig& planner,
                               const control::MpcConfig& mpc, const vehicle::VehicleParams& vehicle,
                               std::shared_ptr<const HdvPredictor> interactive,
                               std::shared_ptr<const HdvPredictor> fallback)
    : config_(config),
      planner_config_(planner),
      vehicle_(vehicle),
      interactive_(std::move(interactive)),
      fallback_(std::move(fallback)),
      mpc_(mpc, vehicle) {
  if (planner_config_.use_uncertainty) {
    for (const auto* p : {interactive_.get(), fallback_.get()}) {
      if (!p->has_uncertainty()) {
        throw InputError("planner.use_uncertainty is true but predictor '" + p->name() +
                         "' has no error regions: give its calibration file in predictors: (iaplan calibrate "
                         "writes one), or set planner.use_uncertainty: false");
      }
    }
  }
}

void PipelinePolicy::reset() {
  mpc_.reset();
  stats_ = PipelineStatistics{};
  plan_ = plan::PlannerResult{};
  have_plan_ = false;
  plan_time_s_ = 0.0;
  pending_.clear();
  last_replan_s_ = 0.0;
  manoeuvre_ = false;
  desired_speed_mps_ = -1.0;
}

plan::PlannerInput PipelinePolicy::planner_input(const sim::AvObservation& obs) const {
  const RoadGeometry& road = *obs.road;
  plan::PlannerInput in;
  const RoadState& now = obs.scene.av_history[kHistoryPoints - 1];
  // The planner's s is arc length on the reference line: at offset d on a curve the AV covers it at
  // v cos(Δθ) / (1 − κ d), not at the velocity component along the road that the predictor frame records
  // (without this, every replan on a curve started 1 % off in speed and ~3 cm off in position at 0.1 s).
  const double line_scale = 1.0 - road.reference.curvature_1pm(obs.av_frenet.s_m) * now.d_m;
  in.av = {0.0, now.d_m, now.vs_mps / std::max(line_scale, 0.1), now.vd_mps};
  // Accelerations from the plan being tracked (continuity of the reference); measured states otherwise.
  if (have_plan_) {
    const plan::CandidateState planned = plan::sample(plan_.candidates[plan_.chosen], obs.time_s - plan_time_s_);
    in.av_accel_s_mps2 = planned.as_mps2;
    in.av_accel_d_mps2 = planned.ad_mps2;
  }
  // The lanes where the AV is (the layout may change along the route; indices are SUMO's there).
  const double s_m = obs.av_frenet.s_m;
  const auto& lanes = road.lanes_at(s_m);
  const int lane = std::clamp(obs.av_lane >= 0 ? obs.av_lane : road.nearest_lane(s_m, obs.av_frenet.d_m), 0,
                              static_cast<int>(lanes.size()) - 1);
  in.current_lane_centre_d_m = lanes[static_cast<std::size_t>(lane)].centre_d_m;
  if (obs.lane_change_requested && obs.target_lane >= 0 && obs.target_lane < static_cast<int>(lanes.size()) &&
      obs.target_lane != lane) {
    const int next = lane + (obs.target_lane > lane ? 1 : -1);
    in.target_lane_centres_d_m = {lanes[static_cast<std::size_t>(next)].centre_d_m};
  }
  // A lane that ends ahead: the lanes beside it that go on are targets too (a forced merge), so that the
  // planner can leave it before its end (candidates that run off the road are rejected).
  const double lookahead_m = std::max(kLaneEndLookahead_m, obs.av.vx_mps * kLaneEndLookahead_s);
  if (road.lane_at(s_m + lookahead_m, lanes[static_cast<std::size_t>(lane)].centre_d_m) < 0) {
    for (int side : {lane + 1, lane - 1}) {
      if (side < 0 || side >= static_cast<int>(lanes.size())) {
        continue;
      }
      const double centre = lanes[static_cast<std::size_t>(side)].centre_d_m;
      const bool listed = std::any_of(in.target_lane_centres_d_m.begin(), in.target_lane_centres_d_m.end(),
                                      [centre](double d) { return std::abs(d - centre) < 1e-6; });
      if (!listed && road.lane_at(s_m + lookahead_m, centre) >= 0) {
        in.target_lane_centres_d_m.push_back(centre);
      }
    }
  }
  in.road = &road;
  // The braking fallback may also move into the lanes on either side (e.g. back into the lane it is leaving).
  for (int side : {lane - 1, lane + 1}) {
    if (side >= 0 && side < static_cast<int>(lanes.size())) {
      in.escape_lane_centres_d_m.push_back(lanes[static_cast<std::size_t>(side)].centre_d_m);
    }
  }
  in.speed_limit_mps = lanes[static_cast<std::size_t>(lane)].speed_limit_mps;
  in.desired_speed_mps = std::clamp(desired_speed_mps_ + obs.speed_change_mps, 0.0, in.speed_limit_mps);
  in.origin_arc_length_m = obs.av_frenet.s_m;
  if (manoeuvre_) {
    in.manoeuvre_target_d_m = manoeuvre_target_d_m_;
    in.manoeuvre_time_s = std::max(config_.min_manoeuvre_time_s, manoeuvre_end_s_ - obs.time_s);
  }
  for (std::size_t i = 0; i < obs.others.size(); ++i) {
    const sim::OtherVehicle& other = obs.others[i];
    const double ds = std::abs(other.frenet.s_m - obs.av_frenet.s_m);
    if (ds > config_.perception_range_m) {
      ++in.hdvs_beyond_perception;
      continue;
    }
    plan::HdvInput h;
    h.scene = obs.other_scenes[i];
    h.length_m = other.length_m;
    h.width_m = other.width_m;
    h.interactive = ds <= config_.interaction_range_m;
    h.id = other.id;
    in.hdvs.push_back(std::move(h));
  }
  return in;
}

void PipelinePolicy::replan(const sim::AvObservation& obs, sim::AvDiagnostics& d) {
  const plan::PlannerInput in = planner_input(obs);
  Pending next;
  next.plan = plan::plan_cycle(in, plan::PlannerPredictors{*interactive_, *fallback_}, obs.road->reference,
                               planner_config_, vehicle_);
  next.planned_s = obs.time_s;
  next.active_s = have_plan_ ? obs.time_s + config_.plan_latency_steps * obs.step_s : obs.time_s;
  pending_.push_back(std::move(next));
  last_replan_s_ = obs.time_s;
  ++stats_.replans;
  const plan::PlannerResult& planned = pending_.back().plan;
  // Track the lateral manoeuvre the chosen candidate starts or continues (none while it holds the lane at
  // rest, or after a delay that has not begun yet).
  const plan::Candidate& chosen = planned.candidates[planned.chosen];
  const bool moving = std::abs(chosen.target_d_m - in.av.d_m) > 0.05 || std::abs(in.av.vd_mps) > 0.05;
  // Braking counts: its return to the lane centre keeps its end time too, rather than restarting (and never
  // ending) at every replan.
  if (!moving || chosen.start_delay_s > 0.0) {
    manoeuvre_ = manoeuvre_ && moving && std::abs(chosen.target_d_m - manoeuvre_target_d_m_) < 1e-6;
  } else if (!manoeuvre_ || std::abs(chosen.target_d_m - manoeuvre_target_d_m_) > 1e-6) {
    manoeuvre_ = true;
    manoeuvre_target_d_m_ = chosen.target_d_m;
    manoeuvre_end_s_ = obs.time_s + chosen.lateral_time_s;
  }
  const bool fallback = plan::is_braking(planned.status);
  stats_.planner_fallbacks += fallback ? 1 : 0;
  stats_.prediction_fallbacks += planned.prediction_fallbacks;
  d.replanned = true;
  d.prediction_fallbacks = planned.prediction_fallbacks;
  d.hdvs_beyond_perception = in.hdvs_beyond_perception;

  log_predictions(in, planned, d);
}

void PipelinePolicy::log_predictions(const plan::PlannerInput& in, const plan::PlannerResult& planned,
                                     sim::AvDiagnostics& d) const {
  // The predictions for the chosen plan of the HDV nearest to the AV now (figures), or of every interactive
  // HDV (closed-loop calibration and coverage).
  const bool all = config_.log_predictions == "interactive";
  int nearest = -1;
  double best = 1e18;
  for (std::size_t h = 0; h < in.hdvs.size(); ++h) {
    const RoadState& hdv = in.hdvs[h].scene.hdv_history[kHistoryPoints - 1];
    const double dist = std::hypot(hdv.s_m, hdv.d_m - in.av.d_m);
    if (dist < best) {
      best = dist;
      nearest = static_cast<int>(h);
    }
  }
  for (std::size_t h = 0; h < in.hdvs.size(); ++h) {
    const bool wanted = all ? in.hdvs[h].interactive : static_cast<int>(h) == nearest;
    if (!wanted || planned.predictions.size() != in.hdvs.size() ||
        planned.predictions[h].hdv.size() != planned.candidates.size()) {
      continue;
    }
    PredictionRecord record;
    record.hdv_id = in.hdvs[h].id;
    record.origin_s_m = in.origin_arc_length_m;
    record.predictor = planned.prediction_source[h];
    record.predicted = planned.predictions[h].hdv[planned.chosen];
    record.regions = planned.predictions[h].step_uncertainty;
    d.predictions.push_back(std::move(record));
  }
}

sim::AvCommand PipelinePolicy::step(const sim::AvObservation& obs) {
  ++stats_.steps;
  sim::AvCommand cmd;
  sim::AvDiagnostics& d = cmd.diagnostics;
  if (desired_speed_mps_ < 0.0) {
    desired_speed_mps_ = config_.desired_speed_factor * std::max(obs.av.vx_mps, 0.0);
  }
  // 1. Plan every replan_period_s; a plan takes effect after its modelled latency.
  if (!have_plan_ || obs.time_s - last_replan_s_ >= config_.replan_period_s - kTimeEps_s) {
    replan(obs, d);
  }
  while (!pending_.empty() && obs.time_s >= pending_.front().active_s - kTimeEps_s) {
    plan_ = std::move(pending_.front().plan);
    plan_time_s_ = pending_.front().planned_s;
    have_plan_ = true;
    pending_.pop_front();
  }
  // 2. Track the plan with the MPC.
  const double elapsed = obs.time_s - plan_time_s_;
  std::vector<control::ReferenceSample> reference;
  reference.reserve(plan_.reference.size());
  for (const plan::ReferencePoint& r : plan_.reference) {
    reference.push_back({r.t_s - elapsed, r.x_m, r.y_m, r.speed_mps, r.heading_rad});
  }
  const control::MpcResult mpc = mpc_.solve(obs.av, reference);
  cmd.input = mpc.command;
  stats_.mpc_fallbacks += mpc.ok() ? 0 : 1;

  // 3. What the log records.
  const Point2 target = reference_at(plan_.reference, elapsed);
  d.tracking_error_m = std::hypot(obs.av.x_m - target.x_m, obs.av.y_m - target.y_m);
  d.selected_candidate = plan_.chosen;
  d.feasible_candidates = plan_.feasible_count;
  d.candidates = static_cast<int>(plan_.candidates.size());
  d.closeness = plan_.candidates[plan_.chosen].closeness;
  const auto rejected = [this](plan::RejectionReason why) { return plan_.rejection_counts[static_cast<int>(why)]; };
  d.rejections.side_slip = rejected(plan::RejectionReason::kSideSlip);
  d.rejections.off_road = rejected(plan::RejectionReason::kOffRoad);
  d.rejections.safety_distance = rejected(plan::RejectionReason::kSafetyDistance);
  d.rejections.no_prediction = rejected(plan::RejectionReason::kNoPrediction);
  d.planner_status = plan::to_string(plan_.status);
  d.mpc_status = control::to_string(mpc.status);
  d.solve_time_s = mpc.solve_time_s;
  d.mpc_iterations = mpc.iterations;
  d.mpc_unchecked_constraints = mpc.unchecked_constraints;
  d.planner_fallback = plan::is_braking(plan_.status);
  d.mpc_fallback = !mpc.ok();
  d.fallback = d.planner_fallback || d.mpc_fallback;
  return cmd;
}

}  // namespace iaplan::pipeline
