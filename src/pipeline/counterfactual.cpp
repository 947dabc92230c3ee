#include "iaplan/pipeline/counterfactual.hpp"

#include "iaplan/plan/constant_velocity_predictor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>

namespace iaplan::pipeline {
namespace {

constexpr double kHorizon_s = kHorizonPoints * kPredictorStep_s;

long step_of(double time_s, double step_s) { return std::lround(time_s / step_s); }

/// Steps of the 0.2 s predictor grid per simulation step (2 at SUMO's 0.1 s).
long predictor_stride(double step_s) { return std::max(1L, std::lround(kPredictorStep_s / step_s)); }

// Watches every observation of a run and keeps what the outcome reports about the window t_b … t_b + 5 s.
class WindowObserver {
 public:
  WindowObserver(long branch_step, double step_s) : branch_step_(branch_step), step_s_(step_s) {}

  void observe(const sim::AvObservation& obs) {
    const long n = step_of(obs.time_s, step_s_) - branch_step_;
    if (n < 0 || n > predictor_stride(step_s_) * kHorizonPoints) {
      return;
    }
    const sim::OtherVehicle* target = nullptr;
    for (const sim::OtherVehicle& o : obs.others) {
      target = o.is_target ? &o : target;
    }
    if (target == nullptr) {
      return;
    }
    const int lane = obs.road->lane_at(target->frenet.s_m, target->frenet.d_m);
    if (n == 0) {
      at_branch_ = true;
      scene_ = obs.scene;
      origin_s_m_ = obs.av_frenet.s_m;
      av_ = obs.av;
      lane_at_branch_ = lane;
    }
    if (!at_branch_) {
      return;
    }
    lane_at_end_ = lane;
    min_speed_ = std::min(min_speed_, target->speed_mps);
    max_decel_ = std::max(max_decel_, -target->accel_mps2);
    speed_sum_ += target->speed_mps;
    ++speed_count_;
    min_distance_ = std::min(min_distance_, std::hypot(obs.av.x_m - target->x_m, obs.av.y_m - target->y_m));
    const long stride = predictor_stride(step_s_);
    if (n > 0 && n % stride == 0) {
      const auto k = static_cast<std::size_t>(n / stride - 1);
      target_[k] = {target->frenet.s_m - origin_s_m_, target->frenet.d_m};
      av_future_[k] = {obs.av_frenet.s_m - origin_s_m_, obs.av_frenet.d_m};
      seen_[k] = true;
    }
  }

  /// Fills the window fields of `out`; false (with the reason) when the window is incomplete.
  bool finish(BranchOutcome& out) const {
    if (!at_branch_) {
      out.reason = "the target was not observed at the branching instant";
      return false;
    }
    out.scene = scene_;
    out.origin_s_m = origin_s_m_;
    out.av_at_branch = av_;
    out.target_future = target_;
    out.av_future = av_future_;
    out.target_min_speed_mps = min_speed_;
    out.target_max_decel_mps2 = std::max(0.0, max_decel_);
    out.target_mean_speed_mps = speed_count_ > 0 ? speed_sum_ / speed_count_ : 0.0;
    out.target_changed_lane = lane_at_end_ != lane_at_branch_;
    out.min_centre_distance_m = min_distance_;
    if (!std::all_of(seen_.begin(), seen_.end(), [](bool b) { return b; })) {
      out.reason = "the run ended before the 5 s horizon after the branching instant";
      return false;
    }
    return true;
  }

 private:
  long branch_step_;
  double step_s_;
  bool at_branch_ = false;
  PredictionScene scene_;
  double origin_s_m_ = 0.0;
  vehicle::State av_;
  int lane_at_branch_ = -1;
  int lane_at_end_ = -1;
  double min_speed_ = std::numeric_limits<double>::infinity();
  double max_decel_ = 0.0;
  double speed_sum_ = 0.0;
  int speed_count_ = 0;
  double min_distance_ = std::numeric_limits<double>::infinity();
  PredictedPath target_{};
  PlanPath av_future_{};
  std::array<bool, kHorizonPoints> seen_{};
};

// Step 1: the config's policy drives; its commands are recorded.
class RecordingPolicy final : public sim::AvPolicy {
 public:
  RecordingPolicy(sim::AvPolicy& inner, CommandLog& log, WindowObserver& window, double step_s)
      : inner_(inner), log_(log), window_(window), step_s_(step_s) {}
  void reset() override {
    inner_.reset();
    log_.clear();
  }
  sim::AvCommand step(const sim::AvObservation& obs) override {
    window_.observe(obs);
    sim::AvCommand cmd = inner_.step(obs);
    log_[step_of(obs.time_s, step_s_)] = cmd.input;
    return cmd;
  }

