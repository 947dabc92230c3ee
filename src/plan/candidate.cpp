#include "candidate.hpp"

#include <algorithm>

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

}  // namespace iaplan::plan::detail
