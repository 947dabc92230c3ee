#include "iaplan/uq/ellipse.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace iaplan::uq {
namespace {

constexpr double kPi = 3.14159265358979323846;

Covariance2 rotated(double var_major, double var_minor, double angle) {
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  return {var_major * c * c + var_minor * s * s, (var_major - var_minor) * c * s,
          var_major * s * s + var_minor * c * c};
}

Vec2 boundary_point(const Ellipse& e, double t) {
  const double lx = e.semi_major_m * std::cos(t);
  const double ly = e.semi_minor_m * std::sin(t);
  const double c = std::cos(e.angle_rad);
  const double s = std::sin(e.angle_rad);
  return {e.centre.x + c * lx - s * ly, e.centre.y + s * lx + c * ly};
}

double brute_force_boundary_distance(const Ellipse& e, Vec2 p) {
  double best = 1e300;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const Vec2 b = boundary_point(e, 2.0 * kPi * i / n);
    best = std::min(best, std::hypot(p.x - b.x, p.y - b.y));
  }
  return best;
}

TEST(Ellipse, ChiSquareQuantile) {
  EXPECT_NEAR(chi_square_2dof(0.95), 5.991, 5e-4);
  EXPECT_NEAR(chi_square_2dof(0.99), 9.210, 5e-4);
  EXPECT_NEAR(chi_square_2dof(0.5), 1.386, 5e-4);
}

TEST(Ellipse, AxesFromDiagonalCovariance) {
  const Ellipse e = ellipse_from_covariance({4.0, 0.0, 1.0}, 0.95, {10.0, -2.0});
  EXPECT_NEAR(e.semi_major_m, std::sqrt(5.991465 * 4.0), 1e-5);
  EXPECT_NEAR(e.semi_minor_m, std::sqrt(5.991465 * 1.0), 1e-5);
  EXPECT_NEAR(e.angle_rad, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(e.centre.x, 10.0);
  // Larger variance along the second axis: the major axis is vertical.
  const Ellipse v = ellipse_from_covariance({1.0, 0.0, 4.0}, 0.95);
  EXPECT_NEAR(std::abs(v.angle_rad), kPi / 2, 1e-12);
}

TEST(Ellipse, AxesAndAngleFromCorrelatedCovariance) {
  // [[2, 1], [1, 2]]: eigenvalues 3 and 1, major eigenvector at 45°.
  const Ellipse e = ellipse_from_covariance({2.0, 1.0, 2.0}, 0.95);
  EXPECT_NEAR(e.semi_major_m, std::sqrt(5.991465 * 3.0), 1e-5);
  EXPECT_NEAR(e.semi_minor_m, std::sqrt(5.991465 * 1.0), 1e-5);
  EXPECT_NEAR(e.angle_rad, kPi / 4, 1e-12);
  // Negative correlation: −45°, which the arctan of Eq. (8) cannot tell apart from +45° without atan2.
  EXPECT_NEAR(ellipse_from_covariance({2.0, -1.0, 2.0}, 0.95).angle_rad, -kPi / 4, 1e-12);
  for (double angle : {-1.2, -0.3, 0.4, 1.5}) {
    const Ellipse r = ellipse_from_covariance(rotated(9.0, 0.25, angle), 0.95);
    EXPECT_NEAR(r.angle_rad, angle, 1e-9);
    EXPECT_NEAR(r.semi_major_m, std::sqrt(5.991465 * 9.0), 1e-5);
    EXPECT_NEAR(r.semi_minor_m, std::sqrt(5.991465 * 0.25), 1e-5);
  }
}

TEST(Ellipse, Containment) {
  const Ellipse e{{1.0, 1.0}, 3.0, 1.0, kPi / 2};  // major axis vertical
  EXPECT_TRUE(contains(e, {1.0, 3.9}));
  EXPECT_FALSE(contains(e, {1.0, 4.1}));
  EXPECT_TRUE(contains(e, {1.9, 1.0}));
  EXPECT_FALSE(contains(e, {2.1, 1.0}));
  const Ellipse point{{0.0, 0.0}, 0.0, 0.0, 0.0};
  EXPECT_TRUE(contains(point, {0.0, 0.0}));
  EXPECT_FALSE(contains(point, {1e-3, 0.0}));
}

TEST(Ellipse, NearestPointMatchesBruteForce) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-12.0, 12.0);
  const Ellipse shapes[] = {{{0.5, -1.0}, 5.0, 1.5, 0.6}, {{0.0, 0.0}, 2.0, 2.0, 0.0}, {{3.0, 2.0}, 8.0, 0.3, -1.1}};
  for (const Ellipse& e : shapes) {
    for (int i = 0; i < 40; ++i) {
      const Vec2 p{u(rng), u(rng)};
      const Vec2 n = nearest_point_on_boundary(e, p);
      const Vec2 local{n.x - e.centre.x, n.y - e.centre.y};
      const double c = std::cos(e.angle_rad);
      const double s = std::sin(e.angle_rad);
      const double lx = c * local.x + s * local.y;
      const double ly = -s * local.x + c * local.y;
      EXPECT_NEAR(std::pow(lx / e.semi_major_m, 2) + std::pow(ly / e.semi_minor_m, 2), 1.0, 1e-9);
      EXPECT_NEAR(std::hypot(p.x - n.x, p.y - n.y), brute_force_boundary_distance(e, p), 1e-5);
      if (contains(e, p)) {
        EXPECT_EQ(distance_to_ellipse(e, p), 0.0);
      } else {
        EXPECT_NEAR(distance_to_ellipse(e, p), brute_force_boundary_distance(e, p), 1e-5);
      }
    }
  }
}

