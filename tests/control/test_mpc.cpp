#include "iaplan/control/mpc.hpp"

#include "control/condensed_qp.hpp"
#include "iaplan/common/error.hpp"
#include "iaplan/config/reader.hpp"

#include "build_kind.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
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

// The default: no wall clock in any decision (the real-time mode has its own test).
MpcConfig untimed() { return MpcConfig{}; }

MpcConfig with_solver(MpcSolver solver) {
  MpcConfig c;
  c.solver = solver;
  return c;
}

MpcConfig real_time_ipopt() {
  MpcConfig c = with_solver(MpcSolver::kIpopt);
  c.real_time = true;  // the 20 ms default deadline
  return c;
}

// The closed-loop tests run with each backend (no fallback allowed) and in the real-time mode with Ipopt and
// the 20 ms deadline, where a loaded machine may make a few solves late. Their behaviour (tracking error,
// bounds) must hold either way; the fallbacks of the real-time run are counted and reported, not asserted (a
// late solve uses its last iterate or the shifted previous plan, which is what the deadline is for).
struct Timing {
  const char* name;
  MpcConfig config;
  bool allow_fallbacks;
};
// The real-time mode only in the product's build (build_kind.hpp).
std::vector<Timing> timings() {
  std::vector<Timing> out = {{"dense", with_solver(MpcSolver::kDense), false},
                             {"ipopt", with_solver(MpcSolver::kIpopt), false}};
  if (!test::kSanitizedBuild) {
    out.push_back({"real_time_ipopt", real_time_ipopt(), true});
  }
  return out;
}

void expect_fallbacks(const Timing& timing, int fallbacks, int solves) {
  if (timing.allow_fallbacks) {
    ::testing::Test::RecordProperty(std::string(timing.name) + "_fallbacks", fallbacks);
    std::printf("[ %s ] %d of %d solves fell back\n", timing.name, fallbacks, solves);
  } else {
    EXPECT_EQ(fallbacks, 0) << timing.name;
  }
}

constexpr double kPi = 3.14159265358979323846;

// The curved road of sumo_scenarios/curved2: 200 m straight along +x, a 90° left curve of radius 500 m, then
// straight along +y. Point and direction of travel at arc length s.
struct CurvePoint {
  double x_m;
  double y_m;
  double heading_rad;
};
constexpr double kCurveStart_m = 200.0;
constexpr double kCurveRadius_m = 500.0;
CurvePoint curve_at(double s) {
  const double arc = 0.5 * kPi * kCurveRadius_m;
  if (s <= kCurveStart_m) {
    return {s, 0.0, 0.0};
  }
  if (s <= kCurveStart_m + arc) {
    const double a = (s - kCurveStart_m) / kCurveRadius_m;
    return {kCurveStart_m + kCurveRadius_m * std::sin(a), kCurveRadius_m * (1.0 - std::cos(a)), a};
  }
  return {kCurveStart_m + kCurveRadius_m, kCurveRadius_m + s - kCurveStart_m - arc, 0.5 * kPi};
}

// The reference seen at absolute time `now` when driving the curved road at `speed` from arc length s0:
// samples every 0.1 s for 5 s, with the direction of travel or without (NaN: the controller derives it).
std::vector<ReferenceSample> curve_reference(double now, double speed, double s0, bool with_heading) {
  std::vector<ReferenceSample> ref;
  for (int i = 0; i <= 50; ++i) {
    const CurvePoint c = curve_at(s0 + speed * (now + 0.1 * i));
    ref.push_back({0.1 * i, c.x_m, c.y_m, speed, with_heading ? c.heading_rad : std::nan("")});
  }
  return ref;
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
  int solves = 0;
  int fallbacks = 0;
  double max_abs_steer = 0.0;
  bool bounds_ok = true;
  std::string violation;
};

// Records the first violated bound of a closed-loop step: the command within the actuator limits, the
// measured state within the yaw-rate and slip-angle bounds of Eqs. (19c–e).
void check_bounds(ClosedLoop& out, const State& s, const Input& u, double t, const VehicleParams& p) {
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
}

