#include "iaplan/uq/ellipse.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

namespace iaplan::uq {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Root of g(s) = (r0 z0/(s + r0))² + (z1/(s + 1))² − 1 (Eberly's formulation), z0, z1 > 0, r0 ≥ 1. g is convex
// and decreasing on s > −1. Started at a lower bound of the root (g ≥ 0 there), Newton's method increases
// monotonically to the root (Eberly uses bisection, which needs up to ~1000 steps
// near s = 0; Newton needs a handful).
double get_root(double r0, double z0, double z1) {
  const double n0 = r0 * z0;
  // Lower bounds of the root: one term of g equals 1 at z1 − 1 and at n0 − r0; and since s + 1 ≤ s + r0,
  // g(|(n0, z1)| − r0) ≥ 0 as well (the tightest far from the ellipse).
  double s = std::max({z1 - 1.0, n0 - r0, std::sqrt(n0 * n0 + z1 * z1) - r0});
  for (int i = 0; i < 100; ++i) {
    const double a = s + r0;
    const double b = s + 1.0;
    const double inv_ab = 1.0 / (a * b);  // one division for both reciprocals
    const double inv0 = b * inv_ab;
    const double inv1 = a * inv_ab;
    const double ratio0 = n0 * inv0;
    const double ratio1 = z1 * inv1;
    const double g = ratio0 * ratio0 + ratio1 * ratio1 - 1.0;
    if (g <= 0.0) {
      break;
    }
    const double dg = -2.0 * (ratio0 * ratio0 * inv0 + ratio1 * ratio1 * inv1);
    const double step = -g / dg;
    s += step;
    if (step <= 1e-11 * (1.0 + std::abs(s))) {  // quadratic convergence: the next step is ~1e-22
      break;
    }
  }
  return s;
}

// Constants of the first-quadrant problem for e0 ≥ e1 > 0.
struct QuadrantConstants {
  double e0 = 0.0;
  double e1 = 0.0;
  double inv_e0 = 0.0;
  double inv_e1 = 0.0;
  double r0 = 1.0;      // (e0/e1)²
  double denom0 = 0.0;  // e0² − e1²
};

QuadrantConstants quadrant_constants(double e0, double e1) {
  QuadrantConstants q;
  q.e0 = e0;
  q.e1 = e1;
  if (e0 > 0.0 && e1 > 0.0) {
    q.inv_e0 = 1.0 / e0;
    q.inv_e1 = 1.0 / e1;
    q.r0 = (e0 * q.inv_e1) * (e0 * q.inv_e1);
  }
  q.denom0 = e0 * e0 - e1 * e1;
  return q;
}

// Nearest point on the axis-aligned ellipse (x/e0)² + (y/e1)² = 1, e0 ≥ e1 ≥ 0, to (y0, y1) with y0, y1 ≥ 0.
Vec2 nearest_first_quadrant(const QuadrantConstants& k, double y0, double y1) {
  const double e0 = k.e0;
  const double e1 = k.e1;
  if (e0 <= 0.0) {
    return {0.0, 0.0};
  }
  if (e1 <= 0.0) {
    return {std::min(y0, e0), 0.0};  // the ellipse is the segment [−e0, e0] × {0}
  }
  if (y1 > 0.0) {
    if (y0 > 0.0) {
      const double z0 = y0 * k.inv_e0;
      const double z1 = y1 * k.inv_e1;
      const double g = z0 * z0 + z1 * z1 - 1.0;
      if (g != 0.0) {
        const double sbar = get_root(k.r0, z0, z1);
        return {k.r0 * y0 / (sbar + k.r0), y1 / (sbar + 1.0)};
      }
      return {y0, y1};
    }
    return {0.0, e1};
  }
  const double numer0 = e0 * y0;
  if (numer0 < k.denom0) {
    const double xde0 = numer0 / k.denom0;
    return {e0 * xde0, e1 * std::sqrt(std::max(0.0, 1.0 - xde0 * xde0))};
  }
  return {e0, 0.0};
}

// p in the ellipse's own frame (major axis along the first coordinate).
Vec2 to_local(const Ellipse& e, double c, double s, Vec2 p) {
  const double dx = p.x - e.centre.x;
  const double dy = p.y - e.centre.y;
  return {c * dx + s * dy, -s * dx + c * dy};
}

Vec2 to_frame(const Ellipse& e, double c, double s, Vec2 q) {
  return {e.centre.x + c * q.x - s * q.y, e.centre.y + s * q.x + c * q.y};
}

bool contains_local(const Ellipse& e, Vec2 q) {
  const double a = e.semi_major_m;
  const double b = e.semi_minor_m;
  constexpr double kTol = 1e-12;
  if (a <= 0.0) {
    return std::hypot(q.x, q.y) <= kTol;
  }
  if (b <= 0.0) {
    return std::abs(q.y) <= kTol && std::abs(q.x) <= a + kTol;
  }
  return (q.x / a) * (q.x / a) + (q.y / b) * (q.y / b) <= 1.0 + kTol;
}

Vec2 nearest_local(const QuadrantConstants& k, bool swapped, Vec2 q) {
  double y0 = std::abs(q.x);
  double y1 = std::abs(q.y);
  if (swapped) {
    std::swap(y0, y1);
  }
  Vec2 r = nearest_first_quadrant(k, y0, y1);
  if (swapped) {
    std::swap(r.x, r.y);
  }
  r.x = std::copysign(r.x, q.x);
  r.y = std::copysign(r.y, q.y);
  return r;
}

// Radius along the direction (c, s) given in the ellipse's own frame.
double radius_local(const Ellipse& e, double c, double s) {
  const double a = e.semi_major_m;
  const double b = e.semi_minor_m;
  if (a <= 0.0) {
    return 0.0;
  }
  if (b <= 0.0) {
    return std::abs(s) < 1e-12 ? a : 0.0;
  }
  // r such that (r c / a)² + (r s / b)² = 1.
  return a * b / std::sqrt(b * b * c * c + a * a * s * s);
}

}  // namespace

double chi_square_2dof(double confidence) {
  assert(confidence > 0.0 && confidence < 1.0);
  return -2.0 * std::log1p(-confidence);
}

Ellipse ellipse_from_covariance(const Covariance2& cov, double confidence, Vec2 centre) {
  return ellipse_from_radius(cov, std::sqrt(chi_square_2dof(confidence)), centre);
}

Ellipse ellipse_from_uncertainty(const StepUncertainty& u, Vec2 predicted) {
  return ellipse_from_radius(u.covariance, u.radius, {predicted.x + u.bias.s_m, predicted.y + u.bias.d_m});
}

Ellipse ellipse_from_radius(const Covariance2& cov, double radius, Vec2 centre) {
  const double f = radius * radius;
  const double mean = 0.5 * (cov.ss + cov.dd);
  const double half_diff = 0.5 * (cov.ss - cov.dd);
  const double root = std::hypot(half_diff, cov.sd);
  const double eta1 = std::max(0.0, mean + root);
  const double eta2 = std::max(0.0, mean - root);
  Ellipse e;
  e.centre = centre;
  e.semi_major_m = std::sqrt(f * eta1);
  e.semi_minor_m = std::sqrt(f * eta2);
  // Major eigenvector of [[a, b], [b, c]] is at ½·atan2(2b, a − c); in (−π/2, π/2].
  double angle = 0.5 * std::atan2(2.0 * cov.sd, cov.ss - cov.dd);
  if (angle <= -0.5 * kPi) {
    angle += kPi;
  }
  e.angle_rad = angle;
  return e;
}

PreparedEllipse::PreparedEllipse(const Ellipse& e) : e_(e), cos_(std::cos(e.angle_rad)), sin_(std::sin(e.angle_rad)) {
  swapped_ = e.semi_minor_m > e.semi_major_m;
  const QuadrantConstants k = swapped_ ? quadrant_constants(e.semi_minor_m, e.semi_major_m)
                                       : quadrant_constants(e.semi_major_m, e.semi_minor_m);
  e0_ = k.e0;
  e1_ = k.e1;
  inv_e0_ = k.inv_e0;
  inv_e1_ = k.inv_e1;
  r0_ = k.r0;
  denom0_ = k.denom0;
}

bool PreparedEllipse::contains(Vec2 p) const { return contains_local(e_, to_local(e_, cos_, sin_, p)); }

Vec2 PreparedEllipse::nearest_point_on_boundary(Vec2 p) const {
  const QuadrantConstants k{e0_, e1_, inv_e0_, inv_e1_, r0_, denom0_};
  return to_frame(e_, cos_, sin_, nearest_local(k, swapped_, to_local(e_, cos_, sin_, p)));
}

Vec2 PreparedEllipse::nearest_point(Vec2 p) const {
  const Vec2 q = to_local(e_, cos_, sin_, p);
  if (contains_local(e_, q)) {
    return p;
  }
  const QuadrantConstants k{e0_, e1_, inv_e0_, inv_e1_, r0_, denom0_};
  return to_frame(e_, cos_, sin_, nearest_local(k, swapped_, q));
}

double PreparedEllipse::radius_along(double ux, double uy) const {
  return radius_local(e_, cos_ * ux + sin_ * uy, -sin_ * ux + cos_ * uy);
}

bool contains(const Ellipse& e, Vec2 p) { return PreparedEllipse(e).contains(p); }

Vec2 nearest_point_on_boundary(const Ellipse& e, Vec2 p) { return PreparedEllipse(e).nearest_point_on_boundary(p); }

Vec2 nearest_point(const Ellipse& e, Vec2 p) { return PreparedEllipse(e).nearest_point(p); }

double distance_to_ellipse(const Ellipse& e, Vec2 p) {
  const PreparedEllipse pe(e);
  if (pe.contains(p)) {
    return 0.0;
  }
  const Vec2 n = pe.nearest_point_on_boundary(p);
  return std::hypot(p.x - n.x, p.y - n.y);
}

double radius_in_direction(const Ellipse& e, double direction_rad) {
  const double phi = direction_rad - e.angle_rad;
  return radius_local(e, std::cos(phi), std::sin(phi));
}

}  // namespace iaplan::uq
