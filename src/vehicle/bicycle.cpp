#include "iaplan/vehicle/bicycle.hpp"

#include "iaplan/config/reader.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cassert>
#include <cmath>

namespace iaplan::vehicle {
namespace {

constexpr double kMinSlipSpeed_mps = 1.0;

double clamp_speed(double vx_mps) { return std::max(vx_mps, kMinSlipSpeed_mps); }

// Largest magnitude of the lateral/yaw eigenvalue scale 2(c_f+c_r)/(m vx) + 2(c_f l_f²+c_r l_r²)/(J vx) [1/s]
// at the given speed; used to shorten the RK4 substep where the tyre dynamics are stiff.
double stiffness_scale_per_s(double vx_mps, const VehicleParams& p) {
  const double cf = 2.0 * p.cornering_front_npr;
  const double cr = 2.0 * p.cornering_rear_npr;
  const double lf = p.cg_to_front_m;
  const double lr = p.cg_to_rear_m;
  return ((cf + cr) / p.mass_kg + (cf * lf * lf + cr * lr * lr) / p.yaw_inertia_kgm2) / vx_mps;
}

double saturate(double force_n, double limit_n) { return std::clamp(force_n, -limit_n, limit_n); }

State add_scaled(const State& s, const StateVector& d, double h) { return from_vector(to_vector(s) + h * d); }

}  // namespace

StateVector to_vector(const State& s) {
  StateVector v;
  v << s.x_m, s.y_m, s.vx_mps, s.vy_mps, s.yaw_rad, s.yaw_rate_radps;
  return v;
}

State from_vector(const StateVector& v) { return State{v(0), v(1), v(2), v(3), v(4), v(5)}; }

InputVector to_vector(const Input& u) { return InputVector(u.ax_mps2, u.steer_rad); }

double wheelbase_m(const VehicleParams& p) { return p.cg_to_front_m + p.cg_to_rear_m; }

double understeer_gradient_s2pm2(const VehicleParams& p) {
  const double cf = 2.0 * p.cornering_front_npr;
  const double cr = 2.0 * p.cornering_rear_npr;
  const double l = wheelbase_m(p);
  return p.mass_kg * (p.cg_to_rear_m * cr - p.cg_to_front_m * cf) / (l * l * cf * cr);
}

double steady_state_yaw_rate_gain(double vx_mps, const VehicleParams& p) {
  return vx_mps / (wheelbase_m(p) * (1.0 + understeer_gradient_s2pm2(p) * vx_mps * vx_mps));
}

double steady_state_side_slip_rad(double curvature_1pm, double speed_mps, const VehicleParams& p) {
  const double cr = 2.0 * p.cornering_rear_npr;
  return curvature_1pm * (p.cg_to_rear_m - p.mass_kg * p.cg_to_front_m * speed_mps * speed_mps / (cr * wheelbase_m(p)));
}

double side_slip_rad(const State& s) {
  if (s.vx_mps == 0.0 && s.vy_mps == 0.0) {
    return 0.0;
  }
  return std::atan2(s.vy_mps, s.vx_mps);
}

double front_slip_rad(const State& s, const Input& u, const VehicleParams& p) {
  return u.steer_rad - std::atan((s.vy_mps + p.cg_to_front_m * s.yaw_rate_radps) / clamp_speed(s.vx_mps));
}

double rear_slip_rad(const State& s, const VehicleParams& p) {
  return -std::atan((s.vy_mps - p.cg_to_rear_m * s.yaw_rate_radps) / clamp_speed(s.vx_mps));
}

double front_slip_limit_rad(const VehicleParams& p) {
  return std::atan(p.friction_mu * p.mass_kg * kGravity_mps2 * p.cg_to_rear_m /
                   (2.0 * p.cornering_front_npr * wheelbase_m(p)));
}

double rear_slip_limit_rad(const VehicleParams& p) {
  return std::atan(p.friction_mu * p.mass_kg * kGravity_mps2 * p.cg_to_front_m /
                   (2.0 * p.cornering_rear_npr * wheelbase_m(p)));
}

double yaw_rate_limit_radps(double vx_mps, const VehicleParams& p) {
  return p.friction_mu * kGravity_mps2 / clamp_speed(vx_mps);
}

StateVector plant_derivative(const State& s, const Input& u, const VehicleParams& p) {
  const double c = std::cos(s.yaw_rad);
  const double sn = std::sin(s.yaw_rad);
  const double l = wheelbase_m(p);
  StateVector d;
  d(0) = s.vx_mps * c - s.vy_mps * sn;
  d(1) = s.vx_mps * sn + s.vy_mps * c;
  d(4) = s.yaw_rate_radps;

  // Kinematic bicycle at the CoG (body-frame form): vy and γ relax quickly towards the values the wheel
  // geometry imposes.
  constexpr double kRelaxation_s = 0.05;
  const double tan_delta = std::tan(u.steer_rad);
  const double vy_kin = s.vx_mps * p.cg_to_rear_m * tan_delta / l;
  const double gamma_kin = s.vx_mps * tan_delta / l;
  const double kin_dvx = u.ax_mps2;
  const double kin_dvy = (vy_kin - s.vy_mps) / kRelaxation_s;
  const double kin_dgamma = (gamma_kin - s.yaw_rate_radps) / kRelaxation_s;

  const double w = std::clamp(
      (s.vx_mps - p.kinematic_blend_low_mps) / (p.kinematic_blend_high_mps - p.kinematic_blend_low_mps), 0.0, 1.0);
  double dyn_dvx = 0.0;
  double dyn_dvy = 0.0;
  double dyn_dgamma = 0.0;
  if (w > 0.0) {
    const double vx = std::max(s.vx_mps, p.kinematic_blend_low_mps);
    const double alpha_f = u.steer_rad - std::atan2(s.vy_mps + p.cg_to_front_m * s.yaw_rate_radps, vx);
    const double alpha_r = -std::atan2(s.vy_mps - p.cg_to_rear_m * s.yaw_rate_radps, vx);
    const double load_f = p.mass_kg * kGravity_mps2 * p.cg_to_rear_m / l;
    const double load_r = p.mass_kg * kGravity_mps2 * p.cg_to_front_m / l;
    const double fyf = saturate(2.0 * p.cornering_front_npr * alpha_f, p.friction_mu * load_f);
    const double fyr = saturate(2.0 * p.cornering_rear_npr * alpha_r, p.friction_mu * load_r);
    const double cd = std::cos(u.steer_rad);
    dyn_dvx = u.ax_mps2 + s.vy_mps * s.yaw_rate_radps - fyf * std::sin(u.steer_rad) / p.mass_kg;
    dyn_dvy = (fyf * cd + fyr) / p.mass_kg - s.vx_mps * s.yaw_rate_radps;
    dyn_dgamma = (p.cg_to_front_m * fyf * cd - p.cg_to_rear_m * fyr) / p.yaw_inertia_kgm2;
  }
  d(2) = w * dyn_dvx + (1.0 - w) * kin_dvx;
  d(3) = w * dyn_dvy + (1.0 - w) * kin_dvy;
  d(5) = w * dyn_dgamma + (1.0 - w) * kin_dgamma;
  return d;
}

State step_plant(const State& s, const Input& u, double dt_s, const VehicleParams& p, double substep_s) {
  assert(dt_s >= 0.0 && substep_s > 0.0);
  Input uc = u;
  uc.ax_mps2 = std::clamp(u.ax_mps2, p.min_accel_mps2, p.max_accel_mps2);
  uc.steer_rad = std::clamp(u.steer_rad, -p.max_steer_rad, p.max_steer_rad);

  State x = s;
  double remaining = dt_s;
  while (remaining > 1e-12) {
    if (x.vx_mps <= 0.0 && uc.ax_mps2 <= 0.0) {
      // Standing and not driving off: the vehicle stays where it is.
      x.vx_mps = 0.0;
      x.vy_mps = 0.0;
      x.yaw_rate_radps = 0.0;
      break;
    }
    // RK4 is stable for h·λ ≲ 2.78; keep a margin against the stiffest tyre mode at this speed (only where
    // the dynamic model is active).
    const double h_stable = 2.0 / stiffness_scale_per_s(std::max(x.vx_mps, p.kinematic_blend_low_mps), p);
    const double h = std::min({substep_s, h_stable, remaining});
    const StateVector k1 = plant_derivative(x, uc, p);
    const StateVector k2 = plant_derivative(add_scaled(x, k1, 0.5 * h), uc, p);
    const StateVector k3 = plant_derivative(add_scaled(x, k2, 0.5 * h), uc, p);
    const StateVector k4 = plant_derivative(add_scaled(x, k3, h), uc, p);
    x = from_vector(to_vector(x) + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4));
    if (x.vx_mps < 0.0) {
      x.vx_mps = 0.0;
      if (uc.ax_mps2 <= 0.0) {
        x.vy_mps = 0.0;
        x.yaw_rate_radps = 0.0;
      }
    }
    remaining -= h;
  }
  return x;
}