// Runs the MPC at 10 Hz on the nonlinear plant for a lane change starting at t = 1 s.
ClosedLoop run_lane_change(const MpcConfig& cfg, double speed, State start, double duration_s = 8.0) {
  const VehicleParams p;
  MpcController mpc(cfg, p);
  ClosedLoop out;
  State s = start;
  double sum_sq = 0.0;
  int n = 0;
  for (double t = 0.0; t < duration_s - 1e-9; t += 0.1) {
    const MpcResult r = mpc.solve(s, lane_change_reference(t, speed, 1.0, 3.5, 4.5));
    ++out.solves;
    out.fallbacks += r.ok() ? 0 : 1;
    const Input u = r.command;
    out.max_abs_steer = std::max(out.max_abs_steer, std::abs(u.steer_rad));
    check_bounds(out, s, u, t, p);
    s = vehicle::step_plant(s, u, 0.1, p);
    const double e = s.y_m - lane_change_y(t + 0.1, 1.0, 3.5, 4.5);
    sum_sq += e * e;
    ++n;
  }
  out.rms_lateral_error_m = std::sqrt(sum_sq / n);
  return out;
}

TEST(Mpc, TracksLaneChangeOnNonlinearPlantAt20And30) {
  for (const Timing& timing : timings()) {
    for (double v : {20.0, 30.0}) {
      SCOPED_TRACE(std::string(timing.name) + " at " + std::to_string(v) + " m/s");
      State s;
      s.vx_mps = v;
      const ClosedLoop r = run_lane_change(timing.config, v, s);
      expect_fallbacks(timing, r.fallbacks, r.solves);
      EXPECT_LE(r.rms_lateral_error_m, 0.10);
      EXPECT_TRUE(r.bounds_ok) << r.violation;
      EXPECT_GT(r.max_abs_steer, 0.0);
    }
  }
}

TEST(Mpc, TracksCircularArcWithEitherLinearisation) {
  // Left-hand arc of radius 150 m at 25 m/s (lateral acceleration 4.2 m/s²), starting straight. Linearised
  // about the current yaw each cycle (kCurrent), the receding horizon absorbs the heading change; linearised
  // along the reference (kReference), the model turns with the arc and the shifted warm start fits the next
  // problem better (fewer Ipopt iterations). Untimed only: with half the soft constraints in the QP a solve
  // takes 3–4 iterations, ≈ 7 ms on a quiet 2.1 GHz core and over 20 ms when the test runs next to others on
  // a loaded machine, so the default deadline would test the machine, not the controller.
  const VehicleParams p;
  for (const MpcSolver solver : {MpcSolver::kIpopt, MpcSolver::kDense}) {
    double late_iterations_per_solve[2] = {0.0, 0.0};
    for (const Linearization lin : {Linearization::kReference, Linearization::kCurrent}) {
      SCOPED_TRACE(std::string(to_string(solver)) + ", linearised about " + to_string(lin));
      MpcConfig cfg = untimed();
      cfg.solver = solver;
      cfg.linearization = lin;
      MpcController mpc(cfg, p);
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
      // On the steady arc half of the soft constraints are near their bounds; the screened set must stay
      // stable so that Ipopt's warm starts remain cheap (a flickering set costs 9–12 iterations per solve). The
      // dense interior point does not warm-start its iterations: its count is that of a cold solve.
      late_iterations_per_solve[lin == Linearization::kReference ? 0 : 1] = late_iterations / 50.0;
      EXPECT_LE(late_iterations / 50.0, solver == MpcSolver::kIpopt ? 6.0 : 25.0);
    }
    if (solver == MpcSolver::kIpopt) {
      EXPECT_LT(late_iterations_per_solve[0], late_iterations_per_solve[1])
          << "reference " << late_iterations_per_solve[0] << ", current " << late_iterations_per_solve[1];
    }
  }
}