 private:
  sim::AvPolicy& inner_;
  CommandLog& log_;
  WindowObserver& window_;
  double step_s_;
};

// Follows a candidate from t_b on: acceleration feedforward with PD on arc length and speed; a course
// command from the planned lateral velocity and the offset error, yaw-rate feedforward from the planned
// path's curvature, and the steady-state steering for that yaw rate (understeer included).
vehicle::Input track(const plan::Candidate& c, double tau_s, double origin_s_m, const sim::AvObservation& obs,
                     const PlanTrackerGains& g, const vehicle::VehicleParams& p) {
  const RoadGeometry& road = *obs.road;
  const plan::CandidateState ref = plan::sample(c, tau_s);
  const double s = obs.av_frenet.s_m - origin_s_m;
  const double d = obs.av_frenet.d_m;
  const double road_heading = road.reference.heading_rad(obs.av_frenet.s_m);
  const double course = obs.av.yaw_rad + std::atan2(obs.av.vy_mps, std::max(obs.av.vx_mps, 0.1));
  const double rel_course = std::remainder(course - road_heading, 2.0 * M_PI);
  const double speed = std::hypot(obs.av.vx_mps, obs.av.vy_mps);
  const double speed_s = speed * std::cos(rel_course);

  vehicle::Input u;
  u.ax_mps2 = ref.as_mps2 + g.speed_1ps * (ref.vs_mps - speed_s) + g.position_1ps2 * (ref.s_m - s);
  u.ax_mps2 = std::clamp(u.ax_mps2, p.min_accel_mps2, p.max_accel_mps2);

  const double v = std::max(speed, 1.0);
  const double vs_ref = std::max(ref.vs_mps, 1.0);
  const double vd_cmd = ref.vd_mps + g.lateral_1ps * (ref.d_m - d);
  const double course_cmd = std::atan2(vd_cmd, vs_ref);
  const double v_ref2 = vs_ref * vs_ref + ref.vd_mps * ref.vd_mps;
  const double path_curvature = road.reference.curvature_1pm(obs.av_frenet.s_m) +
                                (vs_ref * ref.ad_mps2 - ref.vd_mps * ref.as_mps2) / (v_ref2 * std::sqrt(v_ref2));
  const double yaw_rate_cmd = v * path_curvature + g.heading_1ps * std::remainder(course_cmd - rel_course, 2.0 * M_PI);
  const double steer =
      yaw_rate_cmd / v * vehicle::wheelbase_m(p) * (1.0 + vehicle::understeer_gradient_s2pm2(p) * v * v);
  u.steer_rad = std::clamp(steer, -p.max_steer_rad, p.max_steer_rad);
  return u;
}

// Step 3: the recorded commands up to t_b, then the plan.
class ReplayPolicy final : public sim::AvPolicy {
 public:
  ReplayPolicy(const CommandLog& log, const BranchPlan& plan, long branch_step, double step_s, WindowObserver& window,
               const CounterfactualOptions& options, const vehicle::VehicleParams& vehicle)
      : log_(log),
        plan_(plan),
        branch_step_(branch_step),
        step_s_(step_s),
        window_(window),
        options_(options),
        vehicle_(vehicle) {}
  void reset() override {
    missing_step_ = -1;
    origin_s_m_ = 0.0;
    tracking_sq_sum_ = 0.0;
    tracking_count_ = 0;
  }
  sim::AvCommand step(const sim::AvObservation& obs) override {
    window_.observe(obs);
    const long n = step_of(obs.time_s, step_s_);
    sim::AvCommand cmd;
    if (n == branch_step_) {
      origin_s_m_ = obs.av_frenet.s_m;
    }
    if (n >= branch_step_ && plan_.candidate) {
      const double tau = (n - branch_step_) * step_s_;
      const long stride = predictor_stride(step_s_);
      if (n > branch_step_ && (n - branch_step_) % stride == 0 && (n - branch_step_) / stride <= kHorizonPoints) {
        const plan::CandidateState ref = plan::sample(*plan_.candidate, tau);
        const double es = obs.av_frenet.s_m - origin_s_m_ - ref.s_m;
        const double ed = obs.av_frenet.d_m - ref.d_m;
        tracking_sq_sum_ += es * es + ed * ed;
        ++tracking_count_;
      }
      cmd.input = track(*plan_.candidate, tau, origin_s_m_, obs, options_.tracker, vehicle_);
      cmd.diagnostics.mpc_status = "counterfactual_plan";
      return cmd;
    }
    const auto it = log_.find(n);
    if (it == log_.end()) {
      missing_step_ = missing_step_ < 0 ? n : missing_step_;
    } else {
      cmd.input = it->second;
    }
    cmd.diagnostics.mpc_status = "counterfactual_replay";
    return cmd;
  }
  long missing_step() const { return missing_step_; }
  double tracking_rms_m() const { return tracking_count_ > 0 ? std::sqrt(tracking_sq_sum_ / tracking_count_) : 0.0; }

