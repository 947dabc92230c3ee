#include "iaplan/common/error.hpp"
#include "iaplan/config/reader.hpp"
#include "iaplan/vehicle/bicycle.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace iaplan::vehicle {
namespace {

State run(State s, const Input& u, double duration_s, const VehicleParams& p) {
  const double dt = 0.1;
  for (double t = 0.0; t < duration_s - 1e-9; t += dt) {
    s = step_plant(s, u, dt, p);
  }
  return s;
}

TEST(Bicycle, UndersteerGradientOfTableOne) {
  const VehicleParams p;
  // K = m (l_r 2c_r − l_f 2c_f) / (L² 2c_f 2c_r), computed by hand for Table I.
  EXPECT_NEAR(understeer_gradient_s2pm2(p),
              1274.0 * (1.562 * 224000.0 - 1.016 * 170000.0) / (2.578 * 2.578 * 170000.0 * 224000.0), 1e-12);
  EXPECT_GT(understeer_gradient_s2pm2(p), 0.0);
}

TEST(Bicycle, SteadyStateYawRateMatchesUndersteerFormula) {
  const VehicleParams p;
  for (double v : {10.0, 20.0, 30.0}) {
    State s;
    s.vx_mps = v;
    const double delta = 0.005;
    // Hold the speed: cancel the vy·γ coupling with the acceleration command each step.
    for (int i = 0; i < 80; ++i) {
      const Input u{-s.vy_mps * s.yaw_rate_radps, delta};
      s = step_plant(s, u, 0.1, p);
    }
    const double expected = steady_state_yaw_rate_gain(s.vx_mps, p) * delta;
    EXPECT_NEAR(s.yaw_rate_radps, expected, 0.01 * std::abs(expected)) << "v=" << v;
    // Understeer: the gain at speed is below the kinematic (neutral-steer) value v/L.
    EXPECT_LT(s.yaw_rate_radps, s.vx_mps * delta / wheelbase_m(p));
    EXPECT_NEAR(side_slip_rad(s), steady_state_side_slip_rad(s.yaw_rate_radps / s.vx_mps, s.vx_mps, p),
                0.02 * std::abs(side_slip_rad(s)) + 1e-6);
  }
}

TEST(Bicycle, StraightLineStaysStraight) {
  const VehicleParams p;
  State s;
  s.vx_mps = 25.0;
  s.yaw_rad = 0.3;
  const State end = run(s, Input{0.5, 0.0}, 10.0, p);
  const double along = std::hypot(end.x_m, end.y_m);
  EXPECT_NEAR(std::atan2(end.y_m, end.x_m), 0.3, 1e-9);
  EXPECT_NEAR(end.yaw_rad, 0.3, 1e-12);
  EXPECT_NEAR(end.vy_mps, 0.0, 1e-12);
  EXPECT_NEAR(along, 25.0 * 10.0 + 0.5 * 0.5 * 100.0, 1e-6);
}

TEST(Bicycle, StartsFromRestAndStopsWithoutReversing) {
  const VehicleParams p;
  State s;
  s = run(s, Input{2.0, 0.2}, 3.0, p);
  EXPECT_TRUE(std::isfinite(s.x_m) && std::isfinite(s.yaw_rate_radps));
  EXPECT_NEAR(s.vx_mps, 6.0, 0.2);
  EXPECT_GT(s.yaw_rad, 0.0);
  s = run(s, Input{-6.0, 0.0}, 3.0, p);
  EXPECT_EQ(s.vx_mps, 0.0);
  const double x_stop = s.x_m;
  s = run(s, Input{-6.0, 0.1}, 1.0, p);
  EXPECT_EQ(s.x_m, x_stop);
}

TEST(Bicycle, SteeringLeftTurnsLeft) {
  const VehicleParams p;
  State s;
  s.vx_mps = 20.0;
  s = run(s, Input{0.0, 0.02}, 1.0, p);
  EXPECT_GT(s.yaw_rate_radps, 0.0);
  EXPECT_GT(s.y_m, 0.0);
  EXPECT_GT(front_slip_rad(s, Input{0.0, 0.02}, p), 0.0);  // front force points left
}

TEST(Bicycle, InputsAreClampedToActuatorLimits) {
  const VehicleParams p;
  State s;
  s.vx_mps = 10.0;
  const State a = step_plant(s, Input{100.0, 0.0}, 1.0, p);
  EXPECT_NEAR(a.vx_mps, 10.0 + p.max_accel_mps2, 1e-9);
}

TEST(Bicycle, LinearAndNonlinearAgreeForSmallInputs) {
  const VehicleParams p;
  for (double yaw : {0.0, 1.0}) {
    State s;
    s.vx_mps = 20.0;
    s.yaw_rad = yaw;
    const double dt = 0.1;
    const AffineModel d = discretize_zoh(linearize(s, Input{}, p), dt);
    StateVector xl = to_vector(s);
    State xn = s;
    for (int k = 0; k < 20; ++k) {
      const Input u{0.2, 0.01 * std::sin(0.5 * k)};
      xl = d.A * xl + d.B * to_vector(u) + d.c;
      xn = step_plant(xn, u, dt, p);
    }
    const StateVector xnv = to_vector(xn);
    EXPECT_NEAR(xl(0), xnv(0), 0.05);
    EXPECT_NEAR(xl(1), xnv(1), 0.05);
    EXPECT_NEAR(xl(2), xnv(2), 5e-3);  // vy·γ is second order
    EXPECT_NEAR(xl(3), xnv(3), 5e-3);
    EXPECT_NEAR(xl(4), xnv(4), 2e-3);
    EXPECT_NEAR(xl(5), xnv(5), 5e-3);
  }
}

TEST(Bicycle, LinearModelIsExactAtOperatingPointAndStable) {
  const VehicleParams p;
  State op;
  op.vx_mps = 30.0;
  op.vy_mps = 0.1;
  op.yaw_rate_radps = 0.05;
  op.yaw_rad = -0.4;
  const Input u{0.3, 0.01};
  const AffineModel m = linearize(op, u, p);
  const StateVector f = m.A * to_vector(op) + m.B * to_vector(u) + m.c;
  EXPECT_NEAR(f(0), op.vx_mps * std::cos(op.yaw_rad) - op.vy_mps * std::sin(op.yaw_rad), 1e-9);
  EXPECT_NEAR(f(4), op.yaw_rate_radps, 1e-12);
  // Lateral/yaw subsystem [vy, γ] is stable (understeering vehicle): trace < 0 and det > 0.
  const double tr = m.A(3, 3) + m.A(5, 5);
  const double det = m.A(3, 3) * m.A(5, 5) - m.A(3, 5) * m.A(5, 3);
  EXPECT_LT(tr, 0.0);
  EXPECT_GT(det, 0.0);
  // Continuous steady state of the lateral subsystem reproduces the yaw-rate gain formula.
  const double delta = 0.01;
  const double gamma = -(m.A(3, 3) * m.B(5, 1) * delta - m.A(5, 3) * m.B(3, 1) * delta) / det;
  EXPECT_NEAR(gamma, steady_state_yaw_rate_gain(30.0, p) * delta, 1e-9);
}

TEST(Bicycle, SlipLimitsOfEquation19) {
  const VehicleParams p;
  EXPECT_NEAR(front_slip_limit_rad(p), std::atan(0.85 * 1274.0 * 9.81 * 1.562 / (2 * 85000.0 * 2.578)), 1e-12);
  EXPECT_NEAR(rear_slip_limit_rad(p), std::atan(0.85 * 1274.0 * 9.81 * 1.016 / (2 * 112000.0 * 2.578)), 1e-12);
  EXPECT_NEAR(yaw_rate_limit_radps(20.0, p), 0.85 * 9.81 / 20.0, 1e-12);
}

TEST(Bicycle, LoadReportsBadKeys) {
  auto doc = config::Document::from_string("vehicle:\n  mass_kg: -3\n  wheel_count: 4\n", "v.yaml");
  VehicleParams p;
  load(doc.root().section("vehicle"), p);
  try {
    doc.finish();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("vehicle.mass_kg"), std::string::npos) << msg;
    EXPECT_NE(msg.find("vehicle.wheel_count"), std::string::npos) << msg;
  }
  auto ok = config::Document::from_string("vehicle:\n  mass_kg: 1500\n", "v.yaml");
  VehicleParams q;
  load(ok.root().section("vehicle"), q);
  ok.finish();
  EXPECT_EQ(q.mass_kg, 1500.0);
}

}  // namespace
}  // namespace iaplan::vehicle
