#pragma once
// The AV's vehicle model (DESIGN.md §5): the nonlinear dynamic bicycle used as the plant, the linear bicycle
// used by the MPC (paper Eq. 1, with a consistent sign convention), and the slip angles shared by the planner
// and the MPC.
//
// Conventions. World frame: x east, y north [m]; yaw ψ counter-clockwise from +x [rad]. Position is the centre
// of gravity (CoG). Velocities vx, vy are in the body frame (vx forward, vy to the left). Steering δ > 0 turns
// left. Cornering stiffness c_f, c_r is per tyre and positive; an axle carries two tyres, so the axle lateral
// force is F_y = 2 c α with slip angle α > 0 producing a force to the left:
//   α_f = δ − atan((vy + l_f γ) / vx),   α_r = −atan((vy − l_r γ) / vx).
// This is the convention behind the factor 2 and the slip-angle bounds of the paper's Eqs. (19d–e); the paper's
// printed A and B matrices have sign and index typos ("c_f c_f", positive damping) and are not used as printed.

#include <Eigen/Core>

namespace iaplan::config {
class Section;
}

namespace iaplan::vehicle {

/// Vehicle parameters; defaults are the paper's Table I plus our own actuator limits.
struct VehicleParams {
  double mass_kg = 1274.0;
  double yaw_inertia_kgm2 = 606.1;
  double cornering_front_npr = 85000.0;  ///< per tyre [N/rad]
  double cornering_rear_npr = 112000.0;  ///< per tyre [N/rad]
  double cg_to_front_m = 1.016;
  double cg_to_rear_m = 1.562;
  double friction_mu = 0.85;
  double length_m = 4.5;
  double width_m = 1.8;
  double max_steer_rad = 0.5;    ///< |δ| ≤ max_steer_rad (paper Eq. 19c)
  double min_accel_mps2 = -6.0;  ///< a_x lower bound (paper Eq. 19b)
  double max_accel_mps2 = 3.0;   ///< a_x upper bound (paper Eq. 19b)
  /// Below this speed the plant is purely kinematic; between it and kinematic_blend_high_mps it blends
  /// linearly into the dynamic model (the dynamic model is singular at vx → 0).
  double kinematic_blend_low_mps = 0.5;
  double kinematic_blend_high_mps = 1.5;
};

/// Plant state: CoG position in the world frame, body-frame velocities, yaw and yaw rate.
struct State {
  double x_m = 0.0;
  double y_m = 0.0;
  double vx_mps = 0.0;
  double vy_mps = 0.0;
  double yaw_rad = 0.0;
  double yaw_rate_radps = 0.0;
};

/// Control input: longitudinal acceleration command and front-wheel steering angle (left positive).
struct Input {
  double ax_mps2 = 0.0;
  double steer_rad = 0.0;
};

inline constexpr double kGravity_mps2 = 9.81;
inline constexpr int kStateSize = 6;  ///< [x, y, vx, vy, ψ, γ]
inline constexpr int kInputSize = 2;  ///< [a_x, δ]

using StateVector = Eigen::Matrix<double, kStateSize, 1>;
using InputVector = Eigen::Matrix<double, kInputSize, 1>;

StateVector to_vector(const State& s);
State from_vector(const StateVector& v);
InputVector to_vector(const Input& u);

/// Wheelbase l_f + l_r [m].
double wheelbase_m(const VehicleParams& p);

/// Understeer gradient K [s²/m²] of the linear bicycle with axle stiffness 2c:
/// K = m (l_r·2c_r − l_f·2c_f) / (L² · 2c_f · 2c_r). K > 0: understeer (stable at every speed).
double understeer_gradient_s2pm2(const VehicleParams& p);

/// Steady-state yaw-rate gain γ/δ [1/s] of the linear bicycle at speed vx: vx / (L (1 + K vx²)).
double steady_state_yaw_rate_gain(double vx_mps, const VehicleParams& p);

/// Steady-state side-slip angle [rad] of the linear bicycle driving a path of curvature κ [1/m] at speed v:
/// β = κ (l_r − m l_f v² / (2 c_r L)). Used by the planner for the side-slip constraint (paper Eq. 9).
double steady_state_side_slip_rad(double curvature_1pm, double speed_mps, const VehicleParams& p);

/// Vehicle side-slip angle β = atan2(vy, vx) [rad]; 0 at standstill.
double side_slip_rad(const State& s);

/// Front and rear tyre slip angles [rad] (conventions above). The longitudinal speed in the denominator is
/// clamped to at least 1 m/s, so the result stays finite (and meaningless, but bounded) near standstill.
double front_slip_rad(const State& s, const Input& u, const VehicleParams& p);
double rear_slip_rad(const State& s, const VehicleParams& p);

/// Slip-angle bounds of the paper's Eqs. (19d) and (19e) [rad]: the slip angle at which the linear axle force
/// reaches the friction limit μ·F_z of that axle.
double front_slip_limit_rad(const VehicleParams& p);
double rear_slip_limit_rad(const VehicleParams& p);

/// Yaw-rate bound of the paper's Eq. (19c'): |γ| ≤ μ g / vx [rad/s]; vx clamped to at least 1 m/s.
double yaw_rate_limit_radps(double vx_mps, const VehicleParams& p);

/// Time derivative of the nonlinear plant state (DESIGN.md §5): v̇x = a_x + vy γ − F_yf sin δ / m,
/// v̇y = (F_yf cos δ + F_yr)/m − vx γ, γ̇ = (l_f F_yf cos δ − l_r F_yr)/J_z. Linear tyres saturated at ±μ F_z per axle,
/// blended into a kinematic bicycle at low speed (see VehicleParams). The input is used as given (the caller
/// clamps it to the actuator limits).
StateVector plant_derivative(const State& s, const Input& u, const VehicleParams& p);

/// Integrates the nonlinear plant over dt_s [s] with RK4 at substeps of at most substep_s [s] (shortened
/// automatically at low speed, where the tyre dynamics are stiff). The input is clamped to the actuator
/// limits and held constant over dt_s. vx never becomes negative (the vehicle stops, it does not reverse).
/// Precondition: dt_s ≥ 0, substep_s > 0.
State step_plant(const State& s, const Input& u, double dt_s, const VehicleParams& p, double substep_s = 0.01);

/// An affine model ξ̇ = A ξ + B u + c (continuous) or ξ⁺ = A ξ + B u + c (discrete), ξ = [x, y, vx, vy, ψ, γ].
struct AffineModel {
  Eigen::Matrix<double, kStateSize, kStateSize> A = Eigen::Matrix<double, kStateSize, kStateSize>::Zero();
  Eigen::Matrix<double, kStateSize, kInputSize> B = Eigen::Matrix<double, kStateSize, kInputSize>::Zero();
  StateVector c = StateVector::Zero();
};

/// The linear bicycle (paper Eq. 1, corrected) linearised about the operating point (op, u_op): tyre forces
/// linear in the slip angles with vx frozen at max(op.vx, 1 m/s), kinematics linearised about the operating
/// yaw and velocities. c makes the model exact at the operating point: f(op, u_op) = A op + B u_op + c.
/// At op.yaw = 0 and vy = γ = 0 this is the textbook linear bicycle.
AffineModel linearize(const State& op, const Input& u_op, const VehicleParams& p);

/// Zero-order-hold discretisation of a continuous affine model over dt_s [s] (matrix exponential of the
/// augmented matrix [[A, B, c], [0, 0, 0]]).
AffineModel discretize_zoh(const AffineModel& continuous, double dt_s);

/// Reads the `vehicle:` section (keys named like the fields). Errors are collected in the document.
void load(config::Section section, VehicleParams& params);

}  // namespace iaplan::vehicle
