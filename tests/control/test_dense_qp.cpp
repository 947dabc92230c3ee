// The dense interior-point QP solver (control/dense_qp_solver.cpp) against Ipopt on the condensed MPC QPs
// of the situations the closed loop meets: a gentle lane change (no constraint active), a tight arc at speed
// (slip and yaw-rate constraints active), hard braking (the a_x bound active), a disturbed state (soft
// constraints violated: slacks positive), and random perturbations of each. Both solve the whole QP (every soft
// constraint); the solutions must agree to the tolerances stated below.
#include "control/condensed_qp.hpp"
#include "control/dense_qp_solver.hpp"
#include "control/ipopt_qp_solver.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace iaplan::control {
namespace {

using vehicle::State;
using vehicle::VehicleParams;

// A reference along a circle of `radius` (0: straight) at `speed`, with a lateral offset `shift` reached by a
// quintic over `shift_time_s` and a speed change `accel`, starting at the origin heading +x.
std::vector<ReferenceSample> reference(double speed, double radius, double shift, double accel,
                                       double shift_time_s = 3.0) {
  std::vector<ReferenceSample> ref;
  double s = 0.0;
  for (int i = 0; i <= 50; ++i) {
    const double t = 0.1 * i;
    const double v = std::max(0.0, speed + accel * t);
    s = speed * t + 0.5 * accel * t * t;
    if (speed + accel * t < 0.0) s = speed * speed / (-2.0 * accel);
    const double tau = std::min(1.0, t / shift_time_s);
    const double y_shift = shift * tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
    double x = s, y = y_shift, h = 0.0;
    if (radius > 0.0) {
      const double a = s / radius;
      x = (radius - y_shift) * std::sin(a);
      y = radius - (radius - y_shift) * std::cos(a);
      h = a;
    }
    ref.push_back({t, x, y, v, h});
  }
  return ref;
}

CondensedQp make_qp(const State& state, const std::vector<ReferenceSample>& ref, const MpcConfig& cfg) {
  const VehicleParams p;
  Eigen::MatrixXd sampled;
  EXPECT_TRUE(sample_reference(ref, cfg.horizon_steps, cfg.step_s, state.yaw_rad, sampled));
  return build_condensed_qp(state, sampled.bottomRows(cfg.horizon_steps).leftCols(3),
                            operating_points(state, sampled, cfg.linearization), cfg, p);
}

struct Case {
  const char* name;
  State state;
  std::vector<ReferenceSample> ref;
};

std::vector<Case> cases() {
  std::vector<Case> out;
  State cruise;
  cruise.vx_mps = 25.0;
  out.push_back({"lane change", cruise, reference(25.0, 0.0, 3.5, 0.0)});
  out.push_back({"tight arc", cruise, reference(25.0, 60.0, 0.0, 0.0)});
  out.push_back({"quick lane change", cruise, reference(25.0, 0.0, 3.5, 0.0, 1.5)});
  out.push_back({"braking", cruise, reference(25.0, 0.0, 0.0, -8.0)});
  State kicked = cruise;
  kicked.vy_mps = 1.2;
  kicked.yaw_rate_radps = 0.35;
  out.push_back({"disturbed", kicked, reference(25.0, 0.0, -3.5, 1.0)});
  State slow;
  slow.vx_mps = 3.0;
  out.push_back({"slow swerve", slow, reference(3.0, 0.0, 2.0, -1.0)});
  // Random perturbations of the state (seeded).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int k = 0; k < 30; ++k) {
    State s;
    s.vx_mps = 15.0 + 10.0 * (0.5 + 0.5 * unit(rng));
    s.vy_mps = 0.5 * unit(rng);
    s.yaw_rad = 0.05 * unit(rng);
    s.yaw_rate_radps = 0.2 * unit(rng);
    s.y_m = 0.5 * unit(rng);
    out.push_back(
        {"random", s,
         reference(s.vx_mps, k % 3 == 0 ? 100.0 : 0.0, 3.5 * unit(rng), 3.0 * unit(rng), 3.0 + 1.5 * unit(rng))});
  }
  return out;
}

