#include "iaplan/plan/trajectory.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace iaplan::plan {

QuinticLateral::QuinticLateral(double d0_m, double dd0_mps, double ddd0_mps2, double d_target_m, double duration_s,
                               double delay_s)
    : d0_(d0_m), d_target_(d_target_m), duration_s_(duration_s), delay_s_(delay_s) {
  assert(duration_s > 0.0 && delay_s >= 0.0);
  // Boundary-value quintic: d(0) = d0, ḋ(0) = v0, d̈(0) = a0, d(T) = target, ḋ(T) = d̈(T) = 0.
  const double t = duration_s;
  const double t2 = t * t;
  const double t3 = t2 * t;
  const double t4 = t3 * t;
  const double t5 = t4 * t;
  const double h = d_target_m - d0_m;
  c_[0] = d0_m;
  c_[1] = dd0_mps;
  c_[2] = 0.5 * ddd0_mps2;
  c_[3] = (20.0 * h - (12.0 * dd0_mps) * t - (3.0 * ddd0_mps2) * t2) / (2.0 * t3);
  c_[4] = (-30.0 * h + (16.0 * dd0_mps) * t + (3.0 * ddd0_mps2) * t2) / (2.0 * t4);
  c_[5] = (12.0 * h - (6.0 * dd0_mps) * t - ddd0_mps2 * t2) / (2.0 * t5);
}

Kinematics1d QuinticLateral::at(double t_s) const {
  Kinematics1d k;
  if (t_s <= delay_s_) {
    // Before the start: hold the initial offset (delays are only used when starting at rest laterally).
    k.position = d0_;
    return k;
  }
  if (t_s >= delay_s_ + duration_s_) {
    k.position = d_target_;
    return k;
  }
  const double t = t_s - delay_s_;
  k.position = c_[0] + t * (c_[1] + t * (c_[2] + t * (c_[3] + t * (c_[4] + t * c_[5]))));
  k.velocity = c_[1] + t * (2.0 * c_[2] + t * (3.0 * c_[3] + t * (4.0 * c_[4] + t * 5.0 * c_[5])));
  k.acceleration = 2.0 * c_[2] + t * (6.0 * c_[3] + t * (12.0 * c_[4] + t * 20.0 * c_[5]));
  k.jerk = 6.0 * c_[3] + t * (24.0 * c_[4] + t * 60.0 * c_[5]);
  return k;
}

SpeedProfile::SpeedProfile(double v0_mps, double a0_mps2, double target_speed_mps, double max_accel_mps2,
                           double max_jerk_mps3) {
  assert(v0_mps >= 0.0 && target_speed_mps >= 0.0 && max_accel_mps2 > 0.0 && max_jerk_mps3 > 0.0);
  build(v0_mps, std::clamp(a0_mps2, -max_accel_mps2, max_accel_mps2), target_speed_mps, max_accel_mps2, max_jerk_mps3);
  const double t_zero = first_zero_speed_time();
  if (t_zero >= 0.0) {
    if (target_speed_mps > 0.0) {
      // The current deceleration would carry the speed through zero before the profile recovers: plan from
      // zero acceleration instead (the controller absorbs the step).
      build(v0_mps, 0.0, target_speed_mps, max_accel_mps2, max_jerk_mps3);
    } else {
      stop_position_ = at(t_zero).position;
      stop_time_ = t_zero;
    }
  }
}

void SpeedProfile::build(double v0, double a0, double target, double amax, double g) {
  segment_count_ = 0;
  const double dv = target - v0;
  // Speed change if the acceleration is ramped to zero right away: a0|a0|/(2G). Its sign relative to dv
  // decides whether the peak acceleration is positive or negative.
  const double dv_ramp_down = a0 * std::abs(a0) / (2.0 * g);
  const double sigma = (dv - dv_ramp_down) >= 0.0 ? 1.0 : -1.0;
  // Mirror so that the peak acceleration a_p is positive; then a_p ≥ max(a0, 0).
  const double a0m = sigma * a0;
  const double dvm = sigma * dv;
  // Without a constant-acceleration phase: dv = (2 a_p² − a0²)/(2G).
  double ap = std::sqrt(std::max(0.0, (2.0 * g * dvm + a0m * a0m) / 2.0));
  double hold = 0.0;
  if (ap > amax) {
    ap = amax;
    hold = std::max(0.0, (dvm - (2.0 * amax * amax - a0m * a0m) / (2.0 * g)) / amax);
  }
  ap = std::max(ap, a0m);
  const double pieces[3][2] = {{(ap - a0m) / g, sigma * g}, {hold, 0.0}, {ap / g, -sigma * g}};

  double t = 0.0;
  double s = 0.0;
  double v = v0;
  double a = a0;
  for (const auto& piece : pieces) {
    const double duration = piece[0];
    const double jerk = piece[1];
    if (duration <= 0.0) {
      continue;
    }
    segments_[segment_count_++] = Segment{t, duration, jerk, s, v, a};
    s += v * duration + 0.5 * a * duration * duration + jerk * duration * duration * duration / 6.0;
    v += a * duration + 0.5 * jerk * duration * duration;
    a += jerk * duration;
    t += duration;
  }
  t_end_ = t;
  s_end_ = s;
  v_end_ = target;
}

double SpeedProfile::first_zero_speed_time() const {
  constexpr double kEps = 1e-9;
  for (int i = 0; i < segment_count_; ++i) {
    const Segment& seg = segments_[i];
    // v(τ) = v0 + a0 τ + ½ j τ² on τ ∈ [0, duration]: first τ where v < 0 would begin.
    const double qa = 0.5 * seg.jerk;
    const double qb = seg.a0;
    const double qc = seg.v0;
    if (qc <= kEps && (qb < 0.0 || (qb == 0.0 && qa < 0.0))) {
      return seg.t0;
    }
    if (qc <= kEps) {
      continue;
    }
    double root = -1.0;
    if (std::abs(qa) < 1e-12) {
      if (qb < 0.0) {
        root = -qc / qb;
      }
    } else {
      const double disc = qb * qb - 4.0 * qa * qc;
      if (disc > 0.0) {
        const double sq = std::sqrt(disc);
        const double r1 = std::min((-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa));
        const double r2 = std::max((-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa));
        root = r1 > 0.0 ? r1 : r2;
      }
    }
    if (root > 0.0 && root < seg.duration - kEps) {
      return seg.t0 + root;
    }
  }
  return -1.0;
}

Kinematics1d SpeedProfile::at(double t_s) const {
  Kinematics1d k;
  if (stop_time_ >= 0.0 && t_s >= stop_time_) {
    k.position = stop_position_;
    return k;
  }
  if (t_s >= t_end_) {
    k.position = s_end_ + v_end_ * (t_s - t_end_);
    k.velocity = v_end_;
    return k;
  }
  for (int i = 0; i < segment_count_; ++i) {
    const Segment& seg = segments_[i];
    if (t_s < seg.t0 + seg.duration) {
      const double tau = std::max(0.0, t_s - seg.t0);
      k.position = seg.s0 + seg.v0 * tau + 0.5 * seg.a0 * tau * tau + seg.jerk * tau * tau * tau / 6.0;
      k.velocity = seg.v0 + seg.a0 * tau + 0.5 * seg.jerk * tau * tau;
      k.acceleration = seg.a0 + seg.jerk * tau;
      k.jerk = seg.jerk;
      return k;
    }
  }
  k.position = s_end_;
  k.velocity = v_end_;
  return k;
}

}  // namespace iaplan::plan
