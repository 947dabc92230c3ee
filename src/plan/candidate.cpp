#include "candidate.hpp"

#include "braking.hpp"

#include <algorithm>
#include <cmath>

namespace iaplan::plan::detail {

namespace {

// First time on a 0.05 s grid at which the profile's speed reaches v (the profile is monotone towards its
// target, which is at least v).
double time_to_reach(const SpeedProfile& profile, double v) {
  constexpr double kStep_s = 0.05;
  const double end = profile.settle_time_s();
  double t = 0.0;
  while (t < end && profile.at(t).velocity < v) {
    t += kStep_s;
  }
  return std::min(t, end);
}

}  // namespace

Candidate make_candidate(CandidateKind kind, const PlannerInput& in, double target_d, double target_speed, double delay,
                         double lateral_time, double accel, double jerk, double lateral_start_speed) {
  Candidate c;
  c.kind = kind;
  c.target_d_m = target_d;
  c.target_speed_mps = target_speed;
  c.lateral_time_s = lateral_time;
  c.longitudinal = SpeedProfile(std::max(0.0, in.av.vs_mps), in.av_accel_s_mps2, target_speed, accel, jerk);
  double lateral_target = target_d;
  if (in.av.vs_mps < lateral_start_speed) {
    if (target_speed >= lateral_start_speed) {
      delay = std::max(delay, time_to_reach(c.longitudinal, lateral_start_speed));
    } else if (kind == CandidateKind::kLaneKeep) {
      lateral_target = in.av.d_m;
    }
  }
  c.start_delay_s = delay;
  c.lateral = QuinticLateral(in.av.d_m, in.av.vd_mps, in.av_accel_d_mps2, lateral_target, lateral_time, delay);
  return c;
}

// Step 1: the candidate set, in a fixed order (lane keeping per speed, then lane changes per target lane,
// speed, lateral time and delay; braking last; speeds by increasing |offset|). Ties in TOPSIS go to the
// earliest.
std::vector<Candidate> generate_candidate_set(const PlannerInput& in, const PlannerConfig& cfg) {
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
  const bool at_rest = at_rest_laterally(in);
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
          if (delay > 0.0 && !at_rest) {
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

}  // namespace iaplan::plan::detail
