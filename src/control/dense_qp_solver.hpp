#pragma once
// Solves a CondensedQp with a dense primal-dual interior-point method on Eigen (internal to control/). The
// default MPC backend (`mpc.solver: dense`): no allocation-heavy set-up per call, no global lock, and a
// budget that is an iteration count only, so a solve is a pure function of (QP, start, options).
//
// The QP (condensed_qp.hpp):
//   min ½ uᵀHu + fᵀu + Σ_j (ρ1 s_j + ρ2 s_j²)
//   s.t. −b_j − s_j ≤ g_j u + o_j ≤ b_j + s_j,  s_j ≥ 0,  u_lower ≤ u ≤ u_upper.
// 1. The unconstrained minimiser u* = −H⁻¹f is the answer when it lies inside the box and satisfies every
//    soft constraint (slacks zero): one Cholesky factorisation, no iteration.
// 2. Otherwise Mehrotra's predictor-corrector on the inequality form with the soft constraints that are
//    near their bounds (screening: at u*, at the start, or given as a hint), the slacks eliminated from each
//    Newton system (a diagonal Schur complement), so every iteration factorises one n_u × n_u matrix
//    H + Σ_j c_j g_jᵀg_j + D_box, with each g_j's causal staircase (row_cols) used for the rank-one terms.
// 3. A left-out constraint that the solution violates is added and the QP solved again, until none is: the
//    answer is the minimiser of the whole QP, never of a screened part (unless the iteration budget ends it:
//    then `unchecked_violations` says how many left-out constraints the returned point violates).

#include "condensed_qp.hpp"

#include <Eigen/Core>

#include <vector>

namespace iaplan::control {

struct DenseQpOptions {
  int max_iterations = 60;  ///< interior-point iterations of one solve, all rounds together (the only budget)
  double tolerance = 1e-8;  ///< scaled residual and complementarity tolerance
  /// A soft constraint enters the interior point when |g u + o| ≥ this × b at u* or at the start; 0: all.
  double screening_fraction = 0.5;
  /// Real-time mode only (mpc.real_time): stop after this wall-clock time [s]; ≤ 0: no deadline.
  double deadline_s = 0.0;
};

enum class DenseQpStatus {
  kSolved,          ///< KKT conditions met to the tolerance (or the unconstrained minimiser is feasible)
  kMaxIterations,   ///< the iteration budget ran out; the last iterate is returned
  kDeadline,        ///< real-time mode: the wall-clock deadline stopped it; the last iterate is returned
  kNumericalError,  ///< a Newton system could not be factorised, or a non-finite value appeared
};

struct DenseQpResult {
  DenseQpStatus status = DenseQpStatus::kSolved;
  int iterations = 0;            ///< interior-point iterations (0: the unconstrained minimiser was feasible)
  int rounds = 0;                ///< interior-point solves (screening rounds)
  Eigen::VectorXd u;             ///< inputs (n_u)
  Eigen::VectorXd slacks;        ///< one per soft constraint of the QP (zero for the ones left out)
  std::vector<char> included;    ///< the soft constraints of the last interior-point solve
  int unchecked_violations = 0;  ///< left-out soft constraints the returned u violates (budget ran out)
  double objective = 0.0;        ///< the QP's objective at (u, slacks)
};

/// Solves `qp`, starting the interior point from `u_start` (n_u; clamped into the box); `hint` (empty or one
/// flag per soft constraint) marks constraints to include from the first round, e.g. the previous solve's
/// (fewer rounds). Deterministic.
DenseQpResult solve_qp_dense(const CondensedQp& qp, const Eigen::VectorXd& u_start, const std::vector<char>& hint,
                             const DenseQpOptions& options);

}  // namespace iaplan::control