AffineModel linearize(const State& op, const Input& u_op, const VehicleParams& p) {
  const double cf = 2.0 * p.cornering_front_npr;
  const double cr = 2.0 * p.cornering_rear_npr;
  const double lf = p.cg_to_front_m;
  const double lr = p.cg_to_rear_m;
  const double m = p.mass_kg;
  const double jz = p.yaw_inertia_kgm2;
  const double v = clamp_speed(op.vx_mps);
  const double c = std::cos(op.yaw_rad);
  const double s = std::sin(op.yaw_rad);

  AffineModel model;
  auto& A = model.A;
  auto& B = model.B;
  // ẋ = vx cosψ − vy sinψ, ẏ = vx sinψ + vy cosψ.
  A(0, 2) = c;
  A(0, 3) = -s;
  A(0, 4) = -op.vx_mps * s - op.vy_mps * c;
  A(1, 2) = s;
  A(1, 3) = c;
  A(1, 4) = op.vx_mps * c - op.vy_mps * s;
  // v̇x = a_x + vy γ (the plant's −F_yf sin δ / m drag is second order and neglected here).
  A(2, 3) = op.yaw_rate_radps;
  A(2, 5) = op.vy_mps;
  B(2, 0) = 1.0;
  // Linear tyres: F_yf = c_f (δ − (vy + l_f γ)/v), F_yr = −c_r (vy − l_r γ)/v (axle stiffness c = 2 c_tyre).
  A(3, 3) = -(cf + cr) / (m * v);
  A(3, 5) = (cr * lr - cf * lf) / (m * v) - v;
  B(3, 1) = cf / m;
  A(4, 5) = 1.0;
  A(5, 3) = (cr * lr - cf * lf) / (jz * v);
  A(5, 5) = -(cf * lf * lf + cr * lr * lr) / (jz * v);
  B(5, 1) = cf * lf / jz;

  // f(op) of the same (linear-tyre) model, so that the affine model is exact at the operating point.
  StateVector f;
  f(0) = op.vx_mps * c - op.vy_mps * s;
  f(1) = op.vx_mps * s + op.vy_mps * c;
  f(2) = u_op.ax_mps2 + op.vy_mps * op.yaw_rate_radps;
  f(3) = A(3, 3) * op.vy_mps + A(3, 5) * op.yaw_rate_radps + B(3, 1) * u_op.steer_rad;
  f(4) = op.yaw_rate_radps;
  f(5) = A(5, 3) * op.vy_mps + A(5, 5) * op.yaw_rate_radps + B(5, 1) * u_op.steer_rad;
  model.c = f - A * to_vector(op) - B * to_vector(u_op);
  return model;
}

