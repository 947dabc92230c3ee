#pragma once
// Candidate building blocks (paper Section IV-A, Eqs. 9–10 in our numbering: the quintic lateral profile and
// the jerk-limited longitudinal profile).

#include <array>

namespace iaplan::plan {

/// Position, velocity, acceleration and jerk of a 1-D motion at one instant [m, m/s, m/s², m/s³].
struct Kinematics1d {
  double position = 0.0;
  double velocity = 0.0;
  double acceleration = 0.0;
  double jerk = 0.0;
};

/// Lateral lane-change profile: the quintic polynomial in time that moves from (d0, ḋ0, d̈0) at t = delay to
/// (d_target, 0, 0) at t = delay + duration, constant before and after. With d0 = ḋ0 = d̈0 = 0 it is the
/// paper's y = H(10τ³ − 15τ⁴ + 6τ⁵), τ = (t − delay)/duration, H = d_target: for a constant longitudinal
/// speed this is the paper's x-based form (τ = x/Q); in time it keeps the lateral speed, acceleration and
/// jerk independent of the speed profile (peaks 1.875 H/T, 5.774 H/T², 60 H/T³).
/// Before the start delay the vehicle keeps its initial lateral velocity and acceleration at zero: a delay
/// is only generated for candidates starting at rest laterally.
class QuinticLateral {
 public:
  /// Precondition: duration_s > 0, delay_s ≥ 0.
  QuinticLateral(double d0_m, double dd0_mps, double ddd0_mps2, double d_target_m, double duration_s,
                 double delay_s = 0.0);
  Kinematics1d at(double t_s) const;
  double end_time_s() const { return delay_s_ + duration_s_; }

 private:
  double c_[6];  // coefficients in the local time t − delay
  double d0_;
  double d_target_;
  double duration_s_;
  double delay_s_;
};

/// Longitudinal profile (paper Fig. 8 and Eq. 10): piecewise-constant jerk that takes the speed from v0 with
/// acceleration a0 to the target speed with zero acceleration, acceleration magnitude limited by max_accel
/// and jerk by max_jerk (a trapezoidal acceleration, or a triangular one when the speed change is small);
/// constant speed afterwards. Position is integrated exactly (Eq. 10). Braking to a standstill (target 0)
/// stops at the first zero of the speed and stays there. If a current deceleration would carry the speed
/// through zero on the way to a positive target, the profile is planned from zero acceleration instead.
/// Preconditions: v0 ≥ 0, target ≥ 0, max_accel > 0, max_jerk > 0; |a0| is clamped to max_accel.
class SpeedProfile {
 public:
  SpeedProfile(double v0_mps, double a0_mps2, double target_speed_mps, double max_accel_mps2, double max_jerk_mps3);
  Kinematics1d at(double t_s) const;
  /// Time at which the target speed is reached [s].
  double settle_time_s() const { return t_end_; }

 private:
  struct Segment {
    double t0;
    double duration;
    double jerk;
    double s0, v0, a0;
  };
  void build(double v0, double a0, double target, double amax, double g);
  double first_zero_speed_time() const;
  std::array<Segment, 3> segments_{};
  int segment_count_ = 0;
  double t_end_ = 0.0;
  double s_end_ = 0.0;
  double v_end_ = 0.0;
  double stop_time_ = -1.0;  // time the speed reaches zero (if it does); the vehicle then stays
  double stop_position_ = 0.0;
};

}  // namespace iaplan::plan