 private:
  const CommandLog& log_;
  const BranchPlan& plan_;
  long branch_step_;
  double step_s_;
  WindowObserver& window_;
  const CounterfactualOptions& options_;
  const vehicle::VehicleParams& vehicle_;
  long missing_step_ = -1;
  double origin_s_m_ = 0.0;
  double tracking_sq_sum_ = 0.0;
  int tracking_count_ = 0;
};

bool involves_av_after(const sim::EpisodeResult& r, double t_s) {
  return std::any_of(r.collisions.begin(), r.collisions.end(), [&](const sim::CollisionEvent& c) {
    return c.time_s >= t_s - 1e-9 && (c.first == kEgoId || c.second == kEgoId);
  });
}

void finish_outcome(BranchOutcome& out, const WindowObserver& window, double t_branch_s) {
  if (out.episode.status != sim::EpisodeStatus::kOk) {
    out.ok = false;
    out.reason = "episode failed: " + out.episode.reason;
    return;
  }
  out.ok = window.finish(out);
  out.collision = involves_av_after(out.episode, t_branch_s);
}

bool same_state(const vehicle::State& a, const vehicle::State& b) {
  return a.x_m == b.x_m && a.y_m == b.y_m && a.vx_mps == b.vx_mps && a.vy_mps == b.vy_mps && a.yaw_rad == b.yaw_rad &&
         a.yaw_rate_radps == b.yaw_rate_radps;
}

std::string format_offset(double offset_mps) {
  char text[32];
  std::snprintf(text, sizeof text, "%+g", offset_mps);
  return text;
}

}  // namespace

double branch_time_s(const sim::SimConfig& config, int index, const CounterfactualOptions& options) {
  const sim::EpisodeSpec spec = sim::sample_episode(config, sim::load_road(config), index);
  const double dt = config.scenario.step_length_s;
  const double t = spec.ego_trigger_s + options.branch_delay_s;
  return std::max(1L, static_cast<long>(std::ceil(t / dt - 1e-9))) * dt;
}

BranchOutcome run_reference(const sim::SimConfig& config, int index, sim::AvPolicy* policy, double t_branch_s,
                            CommandLog& commands) {
  const double dt = config.scenario.step_length_s;
  sim::ScriptedLaneChangePolicy scripted(config.scripted_policy, config.vehicle);
  WindowObserver window(step_of(t_branch_s, dt), dt);
  RecordingPolicy recorder(policy != nullptr ? *policy : scripted, commands, window, dt);
  BranchOutcome out;
  out.episode = sim::run_episode(config, index, &recorder);
  finish_outcome(out, window, t_branch_s);
  return out;
}

BranchOutcome run_branch(const sim::SimConfig& config, int index, const CommandLog& commands, double t_branch_s,
                         const BranchPlan& plan, const vehicle::State& expected_at_branch,
                         const CounterfactualOptions& options) {
  const double dt = config.scenario.step_length_s;
  sim::SimConfig cut = config;
  cut.scenario.duration_s = t_branch_s + kHorizon_s + dt;  // the last observation is at t_b + 5 s
  const long branch_step = step_of(t_branch_s, dt);
  WindowObserver window(branch_step, dt);
  ReplayPolicy replay(commands, plan, branch_step, dt, window, options, config.vehicle);
  BranchOutcome out;
  out.episode = sim::run_episode(cut, index, &replay);
  finish_outcome(out, window, t_branch_s);
  out.av_tracking_rms_m = replay.tracking_rms_m();
  if (out.ok && replay.missing_step() >= 0) {
    out.ok = false;
    out.reason = "no recorded command for step " + std::to_string(replay.missing_step());
  }
  if (out.ok && !same_state(out.av_at_branch, expected_at_branch)) {
    out.ok = false;
    out.reason = "the replay diverged from the reference before the branching instant";
  }
  return out;
}

std::vector<BranchPlan> candidate_plans(const BranchOutcome& reference, const CommandLog& commands, double t_branch_s,
                                        double step_s, const plan::PlannerConfig& planner,
                                        const vehicle::VehicleParams& vehicle) {
  const RoadGeometry& road = reference.episode.road;
  const sim::EpisodeSpec& spec = reference.episode.spec;
  const RoadState& now = reference.scene.av_history[kHistoryPoints - 1];
  const double origin = reference.origin_s_m;
  plan::PlannerInput in;
  in.av = {0.0, now.d_m, now.vs_mps, now.vd_mps};
  const auto last = commands.find(step_of(t_branch_s, step_s) - 1);
  if (last != commands.end()) {
    in.av_accel_s_mps2 = last->second.ax_mps2;
  }
  const auto& lanes = road.lanes_at(origin);
  int lane = road.lane_at(origin, now.d_m);
  lane = std::clamp(lane >= 0 ? lane : road.nearest_lane(origin, now.d_m), 0, static_cast<int>(lanes.size()) - 1);
  in.current_lane_centre_d_m = lanes[static_cast<std::size_t>(lane)].centre_d_m;
  const double asked_d = road.lane(spec.ego_start_s_m, spec.ego_target_lane).centre_d_m;
  const int asked = road.nearest_lane(origin, asked_d);
  if (asked != lane) {
    const int next = lane + (asked > lane ? 1 : -1);  // between the two, so a lane of this stretch
    in.target_lane_centres_d_m = {lanes[static_cast<std::size_t>(next)].centre_d_m};
  }
  in.speed_limit_mps = lanes[static_cast<std::size_t>(lane)].speed_limit_mps;
  in.desired_speed_mps = std::clamp(now.vs_mps, 0.0, in.speed_limit_mps);
  in.origin_arc_length_m = origin;

  // The generator of the planning cycle (no HDVs: only the candidates and their paths are used).
  const plan::ConstantVelocityPredictor none;
  plan::PlannerConfig config = planner;
  config.use_uncertainty = false;
  // One braking per lane: the quick returns would add a second, near-identical braking into the target lane
  // (at the request the AV is at rest on its lane's centre), and keep the branch sets of earlier runs.
  config.braking_quick_lateral_share = 0.0;
  const plan::PlannerResult result = plan::plan_cycle(in, none, road.reference, config, vehicle);

  // The nominal offset of each target speed, in the generator's order (the clamped duplicates dropped).
  std::vector<double> offsets = planner.target_speed_offsets_mps;
  std::stable_sort(offsets.begin(), offsets.end(), [](double a, double b) {
    return std::abs(a) < std::abs(b) || (std::abs(a) == std::abs(b) && a < b);
  });
  std::vector<std::pair<double, double>> speed_offset;
  for (double o : offsets) {
    const double v = std::clamp(in.av.vs_mps + o, 0.0, in.speed_limit_mps);
    if (std::none_of(speed_offset.begin(), speed_offset.end(),
                     [v](const auto& so) { return std::abs(so.first - v) < 1e-9; })) {
      speed_offset.emplace_back(v, o);
    }
  }
  std::vector<BranchPlan> plans;
  for (const plan::Candidate& c : result.candidates) {
    BranchPlan p;
    p.kind = plan::to_string(c.kind);
    p.description = p.kind;
    if (c.kind != plan::CandidateKind::kBraking) {
      for (const auto& [v, o] : speed_offset) {
        if (std::abs(v - c.target_speed_mps) < 1e-9) {
          p.description += " dv" + format_offset(o);
        }
      }
    }
    if (c.kind == plan::CandidateKind::kBraking && std::abs(c.target_d_m - in.current_lane_centre_d_m) > 1e-6) {
      p.description += " into_target_lane";  // the planner's braking escape (docs/planning_control.md)
    }
    if (c.kind == plan::CandidateKind::kLaneChange) {
      char delay[32];
      std::snprintf(delay, sizeof delay, " delay%.1f", c.start_delay_s);
      p.description += delay;
    }
    p.candidate = c;
    plans.push_back(std::move(p));
  }
  return plans;
}

CounterfactualScene run_scene(const sim::SimConfig& config, int index, sim::AvPolicy* policy,
                              const plan::PlannerConfig& planner, const CounterfactualOptions& options,
                              bool keep_rows) {
  CounterfactualScene scene;
  scene.index = index;
  const double dt = config.scenario.step_length_s;
  scene.t_branch_s = branch_time_s(config, index, options);
  // Every run ends with the window; the ego's later decisions (EgoActionConfig) are drawn up to the
  // duration, so this only drops decisions after the window, which the plant AV of a branch ignores anyway.
  sim::SimConfig cut = config;
  cut.scenario.duration_s = scene.t_branch_s + kHorizon_s + dt;
  CommandLog commands;
  scene.reference = run_reference(cut, index, policy, scene.t_branch_s, commands);
  if (!scene.reference.ok) {
    scene.reason = "reference run: " + scene.reference.reason;
    return scene;
  }
  BranchPlan driven;
  driven.kind = "driven";
  driven.description = "driven (the config's policy)";
  scene.plans.push_back(driven);
  for (BranchPlan& p : candidate_plans(scene.reference, commands, scene.t_branch_s, dt, planner, config.vehicle)) {
    scene.plans.push_back(std::move(p));
  }
  for (const BranchPlan& p : scene.plans) {
    scene.branches.push_back(
        run_branch(cut, index, commands, scene.t_branch_s, p, scene.reference.av_at_branch, options));
  }
  // The replay of the driven motion must give the reference's future exactly (the premise of every branch).
  const BranchOutcome& replayed = scene.branches.front();
  bool same = replayed.ok;
  for (int k = 0; same && k < kHorizonPoints; ++k) {
    same = replayed.target_future[k].s_m == scene.reference.target_future[k].s_m &&
           replayed.target_future[k].d_m == scene.reference.target_future[k].d_m;
  }
  scene.ok = same;
  if (!same) {
    scene.reason = replayed.ok ? "the replay of the driven motion differs from the reference run"
                               : "replay of the driven motion: " + replayed.reason;
  }
  if (!keep_rows) {
    scene.reference.episode.rows.clear();
    for (BranchOutcome& b : scene.branches) {
      b.episode.rows.clear();
    }
  }
  return scene;
}

PathDistance path_distance(const PredictedPath& a, const PredictedPath& b) {
  PathDistance d;
  for (int k = 0; k < kHorizonPoints; ++k) {
    d.final_m = std::hypot(a[k].s_m - b[k].s_m, a[k].d_m - b[k].d_m);
    d.mean_m += d.final_m;
  }
  d.mean_m /= kHorizonPoints;
  return d;
}

ScenePrediction predict_scene(const CounterfactualScene& scene, const HdvPredictor& predictor) {
  std::vector<PlanPath> paths;
  for (std::size_t k = 0; k < scene.plans.size(); ++k) {
    paths.push_back(scene.plans[k].candidate ? scene.plans[k].candidate->path : scene.reference.av_future);
  }
  ScenePrediction out;
  const std::vector<PredictionResult> answers = predictor.predict_many({scene.reference.scene}, paths);
  if (answers.size() != 1 || !answers.front().ok()) {
    out.message =
        answers.empty() ? "no answer" : std::string(to_string(answers.front().status)) + ": " + answers.front().message;
    return out;
  }
  if (answers.front().hdv.size() != paths.size()) {
    out.message = "predictor returned " + std::to_string(answers.front().hdv.size()) + " paths for " +
                  std::to_string(paths.size()) + " plans";
    return out;
  }
  for (const PredictedPath& p : answers.front().hdv) {
    for (const RoadPoint2& q : p) {
      if (!std::isfinite(q.s_m) || !std::isfinite(q.d_m)) {
        out.message = "non-finite predicted position";
        return out;
      }
    }
  }
  out.ok = true;
  out.paths = answers.front().hdv;
  return out;
}

}  // namespace iaplan::pipeline
