#include "iaplan/control/mpc.hpp"

#include "condensed_qp.hpp"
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

  // The soft constraint of the previous QP that row i of this one is warm-started from: same kind, stage
  // advanced by the cycles since the previous solution, the last stage repeated (as in warm_start()).
  int shifted_row(int i, int horizon) const {
    const int stage = std::min(i / kSoftPerStage + std::min(cycles_since_previous, horizon - 1), horizon - 1);
    return kSoftPerStage * stage + i % kSoftPerStage;
  }

  QpIterate warm_start(const CondensedQp& qp) const {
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

MpcController::MpcController(const MpcConfig& config, const vehicle::VehicleParams& vehicle)
    : impl_(std::make_unique<Impl>()) {
  impl_->config = config;
  impl_->vehicle = vehicle;
  prepare_ipopt();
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
void MpcController::set_deadline_s(double deadline_s) { impl_->config.deadline_s = deadline_s; }

MpcResult MpcController::solve(const vehicle::State& state, const std::vector<ReferenceSample>& reference) {
  Impl& m = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
  ++m.stats.solves;
  MpcResult r;
  Eigen::MatrixXd ref;
  if (!finite(state) || !sample_reference(reference, m.config.horizon_steps, m.config.step_s, state.yaw_rad, ref)) {
    r.status = MpcStatus::kInvalidInput;
    r.message = "non-finite state, or reference with fewer than two finite samples at increasing times";
    m.fallback(r, nullptr);
    m.last_command = r.command;
    r.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
  }

  // 1. Condensed QP, linearised along the reference or about the current state.
  const CondensedQp qp = build_condensed_qp(state, ref.bottomRows(m.config.horizon_steps).leftCols(3),
                                            operating_points(state, ref, m.config.linearization), m.config, m.vehicle);
  // 2. Warm start from the shifted previous solution (full size: every soft constraint has a slot).
  const QpIterate full_start = m.warm_start(qp);
  // 3. Constraint screening: keep the soft constraints that are near their bounds at the starting point; after
  //    the solve, add any left-out constraint the solution violates and solve again.
  std::vector<char> included(qp.n_s, 0);
  {
    const Eigen::VectorXd values = soft_constraint_values(qp, full_start.z.head(qp.n_u));
    // Hysteresis: a constraint of the previous QP (shifted by the elapsed stages) stays in down to 5 % of the
    // threshold. A constraint entering with a zero multiplier costs the warm start several Ipopt iterations,
    // so the set must not flicker from cycle to cycle (measured on a steady arc: 9–12 iterations per solve
    // without the hysteresis, 4 with it).
    const bool have_set = m.config.warm_start && m.have_previous && m.previous_included.size() == included.size();
    for (int i = 0; i < qp.n_s; ++i) {
      const bool was_in = have_set && m.previous_included[m.shifted_row(i, qp.horizon)];
      const double level = std::abs(values(i)) / qp.bound(i);
      included[i] = level >= m.config.screening_fraction || (was_in && level >= 0.05 * m.config.screening_fraction);
    }
  }
  QpSolution sol;
  QpIterate full_solution;
  std::vector<char> solved_included;  // the constraints of the last QP actually solved
  for (int round = 0;; ++round) {
    solved_included = included;
    std::vector<int> rows;
    for (int i = 0; i < qp.n_s; ++i) {
      if (included[i]) {
        rows.push_back(i);
      }
    }
    const CondensedQp reduced = select_rows(qp, rows);
    QpIterate start;
    start.z.resize(reduced.n_z());
    start.z.head(qp.n_u) = full_start.z.head(qp.n_u);
    const bool duals = full_start.has_duals();
    if (duals) {
      start.z_lower.resize(reduced.n_z());
      start.z_upper.resize(reduced.n_z());
      start.lambda.resize(reduced.n_rows());
      start.z_lower.head(qp.n_u) = full_start.z_lower.head(qp.n_u);
      start.z_upper.head(qp.n_u) = full_start.z_upper.head(qp.n_u);
    }
    for (Eigen::Index j = 0; j < reduced.n_s; ++j) {
      const Eigen::Index i = rows[j];
      start.z(qp.n_u + j) = full_start.z(qp.n_u + i);
      if (duals) {
        start.z_lower(qp.n_u + j) = full_start.z_lower(qp.n_u + i);
        start.z_upper(qp.n_u + j) = full_start.z_upper(qp.n_u + i);
        start.lambda(2 * j) = full_start.lambda(2 * i);
        start.lambda(2 * j + 1) = full_start.lambda(2 * i + 1);
      }
    }
    QpSolverOptions options;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    options.deadline_s = m.config.deadline_s - elapsed;
    options.max_iterations = m.config.max_iterations;
    options.tolerance = m.config.tolerance;
    sol = solve_qp_ipopt(reduced, start, options);
    r.iterations += sol.iterations;
    // Map the reduced solution back to the full layout. A left-out constraint is inactive: zero slack and row
    // multipliers, and the slack's bound multiplier ρ1 (stationarity in the slack: ρ1 + 2ρ2 s − λ_u + λ_l =
    // z_l). So a constraint that enters a later QP starts dual-consistent; with zero, every entering row costs
    // the warm start several Ipopt iterations (measured on a steady arc: 9 instead of 4 per solve).
    const QpIterate& red = sol.iterate;
    if (red.z.size() != reduced.n_z()) {
      break;
    }
    full_solution.z = Eigen::VectorXd::Zero(qp.n_z());
    full_solution.z_lower = Eigen::VectorXd::Zero(qp.n_z());
    full_solution.z_lower.tail(qp.n_s).setConstant(qp.rho1);
    full_solution.z_upper = Eigen::VectorXd::Zero(qp.n_z());
    full_solution.lambda = Eigen::VectorXd::Zero(qp.n_rows());
    full_solution.z.head(qp.n_u) = red.z.head(qp.n_u);
    full_solution.z_lower.head(qp.n_u) = red.z_lower.head(qp.n_u);
    full_solution.z_upper.head(qp.n_u) = red.z_upper.head(qp.n_u);
    for (Eigen::Index j = 0; j < reduced.n_s; ++j) {
      const Eigen::Index i = rows[j];
      full_solution.z(qp.n_u + i) = red.z(qp.n_u + j);
      full_solution.z_lower(qp.n_u + i) = red.z_lower(qp.n_u + j);
      full_solution.lambda(2 * i) = red.lambda(2 * j);
      full_solution.lambda(2 * i + 1) = red.lambda(2 * j + 1);
    }
    if (sol.raw_status != kSolveSucceeded && sol.raw_status != kSolvedToAcceptableLevel) {
      break;
    }
    const Eigen::VectorXd values = soft_constraint_values(qp, red.z.head(qp.n_u));
    bool added = false;
    for (int i = 0; i < qp.n_s; ++i) {
      if (!included[i] && std::abs(values(i)) > m.config.screening_fraction * qp.bound(i)) {
        included[i] = 1;
        added = added || std::abs(values(i)) > qp.bound(i);
      }
    }
    if (!added || round >= 3) {
      break;
    }
  }
  sol.iterate = full_solution;
  r.raw_status = sol.raw_status;

  // 4. Map the status: Solve_Succeeded and Solved_To_Acceptable_Level are used, everything else falls back.
  bool usable = false;
  if (sol.raw_status == kSolveSucceeded) {
    r.status = MpcStatus::kSolved;
    usable = true;
  } else if (sol.raw_status == kSolvedToAcceptableLevel) {
    r.status = MpcStatus::kSolvedAcceptable;
    ++m.stats.acceptable;
    usable = true;
  } else if (sol.deadline_hit || sol.raw_status == kMaximumCpuTimeExceeded) {
    r.status = MpcStatus::kDeadline;
    r.message = "wall-clock deadline reached";
  } else if (sol.raw_status == kMaximumIterationsExceeded) {
    r.status = MpcStatus::kMaxIterations;
    r.message = "iteration limit reached";
  } else {
    r.status = MpcStatus::kSolverError;
    r.message = "Ipopt returned status " + std::to_string(sol.raw_status);
  }
  if (usable && (sol.iterate.z.size() != qp.n_z() || !sol.iterate.z.allFinite())) {
    usable = false;
    r.status = MpcStatus::kSolverError;
    r.message = "solver returned a non-finite solution";
  }

  // A solve stopped by the deadline or the iteration limit after some progress: its iterate (within the input
  // bounds, the soft constraints carried by slacks) is the freshest plan there is.
  const bool stopped_early = r.status == MpcStatus::kDeadline || r.status == MpcStatus::kMaxIterations;
  const bool last_iterate =
      !usable && stopped_early && r.iterations > 0 && sol.iterate.z.size() == qp.n_z() && sol.iterate.z.allFinite();
  if (last_iterate) {
    ++m.stats.failures;
    ++m.stats.fallback_last_iterate;
    r.fallback = FallbackKind::kLastIterate;
    const Eigen::VectorXd u = sol.iterate.z.head(qp.n_u);
    r.inputs.resize(qp.horizon);
    for (int k = 0; k < qp.horizon; ++k) {
      r.inputs[k] = clamp_input({u(kInputSize * k), u(kInputSize * k + 1)}, m.vehicle);
    }
    r.command = r.inputs.front();
    m.fill_prediction(qp, u, r);
    // Without any earlier solution it also starts the next solve: after a cold start stopped by the deadline,
    // restarting cold would stop again (a lateral-velocity kick on a loaded machine: 5–6 of 30 solves late,
    // 1 with this). An earlier converged solution stays the start: when every solve is late
    // (a tight arc with a deadline of a third of the solve time), chaining unconverged iterates drifted off by
    // metres in 7 of 36 runs, restarting from the converged solution in 2.
    if (!m.have_previous) {
      m.previous = sol.iterate;
      m.previous_included = solved_included;
      m.have_previous = true;
      m.cycles_since_previous = 1;
    } else {
      ++m.cycles_since_previous;
    }
  } else if (usable) {
    const Eigen::VectorXd u = sol.iterate.z.head(qp.n_u);
    r.inputs.resize(qp.horizon);
    for (int k = 0; k < qp.horizon; ++k) {
      r.inputs[k] = clamp_input({u(kInputSize * k), u(kInputSize * k + 1)}, m.vehicle);
    }
    r.command = r.inputs.front();
    r.cost = sol.objective;
    r.max_slack = sol.iterate.z.tail(qp.n_s).maxCoeff();
    m.fill_prediction(qp, u, r);
    m.previous = sol.iterate;
    m.previous_included = solved_included;
    m.have_previous = true;
    m.cycles_since_previous = 1;
  } else {
    m.fallback(r, &qp);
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
  section.read("deadline_s", c.deadline_s, Range::non_negative());
  section.read("max_iterations", c.max_iterations, Range::closed(1, 10000));
  section.read("tolerance", c.tolerance, Range::positive());
  section.read("warm_start", c.warm_start);
  section.read("screening_fraction", c.screening_fraction, Range::unit());
  section.read("fallback_decel_mps2", c.fallback_decel_mps2, Range::positive());
  std::string linearization = to_string(c.linearization);
  section.read("linearization", linearization, {"reference", "current"});
  c.linearization = linearization == "current" ? Linearization::kCurrent : Linearization::kReference;
}

}  // namespace iaplan::control
