#include "iaplan/common/reference_line.hpp"
#include "iaplan/plan/trajectory.hpp"

#include "iaplan/common/error.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace iaplan::plan {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(Quintic, PeaksOfTheStandardLaneChange) {
  const QuinticLateral q(0.0, 0.0, 0.0, 3.5, 4.5);
  double vmax = 0.0;
  double amax = 0.0;
  double jmax = 0.0;
  for (int i = 0; i <= 45000; ++i) {
    const Kinematics1d k = q.at(i * 1e-4);
    vmax = std::max(vmax, std::abs(k.velocity));
    amax = std::max(amax, std::abs(k.acceleration));
    jmax = std::max(jmax, std::abs(k.jerk));
  }
  EXPECT_NEAR(vmax, 1.458, 5e-4);
  EXPECT_NEAR(amax, 0.998, 5e-4);
  EXPECT_NEAR(q.at(1e-9).jerk, 60.0 * 3.5 / std::pow(4.5, 3), 1e-6);  // peak jerk at τ → 0: 2.3045
  EXPECT_NEAR(jmax, 2.305, 1e-3);
  EXPECT_NEAR(q.at(2.25).position, 1.75, 1e-12);
  EXPECT_NEAR(q.at(4.5).position, 3.5, 1e-12);
  EXPECT_NEAR(q.at(10.0).velocity, 0.0, 1e-12);
}

TEST(Quintic, MatchesPaperPolynomialAndInitialConditions) {
  const double h = -3.5;
  const double t_lc = 4.5;
  const QuinticLateral q(0.0, 0.0, 0.0, h, t_lc, 1.0);
  for (double t : {0.5, 1.7, 3.0, 5.4}) {
    const double tau = (t - 1.0) / t_lc;
    const double expected = tau <= 0 ? 0.0 : h * (10 * std::pow(tau, 3) - 15 * std::pow(tau, 4) + 6 * std::pow(tau, 5));
    EXPECT_NEAR(q.at(t).position, expected, 1e-12) << t;
  }
  // A replanned quintic starts from the current lateral velocity and acceleration.
  const QuinticLateral r(1.0, 0.8, -0.2, 3.5, 3.0);
  EXPECT_NEAR(r.at(1e-9).velocity, 0.8, 1e-6);
  EXPECT_NEAR(r.at(1e-9).acceleration, -0.2, 1e-6);
  EXPECT_NEAR(r.at(3.0 - 1e-9).position, 3.5, 1e-6);
}

// Numerically integrates the profile's acceleration and checks its limits.
void check_profile(double v0, double a0, double target, double amax, double jmax) {
  const SpeedProfile p(v0, a0, target, amax, jmax);
  double v = v0;
  double s = 0.0;
  const double dt = 1e-4;
  for (int i = 0; i < 200000; ++i) {
    const double t = i * dt;
    const Kinematics1d k = p.at(t);
    EXPECT_LE(std::abs(k.acceleration), amax + 1e-9);
    EXPECT_LE(std::abs(k.jerk), jmax + 1e-9);
    EXPECT_GE(k.velocity, -1e-9);
    if (i % 5000 == 0) {
      EXPECT_NEAR(k.velocity, v, 2e-3) << "t=" << t;
      EXPECT_NEAR(k.position, s, 2e-2) << "t=" << t;
    }
    s += k.velocity * dt + 0.5 * k.acceleration * dt * dt;
    v += k.acceleration * dt;
  }
  EXPECT_NEAR(p.at(20.0).velocity, target, 1e-9);
  EXPECT_NEAR(p.at(p.settle_time_s()).velocity, target, 1e-6);
}

TEST(SpeedProfile, TrapezoidalReachesTargetWithinLimits) {
  check_profile(20.0, 0.0, 26.0, 2.0, 2.0);  // trapezoid: 1 s ramps, 2 s hold
  const SpeedProfile p(20.0, 0.0, 26.0, 2.0, 2.0);
  EXPECT_NEAR(p.settle_time_s(), 4.0, 1e-9);
  EXPECT_NEAR(p.at(2.0).acceleration, 2.0, 1e-9);
}

TEST(SpeedProfile, TriangularWhenSpeedChangeIsSmall) {
  check_profile(20.0, 0.0, 20.5, 2.0, 2.0);
  const SpeedProfile p(20.0, 0.0, 20.5, 2.0, 2.0);
  EXPECT_NEAR(p.settle_time_s(), 2.0 * std::sqrt(0.5 / 2.0), 1e-9);  // peak √(dv G) = 1 m/s²
}

TEST(SpeedProfile, StartsFromCurrentAcceleration) {
  check_profile(20.0, 1.5, 18.0, 2.0, 2.0);
  check_profile(15.0, -1.0, 22.0, 2.0, 3.0);
  check_profile(25.0, 1.0, 25.2, 2.0, 2.0);
}

TEST(SpeedProfile, BrakingToStandstillStops) {
  const SpeedProfile p(10.0, 0.0, 0.0, 4.0, 8.0);
  const Kinematics1d end = p.at(10.0);
  EXPECT_EQ(end.velocity, 0.0);
  // 10 m/s at 4 m/s² with 0.5 s ramps: stop after 3 s, distance v²/(2a) + v·(ramp time)/2 ≈ 15 m.
  EXPECT_NEAR(p.settle_time_s(), 3.0, 1e-9);
  EXPECT_NEAR(end.position, 10.0 * 10.0 / 8.0 + 10.0 * 0.5 / 2.0, 0.05);
  check_profile(1.0, -3.0, 0.0, 4.0, 2.0);
  EXPECT_EQ(SpeedProfile(1.0, -3.0, 0.0, 4.0, 2.0).at(5.0).velocity, 0.0);
}