// Cross-track distance to the curved road, and RMS of the distance to the reference point of the same time.
struct CurveRun {
  double rms_error_m = 0.0;
  double max_cross_track_m = 0.0;
  ClosedLoop loop;
  double final_yaw_rad = 0.0;
};

CurveRun drive_curve(const MpcConfig& cfg, bool with_heading) {
  // From 1 s before the curve to 3 s after it (90° of R = 500 m at 22 m/s: 35.7 s).
  const VehicleParams p;
  MpcController mpc(cfg, p);
  const double v = 22.0;
  const double s0 = kCurveStart_m - v;
  State s;
  s.x_m = s0;
  s.vx_mps = v;
  CurveRun out;
  double sum_sq = 0.0;
  const int steps = 400;
  for (int k = 0; k < steps; ++k) {
    const double t = 0.1 * k;
    const MpcResult r = mpc.solve(s, curve_reference(t, v, s0, with_heading));
    ++out.loop.solves;
    out.loop.fallbacks += r.ok() ? 0 : 1;
    check_bounds(out.loop, s, r.command, t, p);
    s = vehicle::step_plant(s, r.command, 0.1, p);
    const CurvePoint ref = curve_at(s0 + v * (t + 0.1));
    const double e = std::hypot(s.x_m - ref.x_m, s.y_m - ref.y_m);
    sum_sq += e * e;
    double cross = 0.0;
    if (s.x_m <= kCurveStart_m) {
      cross = std::abs(s.y_m);
    } else if (s.y_m <= kCurveRadius_m) {
      cross = std::abs(std::hypot(s.x_m - kCurveStart_m, s.y_m - kCurveRadius_m) - kCurveRadius_m);
    } else {
      cross = std::abs(s.x_m - kCurveStart_m - kCurveRadius_m);
    }
    out.max_cross_track_m = std::max(out.max_cross_track_m, cross);
  }
  out.rms_error_m = std::sqrt(sum_sq / steps);
  out.final_yaw_rad = s.yaw_rad;
  return out;
}

TEST(Mpc, TracksTheCurvedRoadAlongItsReference) {
  // sumo_scenarios/curved2 at 22 m/s, linearised along the reference (the default), with the reference's
  // headings and without them (derived from the sample positions). Bound: 5 cm RMS to the time-indexed
  // reference point, 10 cm off the road's centre line at any step.
  for (const Timing& timing : timings()) {
    for (const bool with_heading : {true, false}) {
      SCOPED_TRACE(std::string(timing.name) + (with_heading ? ", headings given" : ", headings derived"));
      ASSERT_EQ(timing.config.linearization, Linearization::kReference);
      const CurveRun r = drive_curve(timing.config, with_heading);
      expect_fallbacks(timing, r.loop.fallbacks, r.loop.solves);
      EXPECT_LE(r.rms_error_m, 0.05);
      EXPECT_LE(r.max_cross_track_m, 0.10);
      EXPECT_TRUE(r.loop.bounds_ok) << r.loop.violation;
      EXPECT_NEAR(r.final_yaw_rad, 0.5 * kPi, 0.01);
    }
  }
}

TEST(Mpc, ReferenceLinearisationPredictsTheCurveBetter) {
  // On the steady curve, the solution's predicted trajectory against the nonlinear plant driven by the same
  // inputs: the model linearised along the reference turns with the road, the one frozen at the current yaw
  // does not (2 s at 22 m/s on R = 500 m: 0.088 rad of heading change).
  const VehicleParams p;
  const double v = 22.0;
  double error[2] = {0.0, 0.0};
  for (const Linearization lin : {Linearization::kReference, Linearization::kCurrent}) {
    MpcConfig cfg = untimed();
    cfg.linearization = lin;
    MpcController mpc(cfg, p);
    const double s0 = kCurveStart_m + 100.0;
    const CurvePoint start = curve_at(s0);
    State s;
    s.x_m = start.x_m;
    s.y_m = start.y_m;
    s.yaw_rad = start.heading_rad;
    s.vx_mps = v;
    s.yaw_rate_radps = v / kCurveRadius_m;
    const MpcResult r = mpc.solve(s, curve_reference(0.0, v, s0, true));
    ASSERT_TRUE(r.ok()) << to_string(lin);
    ASSERT_EQ(r.predicted.size(), r.inputs.size());
    State plant = s;
    double worst = 0.0;
    for (std::size_t k = 0; k < r.inputs.size(); ++k) {
      plant = vehicle::step_plant(plant, r.inputs[k], cfg.step_s, p);
      worst = std::max(worst, std::hypot(plant.x_m - r.predicted[k].x_m, plant.y_m - r.predicted[k].y_m));
    }
    error[lin == Linearization::kReference ? 0 : 1] = worst;
  }
  EXPECT_LT(error[0], 0.05);
  EXPECT_LT(error[0], 0.25 * error[1]) << "reference " << error[0] << " m, current " << error[1] << " m";
}

