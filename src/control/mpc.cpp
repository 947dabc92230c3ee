#include "iaplan/control/mpc.hpp"

#include "condensed_qp.hpp"
#include "dense_qp_solver.hpp"
#include "ipopt_qp_solver.hpp"

#include "iaplan/config/reader.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace iaplan::control {
namespace {

// Eigen::Index-typed sizes, so index products are computed in the index type.
constexpr Eigen::Index kInputSize = vehicle::kInputSize;
constexpr Eigen::Index kStateSize = vehicle::kStateSize;

// Ipopt::ApplicationReturnStatus values (IpReturnCodes_inc.h), kept here so the public header needs none.
constexpr int kSolveSucceeded = 0;
constexpr int kSolvedToAcceptableLevel = 1;
constexpr int kMaximumIterationsExceeded = -1;
constexpr int kMaximumCpuTimeExceeded = -4;

bool finite(const vehicle::State& s) {
  return std::isfinite(s.x_m) && std::isfinite(s.y_m) && std::isfinite(s.vx_mps) && std::isfinite(s.vy_mps) &&
         std::isfinite(s.yaw_rad) && std::isfinite(s.yaw_rate_radps);
}

vehicle::Input clamp_input(vehicle::Input u, const vehicle::VehicleParams& p) {
  u.ax_mps2 = std::clamp(u.ax_mps2, p.min_accel_mps2, p.max_accel_mps2);
  u.steer_rad = std::clamp(u.steer_rad, -p.max_steer_rad, p.max_steer_rad);
  return u;
}

// How one QP solve ended, whichever backend ran it.
enum class Outcome { kSolved, kAcceptable, kMaxIterations, kDeadline, kError };

// One solve of the condensed QP by a backend: the final point in the full layout (every soft constraint has
// a slot), with duals when the backend gives them.
struct Attempt {
  Outcome outcome = Outcome::kError;
  int raw_status = 0;
  int iterations = 0;
  int rounds = 0;
  double objective = 0.0;
  QpIterate solution;             // full layout; z empty when the backend returned no point
  std::vector<char> included;     // the soft constraints of the last QP solved
  int unchecked_constraints = 0;  // left-out soft constraints the solution violates
  std::string message;
};

// Soft constraints left out (included[i] == 0) that inputs u violate.
int left_out_violations(const CondensedQp& qp, const std::vector<char>& included, const Eigen::VectorXd& u) {
  const Eigen::VectorXd values = soft_constraint_values(qp, u);
  int n = 0;
  for (int i = 0; i < qp.n_s; ++i) {
    n += included[static_cast<std::size_t>(i)] == 0 && std::abs(values(i)) > qp.bound(i) ? 1 : 0;
  }
  return n;
}

// The warm start of a screened QP (rows: its soft constraints) from the full-layout start.
QpIterate reduced_start(const CondensedQp& qp, const CondensedQp& reduced, const std::vector<int>& rows,
                        const QpIterate& full) {
  QpIterate start;
  start.z.resize(reduced.n_z());
  start.z.head(qp.n_u) = full.z.head(qp.n_u);
  const bool duals = full.has_duals();
  if (duals) {
    start.z_lower.resize(reduced.n_z());
    start.z_upper.resize(reduced.n_z());
    start.lambda.resize(reduced.n_rows());
    start.z_lower.head(qp.n_u) = full.z_lower.head(qp.n_u);
    start.z_upper.head(qp.n_u) = full.z_upper.head(qp.n_u);
  }
  for (Eigen::Index j = 0; j < reduced.n_s; ++j) {
    const Eigen::Index i = rows[static_cast<std::size_t>(j)];
    start.z(qp.n_u + j) = full.z(qp.n_u + i);
    if (duals) {
      start.z_lower(qp.n_u + j) = full.z_lower(qp.n_u + i);
      start.z_upper(qp.n_u + j) = full.z_upper(qp.n_u + i);
      start.lambda(2 * j) = full.lambda(2 * i);
      start.lambda(2 * j + 1) = full.lambda(2 * i + 1);
    }
  }
  return start;
}

// A screened QP's solution in the full layout. A left-out constraint is inactive: zero slack and row
// multipliers, and the slack's bound multiplier ρ1 (stationarity in the slack: ρ1 + 2ρ2 s − λ_u + λ_l = z_l),
// so a constraint that enters a later QP starts dual-consistent (with zero, every entering row costs the warm
// start several Ipopt iterations: measured on a steady arc, 9 instead of 4 per solve).
QpIterate full_layout(const CondensedQp& qp, const CondensedQp& reduced, const std::vector<int>& rows,
                      const QpIterate& red) {
  QpIterate full;
  full.z = Eigen::VectorXd::Zero(qp.n_z());
  full.z_lower = Eigen::VectorXd::Zero(qp.n_z());
  full.z_lower.tail(qp.n_s).setConstant(qp.rho1);
  full.z_upper = Eigen::VectorXd::Zero(qp.n_z());
  full.lambda = Eigen::VectorXd::Zero(qp.n_rows());
  full.z.head(qp.n_u) = red.z.head(qp.n_u);
  full.z_lower.head(qp.n_u) = red.z_lower.head(qp.n_u);
  full.z_upper.head(qp.n_u) = red.z_upper.head(qp.n_u);
  for (Eigen::Index j = 0; j < reduced.n_s; ++j) {
    const Eigen::Index i = rows[static_cast<std::size_t>(j)];
    full.z(qp.n_u + i) = red.z(qp.n_u + j);
    full.z_lower(qp.n_u + i) = red.z_lower(qp.n_u + j);
    full.lambda(2 * i) = red.lambda(2 * j);
    full.lambda(2 * i + 1) = red.lambda(2 * j + 1);
  }
  return full;
}

}  // namespace