TEST(ReferenceLine, StraightLine) {
  const ReferenceLine line = ReferenceLine::straight({10.0, 5.0}, kPi / 2, 100.0);
  const ReferenceLinePoint p = line.evaluate(20.0);
  EXPECT_NEAR(p.x_m, 10.0, 1e-12);
  EXPECT_NEAR(p.y_m, 25.0, 1e-12);
  EXPECT_NEAR(p.heading_rad, kPi / 2, 1e-12);
  const Point2 w = line.to_world(20.0, 3.5);  // left of a northbound line is west
  EXPECT_NEAR(w.x_m, 6.5, 1e-12);
  const Frenet f = line.to_frenet(w);
  EXPECT_NEAR(f.s_m, 20.0, 1e-12);
  EXPECT_NEAR(f.d_m, 3.5, 1e-12);
  EXPECT_NEAR(line.evaluate(150.0).y_m, 155.0, 1e-12);  // extrapolated
}

TEST(ReferenceLine, CircularArcCurvatureAndOffsets) {
  const double radius = 200.0;
  std::vector<Point2> pts;
  for (int i = 0; i <= 100; ++i) {
    const double a = i * 0.01;                                             // 1 rad of arc, 2 m spacing
    pts.push_back({radius * std::sin(a), radius - radius * std::cos(a)});  // left turn from the origin
  }
  const ReferenceLine line(pts);
  EXPECT_NEAR(line.length_m(), radius * 1.0, 0.01);
  const ReferenceLinePoint p = line.evaluate(100.0);
  EXPECT_NEAR(p.curvature_1pm, 1.0 / radius, 1e-5);
  EXPECT_NEAR(p.heading_rad, 0.5, 1e-3);
  // A point 3.5 m left of the line lies on the circle of radius R − 3.5 about the centre (0, R).
  for (double s : {30.0, 101.0, 170.0}) {
    const Point2 w = line.to_world(s, 3.5);
    // Up to the chord's sagitta (2 m)²/(8R) = 2.5 mm.
    EXPECT_NEAR(std::hypot(w.x_m, w.y_m - radius), radius - 3.5, 3e-3) << s;
    const Frenet f = line.to_frenet(w);
    EXPECT_NEAR(f.s_m, s, 0.05);
    EXPECT_NEAR(f.d_m, 3.5, 3e-3);
  }
}

// The right edge of SUMO's lane where the road turns 2° left at a node (docs/roads.md, "The bend failure"):
// 596 m straight, an 8 m chord across the junction, 1395 m straight at 2°. The line stays on the chords of the
// straights; with the plain mean of the headings at the vertices it bulged 1.8 m off the long one.
TEST(ReferenceLine, ALongStraightAfterATurnAtAJunctionStaysOnItsChord) {
  const double turn = 2.0 * kPi / 180.0;
  const Point2 a{0.0, 0.0};
  const Point2 b{596.0, 0.0};
  const Point2 c{604.0, 8.0 * std::tan(0.5 * turn)};
  const Point2 d{c.x_m + 1395.0 * std::cos(turn), c.y_m + 1395.0 * std::sin(turn)};
  const ReferenceLine line({a, b, c, d});
  const double chord = std::hypot(c.x_m - b.x_m, c.y_m - b.y_m);
  const double s_c = 596.0 + chord;
  for (double f : {0.1, 0.25, 0.5, 0.75, 0.9}) {
    const double s = s_c + f * 1395.0;
    const Point2 on_chord{c.x_m + f * (d.x_m - c.x_m), c.y_m + f * (d.y_m - c.y_m)};
    const Point2 w = line.to_world(s, 0.0);
    EXPECT_LT(std::hypot(w.x_m - on_chord.x_m, w.y_m - on_chord.y_m), 0.05) << "s = " << s;
    EXPECT_NEAR(line.heading_rad(s), turn, 1e-3) << "s = " << s;
    // A lane centre 5.4 m left of the line maps back to that offset.
    EXPECT_NEAR(line.to_frenet(line.to_world(s, 5.4)).d_m, 5.4, 1e-6);
  }
  // Before the junction, the first straight is untouched, and the turn happens across the junction's chord.
  EXPECT_NEAR(line.to_world(300.0, 0.0).y_m, 0.0, 0.05);
  EXPECT_NEAR(line.heading_rad(300.0), 0.0, 1e-3);
  EXPECT_GT(line.heading_rad(600.0), 0.2 * turn);
  EXPECT_LT(line.heading_rad(600.0), 0.8 * turn);
}

// On equal chords (a sampled arc) the vertex heading is still the plain mean of its segments' headings.
TEST(ReferenceLine, EqualChordsKeepTheMeanHeadingAtTheirVertex) {
  const double turn = 0.1;
  const ReferenceLine line({{0.0, 0.0}, {10.0, 0.0}, {10.0 + 10.0 * std::cos(turn), 10.0 * std::sin(turn)}});
  EXPECT_NEAR(line.heading_rad(10.0), 0.5 * turn, 1e-9);
}

TEST(ReferenceLine, RejectsDegenerateInput) {
  EXPECT_THROW(ReferenceLine({{0.0, 0.0}, {0.0, 0.0}}), InputError);
  EXPECT_THROW(ReferenceLine(std::vector<Point2>{{1.0, 1.0}}), InputError);
}

}  // namespace
}  // namespace iaplan::plan