TEST(Mpc, StartsFromStandstill) {
  // The linear model clamps vx at 1 m/s and the plant is kinematic at low speed; the MPC must still solve
  // and follow an accelerating reference from rest.
  const VehicleParams p;
  for (const Timing& timing : timings()) {
    SCOPED_TRACE(timing.name);
    MpcController mpc(timing.config, p);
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
    expect_fallbacks(timing, fallbacks, 30);
    EXPECT_NEAR(s.vx_mps, 6.0, 0.3);
    EXPECT_NEAR(s.x_m, 9.0, 0.5);
    EXPECT_NEAR(s.y_m, 0.0, 1e-6);
  }
}

TEST(Mpc, LateralVelocityKickStaysSolvable) {
  const VehicleParams p;
  State s;
  s.vx_mps = 20.0;
  s.vy_mps = 1.0;  // rear slip ≈ 0.05 rad, far outside its bound (≈ 0.0187 rad)
  EXPECT_GT(std::abs(vehicle::rear_slip_rad(s, p)), vehicle::rear_slip_limit_rad(p));
  {
    MpcController mpc(untimed(), p);
    const MpcResult r = mpc.solve(s, lane_change_reference(0.0, 20.0, 100.0, 0.0, 4.5));
    EXPECT_TRUE(r.ok()) << to_string(r.status) << " raw " << r.raw_status;
  }
  // And the closed loop recovers.
  for (const Timing& timing : timings()) {
    SCOPED_TRACE(timing.name);
    MpcController mpc(timing.config, p);
    State x = s;
    int fallbacks = 0;
    for (int k = 0; k < 30; ++k) {
      const MpcResult step = mpc.solve(x, lane_change_reference(0.1 * k, 20.0, 100.0, 0.0, 4.5));
      fallbacks += step.ok() ? 0 : 1;
      x = vehicle::step_plant(x, step.command, 0.1, p);
    }
    expect_fallbacks(timing, fallbacks, 30);
    EXPECT_LT(std::abs(x.vy_mps), 0.05);
    EXPECT_LT(std::abs(x.y_m), 0.3);
  }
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

// A reference for the QP-level tests: a left curve with changing speed, `n` + 1 rows at 0.1 s (sampled the
// way the controller samples it).
Eigen::MatrixXd sampled_curve(int n, double yaw_now) {
  std::vector<ReferenceSample> ref;
  for (int i = 0; i <= 30; ++i) {
    const double t = 0.1 * i;
    const double a = 0.3 * t;  // 0.3 rad/s of heading change
    ref.push_back({t, 60.0 * std::sin(a), 60.0 * (1.0 - std::cos(a)), 18.0 + 1.5 * t, a});
  }
  Eigen::MatrixXd out;
  EXPECT_TRUE(sample_reference(ref, n, 0.1, yaw_now, out));
  return out;
}

TEST(Mpc, SampledReferenceHeadingsGivenOrDerived) {
  // Samples on a circle of radius 40 m at 0.05 rad per sample, starting at yaw 0.3 rad: a left turn, then
  // mirrored in the x axis (a right turn, headings negated).
  for (const double sign : {1.0, -1.0}) {
    std::vector<ReferenceSample> given;
    std::vector<ReferenceSample> derived;
    for (int i = 0; i <= 20; ++i) {
      const double u = 0.3 + 0.05 * i;
      const ReferenceSample r{0.1 * i, 40.0 * std::sin(u), sign * 40.0 * (1.0 - std::cos(u)), 20.0, sign * u};
      given.push_back(r);
      derived.push_back({r.t_s, r.x_m, r.y_m, r.speed_mps});
    }
    // The plant's yaw is not wrapped: one full turn more than the reference's.
    const double yaw_now = sign * 0.3 + 2.0 * kPi;
    Eigen::MatrixXd g;
    Eigen::MatrixXd d;
    ASSERT_TRUE(sample_reference(given, 10, 0.1, yaw_now, g));
    ASSERT_TRUE(sample_reference(derived, 10, 0.1, yaw_now, d));
    ASSERT_EQ(g.rows(), 11);
    for (int j = 0; j <= 10; ++j) {
      // Given headings, unwrapped next to the current yaw.
      EXPECT_NEAR(g(j, kRefHeading), sign * (0.3 + 0.05 * j) + 2.0 * kPi, 1e-12) << j;
      // The chord between the neighbours of a point on a circle is parallel to the tangent there: the derived
      // heading is exact at the interior samples; at the first sample it is the first chord's direction.
      const double expected = j == 0 ? sign * (0.3 + 0.025) : sign * (0.3 + 0.05 * j);
      EXPECT_NEAR(d(j, kRefHeading), expected + 2.0 * kPi, 1e-12) << j;
      EXPECT_NEAR(g(j, kRefSpeed), 20.0, 1e-12);
      EXPECT_NEAR(g(j, kRefX), given[j].x_m, 1e-12);
    }
  }
  // Standing still: no direction from the positions, the current yaw is kept.
  std::vector<ReferenceSample> standing = {{0.0, 5.0, 5.0, 0.0}, {1.0, 5.0, 5.0, 0.0}};
  Eigen::MatrixXd s;
  ASSERT_TRUE(sample_reference(standing, 5, 0.1, 1.2, s));
  for (int j = 0; j <= 5; ++j) {
    EXPECT_DOUBLE_EQ(s(j, kRefHeading), 1.2);
  }
  // Interpolation between samples and holding past the end.
  std::vector<ReferenceSample> two = {{0.0, 0.0, 0.0, 10.0, 0.0}, {0.2, 2.0, 0.0, 12.0, 0.2}};
  ASSERT_TRUE(sample_reference(two, 3, 0.1, 0.0, s));
  EXPECT_NEAR(s(1, kRefHeading), 0.1, 1e-12);
  EXPECT_NEAR(s(1, kRefSpeed), 11.0, 1e-12);
  EXPECT_NEAR(s(3, kRefHeading), 0.2, 1e-12);
  EXPECT_NEAR(s(3, kRefSpeed), 12.0, 1e-12);
  EXPECT_NEAR(s(3, kRefX), 3.0, 1e-12);
}

TEST(Mpc, OperatingPointsFollowTheReference) {
  State s;
  s.x_m = 1.0;
  s.vx_mps = 17.0;
  s.vy_mps = 0.1;
  s.yaw_rate_radps = 0.02;
  s.yaw_rad = 0.05;
  const Eigen::MatrixXd ref = sampled_curve(10, s.yaw_rad);
  const std::vector<State> cur = operating_points(s, ref, Linearization::kCurrent);
  const std::vector<State> along = operating_points(s, ref, Linearization::kReference);
  ASSERT_EQ(cur.size(), 11U);
  ASSERT_EQ(along.size(), 11U);
  EXPECT_EQ(along[0].vx_mps, s.vx_mps);  // stage 0 starts at the measured state
  EXPECT_EQ(along[0].yaw_rad, s.yaw_rad);
  for (int j = 0; j <= 10; ++j) {
    EXPECT_EQ(cur[j].yaw_rad, s.yaw_rad);
    EXPECT_EQ(cur[j].vx_mps, s.vx_mps);
    if (j > 0) {
      EXPECT_NEAR(along[j].yaw_rad, 0.3 * 0.1 * j, 1e-12);
      EXPECT_NEAR(along[j].vx_mps, 18.0 + 0.15 * j, 1e-12);
      EXPECT_EQ(along[j].vy_mps, 0.0);
      EXPECT_EQ(along[j].yaw_rate_radps, 0.0);
    }
  }
}

TEST(Mpc, StageModelIsTheRotatedDiscretisation) {
  // The cached, rotated discretisation equals discretize_zoh(linearize(op)) at any yaw.
  const VehicleParams p;
  std::vector<std::pair<State, vehicle::AffineModel>> cache;
  for (const double yaw : {0.0, 0.7, -2.5, 3.0, 9.0}) {
    State op;
    op.x_m = 12.0;
    op.y_m = -40.0;
    op.vx_mps = 23.0;
    op.vy_mps = -0.3;
    op.yaw_rad = yaw;
    op.yaw_rate_radps = 0.08;
    const vehicle::AffineModel direct = vehicle::discretize_zoh(vehicle::linearize(op, Input{}, p), 0.1);
    const vehicle::AffineModel cached = stage_model(op, 0.1, p, cache);
    EXPECT_LT((direct.A - cached.A).norm(), 1e-10) << yaw;
    EXPECT_LT((direct.B - cached.B).norm(), 1e-10) << yaw;
    EXPECT_LT((direct.c - cached.c).norm(), 1e-9) << yaw;
  }
  EXPECT_EQ(cache.size(), 1U);  // one matrix exponential for all five yaws
}

TEST(Mpc, CondensedPredictionMatchesStageByStageRollout) {
  // Known answer: free response + Γu equals rolling the per-stage models ξ_{k+1} = A_k ξ_k + B_k u_k + c_k
  // (each vehicle::discretize_zoh(vehicle::linearize(op_k))) forward, for the time-varying model along a curve
  // with changing speed and for the one linearised about the current state.
  const VehicleParams p;
  State s;
  s.vx_mps = 18.5;
  s.vy_mps = 0.2;
  s.yaw_rad = 0.1;
  s.yaw_rate_radps = 0.02;
  MpcConfig cfg;
  cfg.horizon_steps = 12;
  const Eigen::MatrixXd ref = sampled_curve(cfg.horizon_steps, s.yaw_rad);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> d(-0.05, 0.05);
  for (const Linearization lin : {Linearization::kReference, Linearization::kCurrent}) {
    SCOPED_TRACE(to_string(lin));
    const std::vector<State> ops = operating_points(s, ref, lin);
    const CondensedQp qp = build_condensed_qp(s, ref.bottomRows(cfg.horizon_steps).leftCols(3), ops, cfg, p);
    Eigen::VectorXd u(qp.n_u);
    for (int i = 0; i < qp.n_u; ++i) {
      u(i) = d(rng);
    }
    const Eigen::VectorXd xs = qp.free_response + qp.Gamma * u;
    vehicle::StateVector x = vehicle::to_vector(s);
    const Eigen::VectorXd values = soft_constraint_values(qp, u);
    for (Eigen::Index k = 0; k < cfg.horizon_steps; ++k) {
      const State& op = ops[static_cast<std::size_t>(k)];
      const State& op_next = ops[static_cast<std::size_t>(k) + 1];
      const vehicle::AffineModel m = vehicle::discretize_zoh(vehicle::linearize(op, Input{}, p), cfg.step_s);
      x = m.A * x + m.B * u.segment<2>(2 * k) + m.c;
      EXPECT_LT((x - xs.segment<6>(6 * k)).norm(), 1e-8) << k;
      // The soft-constraint rows use each state's linearisation speed (γ_{k+1} ≤ μg/v_{k+1}).
      EXPECT_DOUBLE_EQ(qp.bound(kSoftPerStage * k + 1), vehicle::yaw_rate_limit_radps(op_next.vx_mps, p));
      const vehicle::State next = vehicle::from_vector(xs.segment<6>(6 * k));
      EXPECT_NEAR(values(kSoftPerStage * k + 2),
                  -(next.vy_mps - p.cg_to_rear_m * next.yaw_rate_radps) / std::max(op_next.vx_mps, 1.0), 1e-12);
    }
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
  // Linearised along a curve with changing speed (time-varying stages and constraint speeds).
  const Eigen::MatrixXd sampled = sampled_curve(cfg.horizon_steps, s.yaw_rad);
  Eigen::MatrixXd ref(8, 3);
  for (int k = 0; k < 8; ++k) {
    ref.row(k) << 19.0, 18.0 * 0.1 * (k + 1), 0.1 * k;
  }
  const CondensedQp qp = build_condensed_qp(s, ref, operating_points(s, sampled, Linearization::kReference), cfg, p);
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

// The real-time mode (off by default): a wall-clock deadline of 0 stops every Ipopt solve at its first
// callback, before any iteration, so the command comes from the fallbacks.
TEST(Mpc, RealTimeModeFallsBackPastTheDeadline) {
  const VehicleParams p;
  MpcConfig cfg;
  cfg.solver = MpcSolver::kIpopt;
  cfg.real_time = true;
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

// Outside the real-time mode no clock decides: the same sequence of solves gives the same commands bit for
// bit, whatever else the machine does (here: the same controller run twice, and the default config has no
// deadline in effect).
TEST(Mpc, DefaultModeReadsNoClock) {
  EXPECT_FALSE(MpcConfig{}.real_time);
  for (const MpcSolver solver : {MpcSolver::kDense, MpcSolver::kIpopt}) {
    SCOPED_TRACE(to_string(solver));
    MpcConfig cfg;
    cfg.solver = solver;
    cfg.deadline_s = 0.0;  // ignored outside the real-time mode
    std::vector<double> commands[2];
    for (auto& out : commands) {
      State s;
      s.vx_mps = 25.0;
      s.vy_mps = 0.8;
      const ClosedLoop loop = run_lane_change(cfg, 25.0, s, 3.0);
      EXPECT_EQ(loop.fallbacks, 0);
      MpcController mpc(cfg, VehicleParams{});
      for (int k = 0; k < 10; ++k) {
        const MpcResult r = mpc.solve(s, lane_change_reference(0.1 * k, 25.0, 0.0, 3.5, 2.0));
        out.push_back(r.command.ax_mps2);
        out.push_back(r.command.steer_rad);
        s = vehicle::step_plant(s, r.command, 0.1, VehicleParams{});
      }
    }
    EXPECT_EQ(commands[0], commands[1]);
  }
}

TEST(Mpc, StoppedSolveUsesItsLastIterate) {
  // One iteration is not enough for a quick lane change from a cold start after a lateral kick (slip
  // constraints active): the solve stops at the limit and its iterate, newer than any previous solution,
  // gives the command.
  for (const MpcSolver solver : {MpcSolver::kDense, MpcSolver::kIpopt}) {
    SCOPED_TRACE(to_string(solver));
    const VehicleParams p;
    MpcConfig cfg;
    cfg.solver = solver;
    cfg.max_iterations = 1;
    MpcController mpc(cfg, p);
    State s;
    s.vx_mps = 20.0;
    s.vy_mps = -1.0;
    const MpcResult r = mpc.solve(s, lane_change_reference(0.0, 20.0, 0.0, 3.5, 1.5));
    EXPECT_EQ(r.status, MpcStatus::kMaxIterations);
    EXPECT_EQ(r.fallback, FallbackKind::kLastIterate);
    EXPECT_FALSE(r.ok());
    EXPECT_EQ(mpc.statistics().fallback_last_iterate, 1);
    EXPECT_GE(r.command.steer_rad, -p.max_steer_rad);
    EXPECT_LE(r.command.steer_rad, p.max_steer_rad);
    EXPECT_GT(r.command.ax_mps2, -cfg.fallback_decel_mps2);  // not the braking fallback
    ASSERT_EQ(r.predicted.size(), static_cast<std::size_t>(cfg.horizon_steps));
  }
}

TEST(Mpc, StoppedSolveWarmStartsTheNextOne) {
  // Ipopt's primal-dual warm start. After the lateral-velocity kick a cold start needs 16 Ipopt iterations
  // (over two screening rounds, 10 in the second). With a limit of 8 per round the first solve stops; the next
  // one starts from its iterate and finishes in a few iterations, where a cold start on the same problem stops
  // again.
  const VehicleParams p;
  MpcConfig cfg = untimed();
  cfg.solver = MpcSolver::kIpopt;
  cfg.max_iterations = 8;
  State s;
  s.vx_mps = 20.0;
  s.vy_mps = 1.0;
  MpcController mpc(cfg, p);
  const MpcResult first = mpc.solve(s, lane_change_reference(0.0, 20.0, 100.0, 0.0, 4.5));
  ASSERT_EQ(first.fallback, FallbackKind::kLastIterate) << to_string(first.status);
  const State next = vehicle::step_plant(s, first.command, 0.1, p);
  const MpcResult second = mpc.solve(next, lane_change_reference(0.1, 20.0, 100.0, 0.0, 4.5));
  EXPECT_TRUE(second.ok()) << to_string(second.status);
  EXPECT_LE(second.iterations, 6);
  MpcController cold(cfg, p);
  EXPECT_EQ(cold.solve(next, lane_change_reference(0.1, 20.0, 100.0, 0.0, 4.5)).fallback, FallbackKind::kLastIterate);
}

// Ipopt's screening stops after screening_max_rounds (4) rounds; a left-out constraint that its last solution
// violates is counted, not hidden. Forced with one round and the tightest screening (only constraints already
// violated at the cold start enter) after a lateral kick, where the solution violates others. The dense solver
// takes rounds until none is violated.
TEST(Mpc, UncheckedScreenedConstraintsAreCounted) {
  const VehicleParams p;
  for (const MpcSolver solver : {MpcSolver::kIpopt, MpcSolver::kDense}) {
    SCOPED_TRACE(to_string(solver));
    MpcConfig cfg = untimed();
    cfg.solver = solver;
    cfg.screening_fraction = 1.0;
    cfg.screening_max_rounds = 1;
    State s;
    s.vx_mps = 20.0;
    s.vy_mps = 2.5;
    s.yaw_rate_radps = -0.6;
    MpcController mpc(cfg, p);
    const MpcResult r = mpc.solve(s, lane_change_reference(0.0, 20.0, 0.0, 3.5, 1.5));
    if (solver == MpcSolver::kDense) {
      // The dense solver adds rounds until no left-out constraint is violated.
      EXPECT_EQ(r.unchecked_constraints, 0);
      EXPECT_TRUE(r.ok());
    } else {
      EXPECT_EQ(r.screening_rounds, 1);
      EXPECT_GT(r.unchecked_constraints, 0);
      EXPECT_EQ(mpc.statistics().unchecked_solves, 1);
    }
  }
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
  auto doc = config::Document::from_string(
      "mpc:\n  horizon_steps: 0\n  weight_steer: 0\n  Q1: 3\n  linearization: sideways\n", "m.yaml");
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
    EXPECT_NE(m.find("mpc.linearization"), std::string::npos) << m;
    EXPECT_NE(m.find("sideways"), std::string::npos) << m;
  }
  auto current = config::Document::from_string("mpc:\n  linearization: current\n", "m.yaml");
  MpcConfig d;
  EXPECT_EQ(d.linearization, Linearization::kReference);
  load(current.root().section("mpc"), d);
  current.finish();
  EXPECT_EQ(d.linearization, Linearization::kCurrent);
}

}  // namespace
}  // namespace iaplan::control
