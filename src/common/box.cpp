#include "iaplan/common/box.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace iaplan {
namespace {

using Corners = std::array<std::array<double, 2>, 4>;

Corners corners(const OrientedBox& b) {
  const double c = std::cos(b.heading_rad);
  const double s = std::sin(b.heading_rad);
  const double hl = 0.5 * b.length_m;
  const double hw = 0.5 * b.width_m;
  Corners out{};
  const double signs[4][2] = {{1, 1}, {1, -1}, {-1, -1}, {-1, 1}};
  for (int i = 0; i < 4; ++i) {
    const double lx = signs[i][0] * hl;
    const double ly = signs[i][1] * hw;
    out[static_cast<std::size_t>(i)] = {b.x_m + c * lx - s * ly, b.y_m + s * lx + c * ly};
  }
  return out;
}

bool separated_on_axes(const Corners& a, const Corners& b, const Corners& axes_from) {
  for (int i = 0; i < 2; ++i) {
    const auto& p0 = axes_from[static_cast<std::size_t>(i)];
    const auto& p1 = axes_from[static_cast<std::size_t>(i) + 1];
    const double ax = -(p1[1] - p0[1]);
    const double ay = p1[0] - p0[0];
    double amin = std::numeric_limits<double>::infinity();
    double amax = -amin;
    double bmin = amin;
    double bmax = -amin;
    for (const auto& p : a) {
      const double v = p[0] * ax + p[1] * ay;
      amin = std::min(amin, v);
      amax = std::max(amax, v);
    }
    for (const auto& p : b) {
      const double v = p[0] * ax + p[1] * ay;
      bmin = std::min(bmin, v);
      bmax = std::max(bmax, v);
    }
    if (amax < bmin || bmax < amin) {
      return true;
    }
  }
  return false;
}

double point_segment_distance(const std::array<double, 2>& p, const std::array<double, 2>& a,
                              const std::array<double, 2>& b) {
  const double ux = b[0] - a[0];
  const double uy = b[1] - a[1];
  const double len2 = ux * ux + uy * uy;
  double t = len2 > 0.0 ? ((p[0] - a[0]) * ux + (p[1] - a[1]) * uy) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(p[0] - (a[0] + t * ux), p[1] - (a[1] + t * uy));
}

}  // namespace

bool boxes_overlap(const OrientedBox& a, const OrientedBox& b) {
  const Corners ca = corners(a);
  const Corners cb = corners(b);
  return !separated_on_axes(ca, cb, ca) && !separated_on_axes(ca, cb, cb);
}

double box_distance_m(const OrientedBox& a, const OrientedBox& b) {
  if (boxes_overlap(a, b)) {
    return 0.0;
  }
  const Corners ca = corners(a);
  const Corners cb = corners(b);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < 4; ++i) {
    for (std::size_t j = 0; j < 4; ++j) {
      best = std::min(best, point_segment_distance(ca[i], cb[j], cb[(j + 1) % 4]));
      best = std::min(best, point_segment_distance(cb[i], ca[j], ca[(j + 1) % 4]));
    }
  }
  return best;
}

}  // namespace iaplan