TEST(Ellipse, NearestPointEdgeCases) {
  const Ellipse e{{0.0, 0.0}, 4.0, 1.0, 0.0};
  // On the axes, and at the centre (nearest boundary point is the end of the minor axis).
  const Vec2 a = nearest_point_on_boundary(e, {10.0, 0.0});
  EXPECT_NEAR(a.x, 4.0, 1e-12);
  EXPECT_NEAR(a.y, 0.0, 1e-12);
  const Vec2 b = nearest_point_on_boundary(e, {0.0, -5.0});
  EXPECT_NEAR(b.y, -1.0, 1e-12);
  const Vec2 c = nearest_point_on_boundary(e, {0.0, 0.0});
  EXPECT_NEAR(std::abs(c.y), 1.0, 1e-12);
  // Degenerate ellipses: a segment and a point.
  const Ellipse seg{{0.0, 0.0}, 2.0, 0.0, 0.0};
  const Vec2 s = nearest_point(seg, {5.0, 3.0});
  EXPECT_NEAR(s.x, 2.0, 1e-12);
  EXPECT_NEAR(s.y, 0.0, 1e-12);
  const Ellipse pt{{1.0, 1.0}, 0.0, 0.0, 0.3};
  const Vec2 q = nearest_point(pt, {5.0, 3.0});
  EXPECT_NEAR(q.x, 1.0, 1e-12);
  EXPECT_NEAR(q.y, 1.0, 1e-12);
  EXPECT_NEAR(distance_to_ellipse(pt, {4.0, 5.0}), 5.0, 1e-12);
}

TEST(Ellipse, RadiusInDirection) {
  const Ellipse e{{2.0, 3.0}, 4.0, 1.0, 0.5};
  EXPECT_NEAR(radius_in_direction(e, 0.5), 4.0, 1e-12);
  EXPECT_NEAR(radius_in_direction(e, 0.5 + kPi / 2), 1.0, 1e-12);
  EXPECT_NEAR(radius_in_direction(e, 0.5 + kPi), 4.0, 1e-12);
  for (double dir : {0.0, 1.0, 2.5, -2.0}) {
    const double r = radius_in_direction(e, dir);
    const Vec2 p{e.centre.x + r * std::cos(dir), e.centre.y + r * std::sin(dir)};
    const Vec2 n = nearest_point_on_boundary(e, p);
    EXPECT_NEAR(std::hypot(p.x - n.x, p.y - n.y), 0.0, 1e-9) << dir;
  }
  EXPECT_EQ(radius_in_direction({{0, 0}, 0.0, 0.0, 0.0}, 1.0), 0.0);
}

}  // namespace
}  // namespace iaplan::uq
