#include "candidate.hpp"

#include <algorithm>

namespace iaplan::plan::detail {

Candidate make_candidate(CandidateKind kind, const PlannerInput& in, double target_d, double target_speed, double delay,
                         double lateral_time, double accel, double jerk) {
  Candidate c;
  c.kind = kind;
  c.target_d_m = target_d;
  c.target_speed_mps = target_speed;
  c.start_delay_s = delay;
  c.lateral_time_s = lateral_time;
  c.longitudinal = SpeedProfile(std::max(0.0, in.av.vs_mps), in.av_accel_s_mps2, target_speed, accel, jerk);
  c.lateral = QuinticLateral(in.av.d_m, in.av.vd_mps, in.av_accel_d_mps2, target_d, lateral_time, delay);
  return c;
}

}  // namespace iaplan::plan::detail
