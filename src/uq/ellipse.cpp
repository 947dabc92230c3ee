#include "iaplan/uq/ellipse.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <utility>

namespace iaplan::uq {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Length of (a, b) without overflow.
double robust_length(double a, double b) { return std::hypot(a, b); }

// Root of g(s) = (r0 z0/(s + r0))² + (z1/(s + 1))² − 1 by bisection (Eberly). z0, z1 > 0, r0 ≥ 1.
double get_root(double r0, double z0, double z1, double g) {
  const double n0 = r0 * z0;
  double s0 = z1 - 1.0;
  double s1 = g < 0.0 ? 0.0 : robust_length(n0, z1) - 1.0;
  double s = 0.0;
  for (int i = 0; i < 200; ++i) {
    s = 0.5 * (s0 + s1);
    if (s == s0 || s == s1) {
      break;
    }
    const double ratio0 = n0 / (s + r0);
    const double ratio1 = z1 / (s + 1.0);
    const double gs = ratio0 * ratio0 + ratio1 * ratio1 - 1.0;
    if (gs > 0.0) {
      s0 = s;
    } else if (gs < 0.0) {
      s1 = s;
    } else {
      break;
    }
  }
  return s;
}

// Nearest point on the axis-aligned ellipse (x/e0)² + (y/e1)² = 1, e0 ≥ e1 ≥ 0, to (y0, y1) with y0, y1 ≥ 0.
Vec2 nearest_first_quadrant(double e0, double e1, double y0, double y1) {
  if (e0 <= 0.0) {
    return {0.0, 0.0};
  }
  if (e1 <= 0.0) {
    return {std::min(y0, e0), 0.0};  // the ellipse is the segment [−e0, e0] × {0}
  }
  if (y1 > 0.0) {
    if (y0 > 0.0) {
      const double z0 = y0 / e0;
      const double z1 = y1 / e1;
      const double g = z0 * z0 + z1 * z1 - 1.0;
      if (g != 0.0) {
        const double r0 = (e0 / e1) * (e0 / e1);
        const double sbar = get_root(r0, z0, z1, g);
        return {r0 * y0 / (sbar + r0), y1 / (sbar + 1.0)};
      }
      return {y0, y1};
    }
    return {0.0, e1};
  }
  const double numer0 = e0 * y0;
  const double denom0 = e0 * e0 - e1 * e1;
  if (numer0 < denom0) {
    const double xde0 = numer0 / denom0;
    return {e0 * xde0, e1 * std::sqrt(std::max(0.0, 1.0 - xde0 * xde0))};
  }
  return {e0, 0.0};
}

// p in the ellipse's own frame (major axis along the first coordinate).
Vec2 to_local(const Ellipse& e, Vec2 p) {
  const double c = std::cos(e.angle_rad);
  const double s = std::sin(e.angle_rad);
  const double dx = p.x - e.centre.x;
  const double dy = p.y - e.centre.y;
  return {c * dx + s * dy, -s * dx + c * dy};
}

Vec2 to_frame(const Ellipse& e, Vec2 q) {
  const double c = std::cos(e.angle_rad);
  const double s = std::sin(e.angle_rad);
  return {e.centre.x + c * q.x - s * q.y, e.centre.y + s * q.x + c * q.y};
}

}  // namespace

double chi_square_2dof(double confidence) {
  assert(confidence > 0.0 && confidence < 1.0);
  return -2.0 * std::log1p(-confidence);
}

Ellipse ellipse_from_covariance(const Covariance2& cov, double confidence, Vec2 centre) {
  const double f = chi_square_2dof(confidence);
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

bool contains(const Ellipse& e, Vec2 p) {
  const Vec2 q = to_local(e, p);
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

Vec2 nearest_point_on_boundary(const Ellipse& e, Vec2 p) {
  const Vec2 q = to_local(e, p);
  double e0 = e.semi_major_m;
  double e1 = e.semi_minor_m;
  double y0 = std::abs(q.x);
  double y1 = std::abs(q.y);
  const bool swapped = e1 > e0;
  if (swapped) {
    std::swap(e0, e1);
    std::swap(y0, y1);
  }
  Vec2 r = nearest_first_quadrant(e0, e1, y0, y1);
  if (swapped) {
    std::swap(r.x, r.y);
  }
  r.x = std::copysign(r.x, q.x);
  r.y = std::copysign(r.y, q.y);
  return to_frame(e, r);
}

Vec2 nearest_point(const Ellipse& e, Vec2 p) { return contains(e, p) ? p : nearest_point_on_boundary(e, p); }

double distance_to_ellipse(const Ellipse& e, Vec2 p) {
  if (contains(e, p)) {
    return 0.0;
  }
  const Vec2 n = nearest_point_on_boundary(e, p);
  return std::hypot(p.x - n.x, p.y - n.y);
}

double radius_in_direction(const Ellipse& e, double direction_rad) {
  const double a = e.semi_major_m;
  const double b = e.semi_minor_m;
  const double phi = direction_rad - e.angle_rad;
  const double c = std::cos(phi);
  const double s = std::sin(phi);
  if (a <= 0.0) {
    return 0.0;
  }
  if (b <= 0.0) {
    return std::abs(s) < 1e-12 ? a : 0.0;
  }
  // r such that (r c / a)² + (r s / b)² = 1.
  return a * b / std::sqrt(b * b * c * c + a * a * s * s);
}

}  // namespace iaplan::uq
