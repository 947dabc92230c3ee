#pragma once
// The trajectory-tracking MPC of the paper's Section IV-C, Eq. (19) (DESIGN.md §9): a QP on the linear bicycle
// model (vehicle::linearize + discretize_zoh, each stage linearised about the reference at that stage, or every
// stage about the current state), condensed so that only the inputs and the slacks of the soft state
// constraints are decision variables, solved by a dense interior-point method on Eigen (default) or by Ipopt
// (`mpc.solver: ipopt`; both kept out of this header). The controller object holds the previous solution for
// warm starts and the fallback.
//
// A solve is a function of (state, reference, previous solves, config): its only budget is an iteration
// count (DESIGN.md §14). The wall-clock deadline exists only in the real-time mode (`mpc.real_time: true`,
// off by default), whose results depend on the machine and its load.

#include "iaplan/vehicle/bicycle.hpp"

#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace iaplan::config {
class Section;
}

namespace iaplan::control {

/// Where the prediction model of each stage is linearised.
enum class Linearization {
  /// Stage 0 about the measured state, stage k ≥ 1 about the reference at t = k·step_s (position, speed as
  /// vx, yaw from the reference heading, vy = γ = 0): a time-varying model that follows a curved reference.
  kReference,
  /// Every stage about the measured state (the paper's "linearised about the current vx"): one model for the
  /// whole horizon, with the yaw frozen at its current value.
  kCurrent,
};
const char* to_string(Linearization linearization);

/// The QP backend.
enum class MpcSolver {
  /// Dense primal-dual interior point on Eigen (control/dense_qp_solver.hpp): the unconstrained minimiser
  /// when nothing is active, else Mehrotra iterations; screened constraints re-checked until none is violated.
  kDense,
  /// Ipopt 3.11 with MUMPS (one solve at a time per process), warm-started from the shifted previous
  /// primal-dual solution; at most four screening rounds.
  kIpopt,
};
const char* to_string(MpcSolver solver);

struct MpcConfig {
  int horizon_steps = 20;                ///< N_p
  double step_s = 0.1;                   ///< discretisation step of the prediction
  double weight_vx = 30.0;               ///< Q1 (Eq. 19a) [1/(m/s)²]
  double weight_x = 300.0;               ///< Q2 [1/m²]
  double weight_y = 300.0;               ///< Q3 [1/m²]
  double weight_ax = 0.5;                ///< R1 [1/(m/s²)²]
  double weight_steer = 0.1;             ///< R2 [1/rad²]
  double slack_weight_linear = 1e4;      ///< ρ1 of the soft constraints (exact-penalty part)
  double slack_weight_quadratic = 1e5;   ///< ρ2 of the soft constraints
  MpcSolver solver = MpcSolver::kDense;  ///< `solver: dense | ipopt`
  /// Real-time mode: each solve also stops at the wall-clock `deadline_s` (then the fallback is used). Off by
  /// default: results then depend on the machine's speed and load.
  bool real_time = false;
  double deadline_s = 0.02;  ///< wall-clock budget of one solve [s], real-time mode only
  int max_iterations = 60;   ///< iteration budget of one solve (interior-point iterations, or Ipopt's max_iter)
  double tolerance = 1e-6;   ///< Ipopt `tol`; the dense solver's relative duality gap and scaled residuals
  bool warm_start = true;    ///< start from the shifted previous solution
  /// Constraint screening: a soft constraint enters the QP when its value at the starting point is at least
  /// this fraction of its bound; left-out constraints violated by the solution are added and the QP solved
  /// again. 0 keeps every constraint.
  double screening_fraction = 0.5;
  /// Ipopt only: screening rounds per solve; a left-out constraint the last round's solution violates is
  /// counted (MpcResult::unchecked_constraints). The dense solver takes rounds until none is violated.
  int screening_max_rounds = 4;
  double fallback_decel_mps2 = 6.0;  ///< deceleration of the braking fallback (magnitude)
  /// Where each stage's model is linearised (`linearization: reference | current`).
  Linearization linearization = Linearization::kReference;
};

/// Reads the `mpc:` section; errors are collected in the document.
void load(config::Section section, MpcConfig& config);

/// A reference sample in the world frame: time from now [s], CoG position [m], speed [m/s] (Eq. 19a
/// tracks ξ̄ = [vx, x, y]) and direction of travel [rad, CCW from +x], which only sets where the model is
/// linearised (Linearization::kReference). The controller interpolates linearly at t = k·step_s,
/// k = 1..N_p, and extrapolates past the last sample along the last segment (speed and heading held). A
/// non-finite heading counts as absent: the direction from the previous to the next sample is used instead.
struct ReferenceSample {
  double t_s = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
  double speed_mps = 0.0;
  double heading_rad = std::numeric_limits<double>::quiet_NaN();
};

enum class MpcStatus {
  kSolved,            ///< Ipopt converged (Solve_Succeeded)
  kSolvedAcceptable,  ///< Ipopt stopped at its "acceptable" tolerances; the solution is used
  kDeadline,          ///< real-time mode: the wall-clock deadline stopped the solver
  kMaxIterations,     ///< the iteration budget ran out
  kSolverError,       ///< any other solver status (raw status kept)
  kInvalidInput,      ///< non-finite state or reference, or fewer than two reference samples
};
const char* to_string(MpcStatus status);

enum class FallbackKind {
  kNone,             ///< the command comes from this solve
  kLastIterate,      ///< the iteration limit (or deadline) stopped the solve after at least one iteration: its
                     ///< last iterate (within the input bounds) is used, being newer than any previous solution;
                     ///< without an earlier solution it also warm-starts the next solve
  kShiftedPrevious,  ///< the previous input sequence (solved, or that first last iterate), advanced by the
                     ///< cycles since it was computed
  kBraking,          ///< no usable previous sequence: brake at fallback_decel, hold the last steering angle
};
const char* to_string(FallbackKind kind);

struct MpcResult {
  MpcStatus status = MpcStatus::kSolved;
  /// The backend's own status: Ipopt's ApplicationReturnStatus (0 = Solve_Succeeded), or the dense solver's
  /// (0 solved, 1 iteration budget, 2 deadline, 3 numerical error); 0 for kInvalidInput.
  int raw_status = 0;
  std::string message;
  FallbackKind fallback = FallbackKind::kNone;
  vehicle::Input command;                 ///< the input to apply now, always within the actuator limits
  std::vector<vehicle::Input> inputs;     ///< planned u_0 … u_{N_p−1} (solution or fallback sequence)
  std::vector<vehicle::State> predicted;  ///< linear-model states ξ_1 … ξ_{N_p} for `inputs` (empty if unknown)
  int iterations = 0;        ///< solver iterations, all screening rounds (dense: 0 when nothing was active)
  int screening_rounds = 0;  ///< QPs solved (a left-out constraint found violated adds one)
  /// Soft constraints left out by the screening that the commanded input sequence violates: a solve that the
  /// budget stopped, or Ipopt's fourth round (0 for a converged dense solve).
  int unchecked_constraints = 0;
  double solve_time_s = 0.0;  ///< wall time, measured for reports only (never read by the controller)
  double cost = 0.0;          ///< Eq. (19a) value including slack penalties (solved cases)
  double max_slack = 0.0;     ///< largest soft-constraint violation in the solution [rad or rad/s]
  bool ok() const { return fallback == FallbackKind::kNone; }
};

/// Counters since construction or reset().
struct MpcStatistics {
  int solves = 0;
  int failures = 0;  ///< solves whose command came from a fallback
  int fallback_last_iterate = 0;
  int fallback_shifted = 0;
  int fallback_braking = 0;
  int acceptable = 0;        ///< kSolvedAcceptable results (used, counted)
  int unchecked_solves = 0;  ///< solves with unchecked_constraints > 0
};

/// The MPC. Not thread-safe per object; Ipopt solves of different objects are serialised internally (MUMPS is
/// not thread-safe). Deterministic given the sequence of calls, except in the real-time mode.
class MpcController {
 public:
  /// Precondition: `config` and `vehicle` valid (as after load()).
  MpcController(const MpcConfig& config, const vehicle::VehicleParams& vehicle);
  ~MpcController();
  MpcController(MpcController&&) noexcept;
  MpcController& operator=(MpcController&&) noexcept;

  /// One MPC step from the measured plant state (world frame, CoG) towards `reference`. Never throws for
  /// run-time failures: on a failed or late solve the result carries the status, Ipopt's raw status and
  /// the fallback that produced the command (see FallbackKind).
  MpcResult solve(const vehicle::State& state, const std::vector<ReferenceSample>& reference);

  /// Forgets the previous solution (next solve is cold; a failure then brakes).
  void reset();
  const MpcStatistics& statistics() const;
  const MpcConfig& config() const;
  /// Real-time mode with this wall-clock budget for the following solves [s] (0: every solve is late).
  void set_deadline_s(double deadline_s);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace iaplan::control
