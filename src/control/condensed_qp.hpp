#pragma once
// The condensed MPC quadratic program (internal to the control library; tests include it for the
// finite-difference checks). Decision vector z = [u_0 … u_{N−1}, s_0 … s_{S−1}], u_k = [a_x, δ], one slack per
// soft constraint. States are eliminated: ξ = free + Γ u (stacked ξ_1 … ξ_N).
//
//   min  ½ uᵀ H u + fᵀ u + c0 + Σ (ρ1 s_i + ρ2 s_i²)
//   s.t. G_i u + o_i − s_i ≤  b_i,   G_i u + o_i + s_i ≥ −b_i,   s_i ≥ 0,   u_min ≤ u ≤ u_max
//
// Soft constraints per stage k = 0 … N−1, in this order: front slip α_f(ξ_k, δ_k) (Eq. 19d), yaw rate γ_{k+1}
// (Eq. 19c'), rear slip α_r(ξ_{k+1}) (Eq. 19e). Ipopt rows are 2i (upper) and 2i+1 (lower).

#include "iaplan/control/mpc.hpp"

#include <Eigen/Dense>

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

/// Builds the QP for one MPC step. `reference` must hold N rows [vx, x, y] for ξ_1 … ξ_N.
CondensedQp build_condensed_qp(const vehicle::State& state, const Eigen::MatrixXd& reference, const MpcConfig& config,
                               const vehicle::VehicleParams& vehicle);

}  // namespace iaplan::control