const char* to_string(MpcStatus status) {
  switch (status) {
    case MpcStatus::kSolved:
      return "solved";
    case MpcStatus::kSolvedAcceptable:
      return "solved_acceptable";
    case MpcStatus::kDeadline:
      return "deadline";
    case MpcStatus::kMaxIterations:
      return "max_iterations";
    case MpcStatus::kSolverError:
      return "solver_error";
    case MpcStatus::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

const char* to_string(MpcSolver solver) {
  switch (solver) {
    case MpcSolver::kDense:
      return "dense";
    case MpcSolver::kIpopt:
      return "ipopt";
  }
  return "unknown";
}

const char* to_string(Linearization linearization) {
  switch (linearization) {
    case Linearization::kReference:
      return "reference";
    case Linearization::kCurrent:
      return "current";
  }
  return "unknown";
}

const char* to_string(FallbackKind kind) {
  switch (kind) {
    case FallbackKind::kNone:
      return "none";
    case FallbackKind::kLastIterate:
      return "last_iterate";
    case FallbackKind::kShiftedPrevious:
      return "shifted_previous";
    case FallbackKind::kBraking:
      return "braking";
  }
  return "unknown";
}

struct MpcController::Impl {
  MpcConfig config;
  vehicle::VehicleParams vehicle;
  MpcStatistics stats;
  // Last successful solution and how many solves ago it was computed.
  bool have_previous = false;
  QpIterate previous;
  std::vector<char> previous_included;  // soft constraints of the previous successful QP (full indexing)
  int cycles_since_previous = 0;
  vehicle::Input last_command;
  StageModelCache models;  // the reference's stage models, speed-binned (condensed_qp.hpp)

  // The soft constraint of the previous QP that row i of this one is warm-started from: same kind, stage
  // advanced by the cycles since the previous solution, the last stage repeated (as in warm_start()).
  int shifted_row(int i, int horizon) const {
    const int stage = std::min(i / kSoftPerStage + std::min(cycles_since_previous, horizon - 1), horizon - 1);
    return kSoftPerStage * stage + i % kSoftPerStage;
  }

  // The previous solution's constraint set shifted to this QP (empty without one).
  std::vector<char> shifted_included(const CondensedQp& qp) const {
    std::vector<char> out;
    if (config.warm_start && have_previous && previous_included.size() == static_cast<std::size_t>(qp.n_s)) {
      out.resize(previous_included.size());
      for (int i = 0; i < qp.n_s; ++i) {
        out[static_cast<std::size_t>(i)] = previous_included[static_cast<std::size_t>(shifted_row(i, qp.horizon))];
      }
    }
    return out;
  }

  QpIterate warm_start(const CondensedQp& qp) const;
  Attempt solve_dense(const CondensedQp& qp, const QpIterate& start) const;
  Attempt solve_ipopt(const CondensedQp& qp, const QpIterate& start) const;
  void finish(const CondensedQp& qp, const Attempt& attempt, MpcResult& r);
  void use_inputs(const CondensedQp& qp, const Eigen::VectorXd& u, MpcResult& r) const;

  void fill_prediction(const CondensedQp& qp, const Eigen::VectorXd& u, MpcResult& r) const {
    const Eigen::VectorXd xs = qp.free_response + qp.Gamma * u;
    r.predicted.resize(qp.horizon);
    for (int k = 0; k < qp.horizon; ++k) {
      r.predicted[k] = vehicle::from_vector(xs.segment<kStateSize>(kStateSize * k));
    }
  }

  void fallback(MpcResult& r, const CondensedQp* qp) {
    ++stats.failures;
    const int n = config.horizon_steps;
    if (have_previous && cycles_since_previous < n) {
      r.fallback = FallbackKind::kShiftedPrevious;
      ++stats.fallback_shifted;
      r.inputs.resize(n);
      for (int k = 0; k < n; ++k) {
        const int src = std::min(k + cycles_since_previous, n - 1);
        r.inputs[k] = {previous.z(kInputSize * src), previous.z(kInputSize * src + 1)};
      }
    } else {
      r.fallback = FallbackKind::kBraking;
      ++stats.fallback_braking;
      const vehicle::Input brake{-config.fallback_decel_mps2, last_command.steer_rad};
      r.inputs.assign(n, brake);
    }
    for (vehicle::Input& u : r.inputs) {
      u = clamp_input(u, vehicle);
    }
    r.command = r.inputs.front();
    if (qp != nullptr) {
      Eigen::VectorXd u(qp->n_u);
      for (int k = 0; k < n; ++k) {
        u(kInputSize * k) = r.inputs[k].ax_mps2;
        u(kInputSize * k + 1) = r.inputs[k].steer_rad;
      }
      fill_prediction(*qp, u, r);
    }
    ++cycles_since_previous;
  }
};

QpIterate MpcController::Impl::warm_start(const CondensedQp& qp) const {
  QpIterate start;
  start.z = Eigen::VectorXd::Zero(qp.n_z());
  if (!have_previous || !config.warm_start || previous.z.size() != qp.n_z()) {
    return start;
  }
  const int n = qp.horizon;
  const int shift = std::min(cycles_since_previous, n - 1);
  // Shift by whole stages; repeat the last stage.
  auto shift_blocks = [n, shift](const Eigen::VectorXd& v, int offset, int block, Eigen::VectorXd& out) {
    for (int k = 0; k < n; ++k) {
      const int src = std::min(k + shift, n - 1);
      out.segment(offset + block * k, block) = v.segment(offset + block * src, block);
    }
  };
  shift_blocks(previous.z, 0, kInputSize, start.z);
  shift_blocks(previous.z, qp.n_u, kSoftPerStage, start.z);
  if (previous.has_duals()) {
    start.z_lower.resize(qp.n_z());
    start.z_upper.resize(qp.n_z());
    start.lambda.resize(qp.n_rows());
    shift_blocks(previous.z_lower, 0, kInputSize, start.z_lower);
    shift_blocks(previous.z_lower, qp.n_u, kSoftPerStage, start.z_lower);
    shift_blocks(previous.z_upper, 0, kInputSize, start.z_upper);
    shift_blocks(previous.z_upper, qp.n_u, kSoftPerStage, start.z_upper);
    shift_blocks(previous.lambda, 0, 2 * kSoftPerStage, start.lambda);
  }
  // Keep the primal start inside the bounds of this problem.
  for (int i = 0; i < qp.n_u; ++i) {
    start.z(i) = std::clamp(start.z(i), qp.u_lower(i), qp.u_upper(i));
  }
  return start;
}

// The dense interior point (dense_qp_solver.hpp): screening with the previous set as a hint, rounds until no
// left-out constraint is violated.
Attempt MpcController::Impl::solve_dense(const CondensedQp& qp, const QpIterate& start) const {
  DenseQpOptions options;
  options.max_iterations = config.max_iterations;
  options.tolerance = config.tolerance;
  options.screening_fraction = config.screening_fraction;
  options.deadline_s = config.real_time ? std::max(config.deadline_s, 1e-9) : 0.0;
  const DenseQpResult d = solve_qp_dense(qp, start.z.head(qp.n_u), shifted_included(qp), options);
  Attempt a;
  a.raw_status = static_cast<int>(d.status);
  a.iterations = d.iterations;
  a.rounds = d.rounds;
  a.objective = d.objective;
  a.included = d.included;
  a.unchecked_constraints = d.unchecked_violations;
  a.solution.z.resize(qp.n_z());
  a.solution.z << d.u, d.slacks;
  switch (d.status) {
    case DenseQpStatus::kSolved:
      a.outcome = Outcome::kSolved;
      break;
    case DenseQpStatus::kMaxIterations:
      a.outcome = Outcome::kMaxIterations;
      break;
    case DenseQpStatus::kDeadline:
      a.outcome = Outcome::kDeadline;
      break;
    case DenseQpStatus::kNumericalError:
      a.outcome = Outcome::kError;
      a.message = "dense QP solver: a Newton system could not be factorised";
      break;
  }
  return a;
}

// Ipopt on the screened QP: the soft constraints near their bounds at the start (hysteresis for the previous
// set), then up to four rounds adding the left-out ones the solution violates.
Attempt MpcController::Impl::solve_ipopt(const CondensedQp& qp, const QpIterate& full_start) const {
  std::vector<char> included(qp.n_s, 0);
  {
    const Eigen::VectorXd values = soft_constraint_values(qp, full_start.z.head(qp.n_u));
    // Hysteresis: a constraint of the previous QP (shifted by the elapsed stages) stays in down to 5 % of the
    // threshold. A constraint entering with a zero multiplier costs the warm start several Ipopt iterations,
    // so the set must not flicker from cycle to cycle (measured on a steady arc: 9–12 iterations per solve
    // without the hysteresis, 4 with it).
    const std::vector<char> was = shifted_included(qp);
    for (int i = 0; i < qp.n_s; ++i) {
      const bool was_in = !was.empty() && was[static_cast<std::size_t>(i)] != 0;
      const double level = std::abs(values(i)) / qp.bound(i);
      included[i] = level >= config.screening_fraction || (was_in && level >= 0.05 * config.screening_fraction);
    }
  }
  Attempt a;
  QpSolution sol;
  for (;;) {
    ++a.rounds;
    a.included = included;
    std::vector<int> rows;
    for (int i = 0; i < qp.n_s; ++i) {
      if (included[i]) rows.push_back(i);
    }
    const CondensedQp reduced = select_rows(qp, rows);
    QpSolverOptions options;
    options.timed = config.real_time;
    options.deadline_s = config.deadline_s;
    options.max_iterations = config.max_iterations;
    options.tolerance = config.tolerance;
    sol = solve_qp_ipopt(reduced, reduced_start(qp, reduced, rows, full_start), options);
    a.iterations += sol.iterations;
    if (sol.iterate.z.size() != reduced.n_z()) {
      break;
    }
    a.solution = full_layout(qp, reduced, rows, sol.iterate);
    if (sol.raw_status != kSolveSucceeded && sol.raw_status != kSolvedToAcceptableLevel) {
      break;
    }
    const Eigen::VectorXd values = soft_constraint_values(qp, sol.iterate.z.head(qp.n_u));
    bool added = false;
    for (int i = 0; i < qp.n_s; ++i) {
      if (!included[i] && std::abs(values(i)) > config.screening_fraction * qp.bound(i)) {
        included[i] = 1;
        added = added || std::abs(values(i)) > qp.bound(i);
      }
    }
    if (!added || a.rounds >= config.screening_max_rounds) {
      break;
    }
  }
  a.raw_status = sol.raw_status;
  a.objective = sol.objective;
  if (a.solution.z.size() == qp.n_z()) {
    a.unchecked_constraints = left_out_violations(qp, a.included, a.solution.z.head(qp.n_u));
  }
  if (sol.raw_status == kSolveSucceeded) {
    a.outcome = Outcome::kSolved;
  } else if (sol.raw_status == kSolvedToAcceptableLevel) {
    a.outcome = Outcome::kAcceptable;
  } else if (sol.deadline_hit || sol.raw_status == kMaximumCpuTimeExceeded) {
    a.outcome = Outcome::kDeadline;
  } else if (sol.raw_status == kMaximumIterationsExceeded) {
    a.outcome = Outcome::kMaxIterations;
  } else {
    a.outcome = Outcome::kError;
    a.message = "Ipopt returned status " + std::to_string(sol.raw_status);
  }
  return a;
}

// The command and plan from inputs u (clamped into the actuator limits).
void MpcController::Impl::use_inputs(const CondensedQp& qp, const Eigen::VectorXd& u, MpcResult& r) const {
  r.inputs.resize(qp.horizon);
  for (int k = 0; k < qp.horizon; ++k) {
    r.inputs[k] = clamp_input({u(kInputSize * k), u(kInputSize * k + 1)}, vehicle);
  }
  r.command = r.inputs.front();
  fill_prediction(qp, u, r);
}

// Maps a backend's attempt to the result: a converged (or acceptable) solution is used; one stopped by the
// budget after some progress gives its last iterate; anything else falls back (shifted previous, braking).
void MpcController::Impl::finish(const CondensedQp& qp, const Attempt& a, MpcResult& r) {
  r.raw_status = a.raw_status;
  r.iterations = a.iterations;
  r.screening_rounds = a.rounds;
  r.message = a.message;
  switch (a.outcome) {
    case Outcome::kSolved:
      r.status = MpcStatus::kSolved;
      break;
    case Outcome::kAcceptable:
      r.status = MpcStatus::kSolvedAcceptable;
      ++stats.acceptable;
      break;
    case Outcome::kDeadline:
      r.status = MpcStatus::kDeadline;
      r.message = "wall-clock deadline reached (real-time mode)";
      break;
    case Outcome::kMaxIterations:
      r.status = MpcStatus::kMaxIterations;
      r.message = "iteration limit reached";
      break;
    case Outcome::kError:
      r.status = MpcStatus::kSolverError;
      break;
  }
  const bool have_point = a.solution.z.size() == qp.n_z() && a.solution.z.allFinite();
  bool usable = r.status == MpcStatus::kSolved || r.status == MpcStatus::kSolvedAcceptable;
  if (usable && !have_point) {
    usable = false;
    r.status = MpcStatus::kSolverError;
    r.message = "solver returned a non-finite solution";
  }
  // A solve stopped by the budget after some progress: its iterate (within the input bounds, the soft
  // constraints carried by slacks) is the freshest plan there is.
  const bool stopped_early = r.status == MpcStatus::kDeadline || r.status == MpcStatus::kMaxIterations;
  if (!usable && stopped_early && r.iterations > 0 && have_point) {
    ++stats.failures;
    ++stats.fallback_last_iterate;
    r.fallback = FallbackKind::kLastIterate;
    use_inputs(qp, a.solution.z.head(qp.n_u), r);
    r.unchecked_constraints = a.unchecked_constraints;
    // Without any earlier solution it also starts the next solve: restarting cold would stop again. An
    // earlier converged solution stays the start: chaining unconverged iterates drifts.
    if (!have_previous) {
      previous = a.solution;
      previous_included = a.included;
      have_previous = true;
      cycles_since_previous = 1;
    } else {
      ++cycles_since_previous;
    }
  } else if (usable) {
    use_inputs(qp, a.solution.z.head(qp.n_u), r);
    r.cost = a.objective;
    r.max_slack = qp.n_s > 0 ? a.solution.z.tail(qp.n_s).maxCoeff() : 0.0;
    r.unchecked_constraints = a.unchecked_constraints;
    previous = a.solution;
    previous_included = a.included;
    have_previous = true;
    cycles_since_previous = 1;
  } else {
    fallback(r, &qp);
  }
  stats.unchecked_solves += r.unchecked_constraints > 0 ? 1 : 0;
}

MpcController::MpcController(const MpcConfig& config, const vehicle::VehicleParams& vehicle)
    : impl_(std::make_unique<Impl>()) {
  impl_->config = config;
  impl_->vehicle = vehicle;
  if (config.solver == MpcSolver::kIpopt) {
    prepare_ipopt();
  }
}

MpcController::~MpcController() = default;
MpcController::MpcController(MpcController&&) noexcept = default;
MpcController& MpcController::operator=(MpcController&&) noexcept = default;

void MpcController::reset() {
  impl_->have_previous = false;
  impl_->previous = QpIterate{};
  impl_->previous_included.clear();
  impl_->cycles_since_previous = 0;
  impl_->last_command = vehicle::Input{};
  impl_->stats = MpcStatistics{};
}

const MpcStatistics& MpcController::statistics() const { return impl_->stats; }
const MpcConfig& MpcController::config() const { return impl_->config; }
void MpcController::set_deadline_s(double deadline_s) {
  impl_->config.real_time = true;
  impl_->config.deadline_s = deadline_s;
  if (impl_->config.solver == MpcSolver::kIpopt) {
    prepare_ipopt();
  }
}

MpcResult MpcController::solve(const vehicle::State& state, const std::vector<ReferenceSample>& reference) {
  Impl& m = *impl_;
  const auto t0 = std::chrono::steady_clock::now();  // measured for the report only
  ++m.stats.solves;
  MpcResult r;
  Eigen::MatrixXd ref;
  if (!finite(state) || !sample_reference(reference, m.config.horizon_steps, m.config.step_s, state.yaw_rad, ref)) {
    r.status = MpcStatus::kInvalidInput;
    r.message = "non-finite state, or reference with fewer than two finite samples at increasing times";
    m.fallback(r, nullptr);
  } else {
    // 1. Condensed QP, linearised along the reference or about the current state.
    const CondensedQp qp =
        build_condensed_qp(state, ref.bottomRows(m.config.horizon_steps).leftCols(3),
                           operating_points(state, ref, m.config.linearization), m.config, m.vehicle, &m.models);
    // 2. Warm start from the shifted previous solution (full size: every soft constraint has a slot).
    const QpIterate start = m.warm_start(qp);
    // 3. Solve (with constraint screening), 4. map the outcome to the command or a fallback.
    const Attempt attempt = m.config.solver == MpcSolver::kDense ? m.solve_dense(qp, start) : m.solve_ipopt(qp, start);
    m.finish(qp, attempt, r);
  }
  m.last_command = r.command;
  r.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

void load(config::Section section, MpcConfig& c) {
  using config::Range;
  section.read("horizon_steps", c.horizon_steps, Range::closed(1, 200));
  section.read("step_s", c.step_s, Range{0.0, 1.0, true, false});
  section.read("weight_vx", c.weight_vx, Range::non_negative());
  section.read("weight_x", c.weight_x, Range::non_negative());
  section.read("weight_y", c.weight_y, Range::non_negative());
  section.read("weight_ax", c.weight_ax, Range::positive());
  section.read("weight_steer", c.weight_steer, Range::positive());
  section.read("slack_weight_linear", c.slack_weight_linear, Range::non_negative());
  section.read("slack_weight_quadratic", c.slack_weight_quadratic, Range::positive());
  std::string solver = to_string(c.solver);
  section.read("solver", solver, {"dense", "ipopt"});
  c.solver = solver == "ipopt" ? MpcSolver::kIpopt : MpcSolver::kDense;
  section.read("real_time", c.real_time);
  section.read("deadline_s", c.deadline_s, Range::non_negative());
  section.read("max_iterations", c.max_iterations, Range::closed(1, 10000));
  section.read("tolerance", c.tolerance, Range::positive());
  section.read("warm_start", c.warm_start);
  section.read("screening_fraction", c.screening_fraction, Range::unit());
  section.read("screening_max_rounds", c.screening_max_rounds, Range::closed(1, 100));
  section.read("fallback_decel_mps2", c.fallback_decel_mps2, Range::positive());
  std::string linearization = to_string(c.linearization);
  section.read("linearization", linearization, {"reference", "current"});
  c.linearization = linearization == "current" ? Linearization::kCurrent : Linearization::kReference;
}

}  // namespace iaplan::control
