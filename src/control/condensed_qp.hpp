#pragma once
// The condensed MPC quadratic program (internal to the control library; tests include it for the
// finite-difference checks). Decision vector z = [u_0 … u_{N−1}, s_0 … s_{S−1}], u_k = [a_x, δ], one slack per
// soft constraint. States are eliminated: ξ = free + Γ u (stacked ξ_1 … ξ_N), with the time-varying model
// ξ_{k+1} = A_k ξ_k + B_k u_k + c_k of stage k linearised about operating point k.
//
//   min  ½ uᵀ H u + fᵀ u + c0 + Σ (ρ1 s_i + ρ2 s_i²)
//   s.t. G_i u + o_i − s_i ≤  b_i,   G_i u + o_i + s_i ≥ −b_i,   s_i ≥ 0,   u_min ≤ u ≤ u_max
//
// Soft constraints per stage k = 0 … N−1, in this order: front slip α_f(ξ_k, δ_k) (Eq. 19d), yaw rate γ_{k+1}
// (Eq. 19c'), rear slip α_r(ξ_{k+1}) (Eq. 19e), each with vx frozen at the linearisation speed of the state it
// constrains. Ipopt rows are 2i (upper) and 2i+1 (lower).

#include "iaplan/control/mpc.hpp"

#include <Eigen/Dense>

#include <utility>
#include <vector>

namespace iaplan::control {

inline constexpr int kSoftPerStage = 3;

struct CondensedQp {
  int horizon = 0;
  int n_u = 0;        // 2N
  int n_s = 0;        // 3N
  Eigen::MatrixXd H;  // n_u × n_u, symmetric
  Eigen::VectorXd f;
  double c0 = 0.0;
  Eigen::MatrixXd G;  // n_s × n_u
  Eigen::VectorXd offset;
  Eigen::VectorXd bound;
  std::vector<int> row_cols;  // columns 0 … row_cols[i]−1 of G_i may be non-zero (causality)
  Eigen::VectorXd u_lower;
  Eigen::VectorXd u_upper;
  double rho1 = 0.0;
  double rho2 = 0.0;
  // Prediction, for reporting: stacked states ξ_1 … ξ_N = free_response + Gamma u.
  Eigen::MatrixXd Gamma;  // 6N × n_u
  Eigen::VectorXd free_response;

  int n_z() const { return n_u + n_s; }
  int n_rows() const { return 2 * n_s; }
  double objective(const Eigen::VectorXd& z) const;
  Eigen::VectorXd gradient(const Eigen::VectorXd& z) const;
  Eigen::VectorXd constraints(const Eigen::VectorXd& z) const;  // the 2·n_s Ipopt rows g(z)
  void row_bounds(Eigen::VectorXd& lower, Eigen::VectorXd& upper) const;
  Eigen::MatrixXd jacobian() const;  // dense 2n_s × n_z (for tests; Ipopt gets the sparse form)
  Eigen::MatrixXd hessian() const;   // dense n_z × n_z of the objective
};

/// The same QP restricted to the soft constraints `rows` (indices into the full list, increasing). Used for
/// constraint screening: rows far from their bounds are left out and checked after the solve.
CondensedQp select_rows(const CondensedQp& full, const std::vector<int>& rows);

/// Values G_i u + o_i of all soft constraints of `qp` at inputs u.
Eigen::VectorXd soft_constraint_values(const CondensedQp& qp, const Eigen::VectorXd& u);

/// Columns of a sampled reference (sample_reference).
enum ReferenceColumn : int { kRefSpeed = 0, kRefX = 1, kRefY = 2, kRefHeading = 3, kRefColumns = 4 };

/// The reference at the stage times t_j = j·step_s, j = 0 … horizon (row j): speed [m/s], x, y [m] and
/// heading [rad], interpolated linearly and extrapolated past the last sample along the last segment (speed
/// and heading held). Absent (non-finite) headings are the direction from the previous to the next sample
/// (one-sided at the ends; the last defined heading where the vehicle stands, the current yaw before any).
/// Headings are unwrapped so that they run continuously from `yaw_now_rad` (the plant's yaw is not wrapped).
/// Returns false for fewer than two samples, non-finite times, positions or speeds, or times that do not
/// increase.
bool sample_reference(const std::vector<ReferenceSample>& reference, int horizon, double step_s, double yaw_now_rad,
                      Eigen::MatrixXd& out);

/// The horizon + 1 operating points of one solve: point j is where ξ_j is expected. Stage k's model is
/// linearised about point k, and the soft constraints on ξ_j use point j's speed. kCurrent: all are the
/// measured state. kReference: point 0 is the measured state, point j ≥ 1 the sampled reference row j
/// (position, vx = speed, yaw = heading, vy = γ = 0; the lateral states enter the model only through
/// second-order terms, and with them zero every stage at one speed shares one discretisation).
std::vector<vehicle::State> operating_points(const vehicle::State& state, const Eigen::MatrixXd& sampled_reference,
                                             Linearization linearization);

/// The discrete model of one stage: vehicle::discretize_zoh(vehicle::linearize(op, 0), step_s), computed for
/// op rotated to zero yaw and rotated back (the model is equivariant under rotations of the world frame), so
/// that operating points that differ only in position and yaw share the matrix exponential in `cache`.
vehicle::AffineModel stage_model(const vehicle::State& op, double step_s, const vehicle::VehicleParams& vehicle,
                                 std::vector<std::pair<vehicle::State, vehicle::AffineModel>>& cache);

/// Zero-yaw stage models kept across solves (one cache per controller: one step_s and vehicle). The
/// reference's operating points (vy = γ = 0) are keyed by their speed rounded to `speed_bin_mps`, and the
/// model is the one at the bin's centre speed: a function of the bin alone, so a solve does not depend on what
/// earlier solves cached. A reference whose speed changes along the horizon would otherwise need a matrix
/// exponential per stage (≈ 8 µs each, most of a solve). Other operating points are not kept.
class StageModelCache {
 public:
  explicit StageModelCache(double speed_bin_mps = 0.01) : bin_mps_(speed_bin_mps) {}
  /// The model of `op` rotated to zero yaw; binned when op.vy = op.γ = 0, else exact (computed each call).
  vehicle::AffineModel zero_yaw_model(const vehicle::State& op, double step_s, const vehicle::VehicleParams& vehicle);
  std::size_t size() const { return models_.size(); }

 private:
  double bin_mps_;
  std::vector<std::pair<long long, vehicle::AffineModel>> models_;  // sorted by bin
};

/// Builds the QP for one MPC step. `tracking` holds N rows [vx, x, y] for ξ_1 … ξ_N; `operating_points`
/// holds N + 1 points (see operating_points()). With `models`, the stage models of the reference's operating
/// points come from it (speed-binned); without, every stage is discretised at its exact operating point.
CondensedQp build_condensed_qp(const vehicle::State& state, const Eigen::MatrixXd& tracking,
                               const std::vector<vehicle::State>& operating_points, const MpcConfig& config,
                               const vehicle::VehicleParams& vehicle, StageModelCache* models = nullptr);

}  // namespace iaplan::control