// Both backends on the whole QP; the objectives agree to 1e-6 relative, the iterates in the objective's metric
// (‖Δz‖²_H ≤ 8e-6 relative) and every input to 1e-3 (m/s², rad).
TEST(DenseQp, AgreesWithIpoptOnMpcQps) {
  MpcConfig cfg;
  int constrained = 0;
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    const CondensedQp qp = make_qp(c.state, c.ref, cfg);
    DenseQpOptions dense;
    dense.tolerance = 1e-9;
    dense.max_iterations = 100;
    const DenseQpResult d = solve_qp_dense(qp, Eigen::VectorXd::Zero(qp.n_u), {}, dense);
    ASSERT_EQ(d.status, DenseQpStatus::kSolved);
    EXPECT_EQ(d.unchecked_violations, 0);
    constrained += d.iterations > 0 ? 1 : 0;
    QpIterate start;
    start.z = Eigen::VectorXd::Zero(qp.n_z());
    QpSolverOptions ipopt;
    ipopt.deadline_s = 60.0;
    ipopt.max_iterations = 500;
    ipopt.tolerance = 1e-10;
    const QpSolution i = solve_qp_ipopt(qp, start, ipopt);
    ASSERT_EQ(i.raw_status, 0);
    Eigen::VectorXd z(qp.n_z());
    z << d.u, d.slacks;
    const double fd = qp.objective(z);
    const double fi = qp.objective(i.iterate.z);
    EXPECT_NEAR(fd, fi, 1e-6 * std::max(1.0, std::abs(fi)));
    // Where the objective is flat the inputs of two near-optimal points may differ more than their objectives
    // do (the steering of inputs 35-39 differs by 1.5e-4 rad between a GCC and a Clang build), so they are
    // compared in the objective's own metric: for a convex QP, f(z) − f* ≥ ½‖z − z*‖²_H at any feasible z,
    // hence two points within ε of f* are within (2√(2ε))² = 8ε of each other in ‖·‖²_H.
    const Eigen::VectorXd dz = z - i.iterate.z;
    const double eps = 1e-6 * std::max(1.0, std::abs(fi));
    EXPECT_LE(dz.dot(qp.hessian() * dz), 8.0 * eps);
    for (int k = 0; k < qp.n_u; ++k) {
      EXPECT_NEAR(d.u(k), i.iterate.z(k), 1e-3) << "input " << k;
    }
  }
  // The cases do exercise the interior point (active constraints), not only the unconstrained minimiser.
  EXPECT_GE(constrained, 4);
}

// The unconstrained minimiser is returned without iterating when nothing is active.
TEST(DenseQp, GentleLaneChangeNeedsNoIteration) {
  MpcConfig cfg;
  State s;
  s.vx_mps = 20.0;
  const CondensedQp qp = make_qp(s, reference(20.0, 0.0, 3.5, 0.0, 4.5), cfg);
  const DenseQpResult d = solve_qp_dense(qp, Eigen::VectorXd::Zero(qp.n_u), {}, DenseQpOptions{});
  EXPECT_EQ(d.status, DenseQpStatus::kSolved);
  EXPECT_EQ(d.iterations, 0);
  EXPECT_EQ(d.slacks.maxCoeff(), 0.0);
}

// Screening never returns the minimiser of a part of the QP: with the screening as tight as it gets (only
// constraints already violated enter), the answer equals the unscreened one.
TEST(DenseQp, ScreeningGivesTheWholeQpsMinimiser) {
  MpcConfig cfg;
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    const CondensedQp qp = make_qp(c.state, c.ref, cfg);
    DenseQpOptions all;
    all.screening_fraction = 0.0;
    all.tolerance = 1e-10;
    all.max_iterations = 200;
    DenseQpOptions tight = all;
    tight.screening_fraction = 1.0;
    const DenseQpResult a = solve_qp_dense(qp, Eigen::VectorXd::Zero(qp.n_u), {}, all);
    const DenseQpResult t = solve_qp_dense(qp, Eigen::VectorXd::Zero(qp.n_u), {}, tight);
    ASSERT_EQ(a.status, DenseQpStatus::kSolved);
    ASSERT_EQ(t.status, DenseQpStatus::kSolved);
    EXPECT_EQ(t.unchecked_violations, 0);
    EXPECT_LE((a.u - t.u).cwiseAbs().maxCoeff(), 1e-5);
  }
}

// The iteration budget is the only budget: one iteration on an active QP stops with kMaxIterations and a
// finite iterate inside the box, and counts the left-out constraints that iterate violates.
TEST(DenseQp, IterationBudgetStopsTheSolve) {
  MpcConfig cfg;
  State s;
  s.vx_mps = 25.0;
  const CondensedQp qp = make_qp(s, reference(25.0, 60.0, 0.0, 0.0), cfg);
  DenseQpOptions one;
  one.max_iterations = 1;
  const DenseQpResult d = solve_qp_dense(qp, Eigen::VectorXd::Zero(qp.n_u), {}, one);
  EXPECT_EQ(d.status, DenseQpStatus::kMaxIterations);
  EXPECT_EQ(d.iterations, 1);
  ASSERT_TRUE(d.u.allFinite());
  for (int k = 0; k < qp.n_u; ++k) {
    EXPECT_GE(d.u(k), qp.u_lower(k));
    EXPECT_LE(d.u(k), qp.u_upper(k));
  }
  // The same problem and start give the same iterate, bit for bit.
  const DenseQpResult again = solve_qp_dense(qp, Eigen::VectorXd::Zero(qp.n_u), {}, one);
  EXPECT_EQ((d.u - again.u).cwiseAbs().maxCoeff(), 0.0);
}

}  // namespace
}  // namespace iaplan::control
