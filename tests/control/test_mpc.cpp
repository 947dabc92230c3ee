#include "iaplan/control/mpc.hpp"

#include "control/condensed_qp.hpp"
#include "iaplan/common/error.hpp"
#include "iaplan/config/reader.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

namespace iaplan::control {
namespace {

using vehicle::Input;
using vehicle::State;
using vehicle::VehicleParams;

// Lateral offset of the standard quintic lane change: H(10τ³ − 15τ⁴ + 6τ⁵), τ = (t − t0)/T clamped to [0, 1].
double lane_change_y(double t, double t0, double height, double duration) {
  const double tau = std::clamp((t - t0) / duration, 0.0, 1.0);
  return height * tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
}

// Reference seen at absolute time `now`: samples every 0.1 s for 5 s, constant speed along +x from x = 0 at
// t = 0, lateral lane change of `height` over `duration` starting at t0.
std::vector<ReferenceSample> lane_change_reference(double now, double speed, double t0, double height,
                                                   double duration) {
  std::vector<ReferenceSample> ref;
  for (int i = 0; i <= 50; ++i) {
    const double t = now + 0.1 * i;
    ref.push_back({0.1 * i, speed * t, lane_change_y(t, t0, height, duration), speed});
  }
  return ref;
}

// Correctness tests must not depend on timing: a generous deadline (the deadline has its own test).
MpcConfig untimed() {
  MpcConfig c;
  c.deadline_s = 5.0;
  return c;
}

TEST(Mpc, StraightReferenceGivesZeroSteering) {
  MpcController mpc(untimed(), VehicleParams{});
  State s;
  s.vx_mps = 20.0;
  const MpcResult r = mpc.solve(s, lane_change_reference(0.0, 20.0, 100.0, 0.0, 4.5));
  ASSERT_TRUE(r.ok()) << to_string(r.status) << " " << r.message;
  EXPECT_EQ(r.status, MpcStatus::kSolved);
  for (const Input& u : r.inputs) {
    EXPECT_NEAR(u.steer_rad, 0.0, 1e-6);
    EXPECT_NEAR(u.ax_mps2, 0.0, 1e-4);
  }
}

TEST(Mpc, LeftLaneChangeSteersLeftFirst) {
  MpcController mpc(untimed(), VehicleParams{});
  State s;
  s.vx_mps = 20.0;
  const MpcResult r = mpc.solve(s, lane_change_reference(0.0, 20.0, 0.0, 3.5, 4.5));
  ASSERT_TRUE(r.ok()) << to_string(r.status);
  EXPECT_GT(r.command.steer_rad, 0.0);
  // A right lane change mirrors it.
  MpcController right(untimed(), VehicleParams{});
  const MpcResult m = right.solve(s, lane_change_reference(0.0, 20.0, 0.0, -3.5, 4.5));
  ASSERT_TRUE(m.ok());
  EXPECT_NEAR(m.command.steer_rad, -r.command.steer_rad, 1e-6);
}

struct ClosedLoop {
  double rms_lateral_error_m = 0.0;
  int fallbacks = 0;
  double max_abs_steer = 0.0;
  bool bounds_ok = true;
  std::string violation;
};

// Runs the MPC at 10 Hz on the nonlinear plant for a lane change starting at t = 1 s.
ClosedLoop run_lane_change(double speed, State start, double duration_s = 8.0) {
  const VehicleParams p;
  MpcConfig cfg = untimed();  // timing must not decide a correctness test
  MpcController mpc(cfg, p);
  ClosedLoop out;
  State s = start;
  double sum_sq = 0.0;
  int n = 0;
  for (double t = 0.0; t < duration_s - 1e-9; t += 0.1) {
    const MpcResult r = mpc.solve(s, lane_change_reference(t, speed, 1.0, 3.5, 4.5));
    out.fallbacks += r.ok() ? 0 : 1;
    const Input u = r.command;
    out.max_abs_steer = std::max(out.max_abs_steer, std::abs(u.steer_rad));
    auto check = [&](bool ok, const char* what) {
      if (!ok && out.bounds_ok) {
        out.bounds_ok = false;
        out.violation = std::string(what) + " at t=" + std::to_string(t);
      }
    };
    check(u.ax_mps2 >= p.min_accel_mps2 && u.ax_mps2 <= p.max_accel_mps2, "a_x");
    check(std::abs(u.steer_rad) <= p.max_steer_rad, "steering");
    check(std::abs(s.yaw_rate_radps) <= vehicle::yaw_rate_limit_radps(s.vx_mps, p), "yaw rate");
    check(std::abs(vehicle::front_slip_rad(s, u, p)) <= vehicle::front_slip_limit_rad(p), "front slip");
    check(std::abs(vehicle::rear_slip_rad(s, p)) <= vehicle::rear_slip_limit_rad(p), "rear slip");
    s = vehicle::step_plant(s, u, 0.1, p);
    const double e = s.y_m - lane_change_y(t + 0.1, 1.0, 3.5, 4.5);
    sum_sq += e * e;
    ++n;
  }
  out.rms_lateral_error_m = std::sqrt(sum_sq / n);
  return out;
}

TEST(Mpc, TracksLaneChangeOnNonlinearPlantAt20And30) {
  for (double v : {20.0, 30.0}) {
    State s;
    s.vx_mps = v;
    const ClosedLoop r = run_lane_change(v, s);
    EXPECT_EQ(r.fallbacks, 0) << v;
    EXPECT_LE(r.rms_lateral_error_m, 0.10) << v;
    EXPECT_TRUE(r.bounds_ok) << v << ": " << r.violation;
    EXPECT_GT(r.max_abs_steer, 0.0);
  }
}

TEST(Mpc, TracksCircularArcWithOneLinearisationPerSolve) {
  // Left-hand arc of radius 150 m at 25 m/s (lateral acceleration 4.2 m/s²), starting straight: the model is
  // linearised about the current yaw each cycle; the receding horizon absorbs the heading change.
  const VehicleParams p;
  MpcController mpc(untimed(), p);
  const double radius = 150.0;
  const double v = 25.0;
  State s;
  s.vx_mps = v;
  double sum_sq = 0.0;
  int fallbacks = 0;
  int late_iterations = 0;
  for (int k = 0; k < 100; ++k) {
    std::vector<ReferenceSample> ref;
    for (int i = 0; i <= 50; ++i) {
      const double a = v * 0.1 * (k + i) / radius;
      ref.push_back({0.1 * i, radius * std::sin(a), radius - radius * std::cos(a), v});
    }
    const MpcResult r = mpc.solve(s, ref);
    fallbacks += r.ok() ? 0 : 1;
    if (k >= 50) {
      late_iterations += r.iterations;
    }
    s = vehicle::step_plant(s, r.command, 0.1, p);
    const double e = std::hypot(s.x_m, s.y_m - radius) - radius;
    sum_sq += e * e;
  }
  EXPECT_EQ(fallbacks, 0);
  EXPECT_LE(std::sqrt(sum_sq / 100), 0.05);
  EXPECT_GT(s.yaw_rad, 1.5);  // 10 s at 25 m/s on R = 150 m: 1.67 rad of heading change
  // On the steady arc half of the soft constraints are near their bounds; the screened set must stay stable
  // so that warm starts remain cheap (a flickering set costs 9–12 Ipopt iterations per solve).
  EXPECT_LE(late_iterations / 50.0, 6.0);
}

TEST(Mpc, StartsFromStandstill) {
  // The linear model clamps vx at 1 m/s and the plant is kinematic at low speed; the MPC must still solve
  // and follow an accelerating reference from rest.
  const VehicleParams p;
  MpcController mpc(untimed(), p);
  State s;
  int fallbacks = 0;
  for (int k = 0; k < 30; ++k) {
    std::vector<ReferenceSample> ref;
    for (int i = 0; i <= 50; ++i) {
      const double t = 0.1 * (k + i);
      ref.push_back({0.1 * i, t * t, 0.0, 2.0 * t});  // 2 m/s² from rest
    }
    const MpcResult r = mpc.solve(s, ref);
    fallbacks += r.ok() ? 0 : 1;
    s = vehicle::step_plant(s, r.command, 0.1, p);
  }
  EXPECT_EQ(fallbacks, 0);
  EXPECT_NEAR(s.vx_mps, 6.0, 0.3);
  EXPECT_NEAR(s.x_m, 9.0, 0.5);
  EXPECT_NEAR(s.y_m, 0.0, 1e-6);
}

TEST(Mpc, LateralVelocityKickStaysSolvable) {
  const VehicleParams p;
  MpcConfig cfg = untimed();
  MpcController mpc(cfg, p);
  State s;
  s.vx_mps = 20.0;
  s.vy_mps = 1.0;  // rear slip ≈ 0.05 rad, far outside its bound (≈ 0.0187 rad)
  EXPECT_GT(std::abs(vehicle::rear_slip_rad(s, p)), vehicle::rear_slip_limit_rad(p));
  const MpcResult r = mpc.solve(s, lane_change_reference(0.0, 20.0, 100.0, 0.0, 4.5));
  EXPECT_TRUE(r.ok()) << to_string(r.status) << " raw " << r.raw_status;
  // And the closed loop recovers.
  State x = s;
  for (int k = 0; k < 30; ++k) {
    const MpcResult step = mpc.solve(x, lane_change_reference(0.1 * k, 20.0, 100.0, 0.0, 4.5));
    EXPECT_TRUE(step.ok());
    x = vehicle::step_plant(x, step.command, 0.1, p);
  }
  EXPECT_LT(std::abs(x.vy_mps), 0.05);
  EXPECT_LT(std::abs(x.y_m), 0.3);
}

TEST(Mpc, SoftConstraintsKeepHardInfeasibleStateSolvable) {
  // At 10 m/s with vy = 6 m/s the front slip bound of stage 0 would need δ_0 ≥ 0.56 rad > δ_max: with hard
  // state constraints the QP would be infeasible; the slack absorbs the violation.
  const VehicleParams p;
  MpcConfig cfg = untimed();
  MpcController mpc(cfg, p);
  State s;
  s.vx_mps = 10.0;
  s.vy_mps = 6.0;
  const MpcResult r = mpc.solve(s, lane_change_reference(0.0, 10.0, 100.0, 0.0, 4.5));
  EXPECT_TRUE(r.ok()) << to_string(r.status) << " raw " << r.raw_status;
  EXPECT_GT(r.max_slack, 0.01);
  EXPECT_LE(std::abs(r.command.steer_rad), p.max_steer_rad);
  // Constraint screening (the default) gives the solution of the full QP, here with active soft constraints.
  MpcConfig all = cfg;
  all.screening_fraction = 0.0;
  MpcController full(all, p);
  const MpcResult f = full.solve(s, lane_change_reference(0.0, 10.0, 100.0, 0.0, 4.5));
  ASSERT_TRUE(f.ok());
  EXPECT_NEAR(f.command.steer_rad, r.command.steer_rad, 1e-5);
  EXPECT_NEAR(f.command.ax_mps2, r.command.ax_mps2, 1e-4);
  EXPECT_NEAR(f.max_slack, r.max_slack, 1e-5);
}

TEST(Mpc, CondensedPredictionMatchesModelSimulation) {
  const VehicleParams p;
  State s;
  s.vx_mps = 25.0;
  s.vy_mps = 0.2;
  s.yaw_rad = 0.1;
  s.yaw_rate_radps = 0.02;
  MpcConfig cfg;
  cfg.horizon_steps = 10;
  Eigen::MatrixXd ref = Eigen::MatrixXd::Zero(10, 3);
  const CondensedQp qp = build_condensed_qp(s, ref, cfg, p);
  const vehicle::AffineModel m = vehicle::discretize_zoh(vehicle::linearize(s, Input{}, p), cfg.step_s);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> d(-0.05, 0.05);
  Eigen::VectorXd u(qp.n_u);
  for (int i = 0; i < qp.n_u; ++i) {
    u(i) = d(rng);
  }
  const Eigen::VectorXd xs = qp.free_response + qp.Gamma * u;
  vehicle::StateVector x = vehicle::to_vector(s);
  for (Eigen::Index k = 0; k < 10; ++k) {
    x = m.A * x + m.B * u.segment<2>(2 * k) + m.c;
    EXPECT_LT((x - xs.segment<6>(6 * k)).norm(), 1e-9) << k;
  }
}

TEST(Mpc, DerivativesHandedToIpoptMatchFiniteDifferences) {
  const VehicleParams p;
  State s;
  s.vx_mps = 18.0;
  s.vy_mps = 0.3;
  s.yaw_rate_radps = -0.05;
  s.yaw_rad = 0.2;
  MpcConfig cfg;
  cfg.horizon_steps = 8;
  Eigen::MatrixXd ref(8, 3);
  for (int k = 0; k < 8; ++k) {
    ref.row(k) << 19.0, 18.0 * 0.1 * (k + 1), 0.1 * k;
  }
  const CondensedQp qp = build_condensed_qp(s, ref, cfg, p);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> d(-0.2, 0.2);
  Eigen::VectorXd z(qp.n_z());
  for (int i = 0; i < qp.n_z(); ++i) {
    z(i) = d(rng) + (i >= qp.n_u ? 0.3 : 0.0);
  }
  const double h = 1e-6;
  const Eigen::VectorXd grad = qp.gradient(z);
  const Eigen::MatrixXd jac = qp.jacobian();
  const Eigen::MatrixXd hess = qp.hessian();
  for (int i = 0; i < qp.n_z(); ++i) {
    Eigen::VectorXd zp = z;
    Eigen::VectorXd zm = z;
    zp(i) += h;
    zm(i) -= h;
    const double fd = (qp.objective(zp) - qp.objective(zm)) / (2 * h);
    EXPECT_NEAR(grad(i), fd, 1e-5 * std::max(1.0, std::abs(fd))) << "gradient " << i;
    const Eigen::VectorXd gfd = (qp.constraints(zp) - qp.constraints(zm)) / (2 * h);
    EXPECT_LT((jac.col(i) - gfd).norm(), 1e-6) << "jacobian column " << i;
    const Eigen::VectorXd hfd = (qp.gradient(zp) - qp.gradient(zm)) / (2 * h);
    EXPECT_LT((hess.col(i) - hfd).norm(), 1e-4 * std::max(1.0, hfd.norm())) << "hessian column " << i;
  }
  // The sparse Jacobian Ipopt gets covers every non-zero of G (causality of the condensed rows).
  for (int r = 0; r < qp.n_s; ++r) {
    for (int c = qp.row_cols[r]; c < qp.n_u; ++c) {
      EXPECT_EQ(qp.G(r, c), 0.0) << r << "," << c;
    }
  }
  // Constraint rows: α_f at stage 0 depends only on δ_0 and the measured state.
  EXPECT_NEAR(qp.G(0, 1), 1.0, 1e-12);
  EXPECT_NEAR(qp.offset(0), -(0.3 + p.cg_to_front_m * -0.05) / 18.0, 1e-12);
}

TEST(Mpc, FallbackEngagesWithZeroDeadline) {
  const VehicleParams p;
  MpcConfig cfg;
  cfg.deadline_s = 0.0;
  MpcController mpc(cfg, p);
  State s;
  s.vx_mps = 20.0;
  const auto ref = lane_change_reference(0.0, 20.0, 0.0, 3.5, 4.5);
  // No previous solution: braking.
  const MpcResult a = mpc.solve(s, ref);
  EXPECT_EQ(a.status, MpcStatus::kDeadline);
  EXPECT_EQ(a.fallback, FallbackKind::kBraking);
  EXPECT_EQ(a.raw_status, 5);  // Ipopt User_Requested_Stop
  EXPECT_NEAR(a.command.ax_mps2, -cfg.fallback_decel_mps2, 1e-12);
  // With a previous solution: its shifted sequence.
  mpc.set_deadline_s(5.0);
  const MpcResult good = mpc.solve(s, ref);
  ASSERT_TRUE(good.ok());
  mpc.set_deadline_s(0.0);
  const MpcResult b = mpc.solve(s, ref);
  EXPECT_EQ(b.fallback, FallbackKind::kShiftedPrevious);
  EXPECT_NEAR(b.command.steer_rad, good.inputs[1].steer_rad, 1e-12);
  EXPECT_NEAR(b.command.ax_mps2, good.inputs[1].ax_mps2, 1e-12);
  EXPECT_NE(b.command.steer_rad, 0.0);
  const MpcResult c = mpc.solve(s, ref);
  EXPECT_NEAR(c.command.steer_rad, good.inputs[2].steer_rad, 1e-12);
  EXPECT_EQ(mpc.statistics().fallback_shifted, 2);
  EXPECT_EQ(mpc.statistics().fallback_braking, 1);
  EXPECT_EQ(mpc.statistics().failures, 3);
  // After the whole previous sequence is used up: braking, holding the last steering angle.
  for (int k = 0; k < cfg.horizon_steps; ++k) {
    mpc.solve(s, ref);
  }
  const MpcResult d = mpc.solve(s, ref);
  EXPECT_EQ(d.fallback, FallbackKind::kBraking);
  EXPECT_NEAR(d.command.steer_rad, good.inputs.back().steer_rad, 1e-12);
}

TEST(Mpc, StoppedSolveUsesItsLastIterate) {
  // One Ipopt iteration is not enough for the lane change from a cold start: the solve stops at the limit and
  // its iterate, newer than any previous solution, gives the command (steering towards the new lane).
  const VehicleParams p;
  MpcConfig cfg;
  cfg.deadline_s = 5.0;
  cfg.max_iterations = 1;
  MpcController mpc(cfg, p);
  State s;
  s.vx_mps = 20.0;
  const MpcResult r = mpc.solve(s, lane_change_reference(0.0, 20.0, 0.0, 3.5, 2.0));
  EXPECT_EQ(r.status, MpcStatus::kMaxIterations);
  EXPECT_EQ(r.fallback, FallbackKind::kLastIterate);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(mpc.statistics().fallback_last_iterate, 1);
  EXPECT_GE(r.command.steer_rad, -p.max_steer_rad);
  EXPECT_LE(r.command.steer_rad, p.max_steer_rad);
  EXPECT_GT(r.command.ax_mps2, -cfg.fallback_decel_mps2);  // not the braking fallback
  ASSERT_EQ(r.predicted.size(), static_cast<std::size_t>(cfg.horizon_steps));
}

TEST(Mpc, InvalidInputFallsBack) {
  MpcController mpc(MpcConfig{}, VehicleParams{});
  State s;
  s.vx_mps = std::nan("");
  const MpcResult r = mpc.solve(s, lane_change_reference(0.0, 20.0, 0.0, 3.5, 4.5));
  EXPECT_EQ(r.status, MpcStatus::kInvalidInput);
  EXPECT_EQ(r.fallback, FallbackKind::kBraking);
  State ok;
  ok.vx_mps = 10.0;
  EXPECT_EQ(mpc.solve(ok, {}).status, MpcStatus::kInvalidInput);
}

TEST(Mpc, WarmStartGivesSameSolutionAsColdStart) {
  const VehicleParams p;
  MpcConfig warm_cfg = untimed();
  MpcConfig cold_cfg = warm_cfg;
  cold_cfg.warm_start = false;
  MpcController warm(warm_cfg, p);
  MpcController cold(cold_cfg, p);
  State s;
  s.vx_mps = 20.0;
  for (int k = 0; k < 15; ++k) {
    const auto ref = lane_change_reference(0.1 * k, 20.0, 0.5, 3.5, 4.5);
    const MpcResult a = warm.solve(s, ref);
    const MpcResult b = cold.solve(s, ref);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_NEAR(a.command.steer_rad, b.command.steer_rad, 1e-5);
    EXPECT_NEAR(a.command.ax_mps2, b.command.ax_mps2, 1e-4);
    s = vehicle::step_plant(s, a.command, 0.1, p);
  }
}

TEST(Mpc, ConfigLoadNamesBadKeys) {
  auto doc = config::Document::from_string("mpc:\n  horizon_steps: 0\n  weight_steer: 0\n  Q1: 3\n", "m.yaml");
  MpcConfig c;
  load(doc.root().section("mpc"), c);
  try {
    doc.finish();
    FAIL();
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("mpc.horizon_steps"), std::string::npos) << m;
    EXPECT_NE(m.find("mpc.weight_steer"), std::string::npos) << m;
    EXPECT_NE(m.find("mpc.Q1"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace iaplan::control
