#pragma once
// Solves a CondensedQp with Ipopt (internal; Ipopt types stay in the .cpp).

#include "condensed_qp.hpp"

#include <Eigen/Core>

namespace iaplan::control {

struct QpSolverOptions {
  bool timed = false;       // real-time mode: also stop at the wall-clock deadline
  double deadline_s = 0.0;  // wall-clock budget from when the solver lock is held; ≤ 0 stops at the first callback
  int max_iterations = 60;
  double tolerance = 1e-6;
};

/// A primal-dual point: z, bound multipliers and row multipliers (Ipopt's x, z_L, z_U, λ).
struct QpIterate {
  Eigen::VectorXd z;
  Eigen::VectorXd z_lower;
  Eigen::VectorXd z_upper;
  Eigen::VectorXd lambda;
  bool has_duals() const { return z_lower.size() > 0; }
};

struct QpSolution {
  int raw_status = 0;         // Ipopt::ApplicationReturnStatus
  bool deadline_hit = false;  // our intermediate callback stopped the solve
  int iterations = 0;
  double objective = 0.0;
  QpIterate iterate;  // final point (valid whenever Ipopt returned one)
};

/// Creates the shared Ipopt applications (otherwise done by the first solve, inside its deadline). With glibc,
/// the first call also sets the process's M_TOP_PAD to 64 MiB (see the definition).
void prepare_ipopt();

/// Solves `qp` starting from `start` (primal only, or primal-dual for a warm start). Serialised across
/// threads (MUMPS is not thread-safe).
QpSolution solve_qp_ipopt(const CondensedQp& qp, const QpIterate& start, const QpSolverOptions& options);

}  // namespace iaplan::control