AffineModel discretize_zoh(const AffineModel& continuous, double dt_s) {
  constexpr int n = kStateSize;
  constexpr int m = kInputSize;
  Eigen::Matrix<double, n + m + 1, n + m + 1> aug = Eigen::Matrix<double, n + m + 1, n + m + 1>::Zero();
  aug.block<n, n>(0, 0) = continuous.A * dt_s;
  aug.block<n, m>(0, n) = continuous.B * dt_s;
  aug.block<n, 1>(0, n + m) = continuous.c * dt_s;
  const Eigen::Matrix<double, n + m + 1, n + m + 1> e = aug.exp();
  AffineModel d;
  d.A = e.block<n, n>(0, 0);
  d.B = e.block<n, m>(0, n);
  d.c = e.block<n, 1>(0, n + m);
  return d;
}

void load(config::Section section, VehicleParams& params) {
  using config::Range;
  section.read("mass_kg", params.mass_kg, Range::positive());
  section.read("yaw_inertia_kgm2", params.yaw_inertia_kgm2, Range::positive());
  section.read("cornering_front_npr", params.cornering_front_npr, Range::positive());
  section.read("cornering_rear_npr", params.cornering_rear_npr, Range::positive());
  section.read("cg_to_front_m", params.cg_to_front_m, Range::positive());
  section.read("cg_to_rear_m", params.cg_to_rear_m, Range::positive());
  section.read("friction_mu", params.friction_mu, Range{0.0, 2.0, true, false});
  section.read("length_m", params.length_m, Range::positive());
  section.read("width_m", params.width_m, Range::positive());
  section.read("max_steer_rad", params.max_steer_rad, Range{0.0, 1.2, true, false});
  section.read("min_accel_mps2", params.min_accel_mps2, Range{-20.0, 0.0, false, true});
  section.read("max_accel_mps2", params.max_accel_mps2, Range{0.0, 20.0, true, false});
  section.read("kinematic_blend_low_mps", params.kinematic_blend_low_mps, Range::positive());
  section.read("kinematic_blend_high_mps", params.kinematic_blend_high_mps, Range::positive());
  if (!(params.kinematic_blend_high_mps > params.kinematic_blend_low_mps)) {
    section.error("kinematic_blend_high_mps", "a speed greater than kinematic_blend_low_mps");
  }
}

}  // namespace iaplan::vehicle
