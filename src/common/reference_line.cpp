#include "iaplan/common/reference_line.hpp"

#include "iaplan/common/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace iaplan {
namespace {

constexpr double kPi = 3.14159265358979323846;

double wrap_angle(double a) {
  while (a > kPi) {
    a -= 2.0 * kPi;
  }
  while (a <= -kPi) {
    a += 2.0 * kPi;
  }
  return a;
}

}  // namespace

ReferenceLine::ReferenceLine(const std::vector<Point2>& points) {
  for (const Point2& p : points) {
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m)) {
      throw InputError("reference line: non-finite point");
    }
    if (points_.empty() || std::hypot(p.x_m - points_.back().x_m, p.y_m - points_.back().y_m) >= 1e-3) {
      points_.push_back(p);
    }
  }
  if (points_.size() < 2) {
    throw InputError("reference line: need at least two distinct points, got " + std::to_string(points_.size()));
  }
  const std::size_t n = points_.size();
  s_.assign(n, 0.0);
  seg_heading_.resize(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double dx = points_[i + 1].x_m - points_[i].x_m;
    const double dy = points_[i + 1].y_m - points_[i].y_m;
    s_[i + 1] = s_[i] + std::hypot(dx, dy);
    seg_heading_[i] = std::atan2(dy, dx);
  }
  vertex_heading_.resize(n);
  vertex_curvature_.assign(n, 0.0);
  vertex_heading_[0] = seg_heading_[0];
  vertex_heading_[n - 1] = seg_heading_[n - 2];
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double turn = wrap_angle(seg_heading_[i] - seg_heading_[i - 1]);
    // The vertex tangent leans towards the longer segment (the mean of the headings weighted by the segments'
    // lengths; equal chords, as on a sampled arc, give the plain mean). A long straight after a short one (an
    // edge after SUMO's junction, where the road turns at a node) so stays straight: with the plain mean its
    // Hermite curve started half the turn off its chord and bulged 3.6 m sideways over a 1.4 km edge after a
    // 2° turn, which put the planner's lanes beside SUMO's (docs/roads.md, "The bend failure").
    const double before = s_[i] - s_[i - 1];
    const double after = s_[i + 1] - s_[i];
    vertex_heading_[i] = wrap_angle(seg_heading_[i - 1] + turn * after / (before + after));
    vertex_curvature_[i] = turn / (0.5 * (s_[i + 1] - s_[i - 1]));
  }
  // Per vertex the unit tangent, per segment whether it is straight (both vertex headings along it: the
  // Hermite curve is then the chord, evaluated without trigonometry).
  tangent_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    tangent_[i] = {std::cos(vertex_heading_[i]), std::sin(vertex_heading_[i])};
  }
  straight_.resize(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    straight_[i] = std::abs(wrap_angle(vertex_heading_[i] - seg_heading_[i])) < 1e-12 &&
                   std::abs(wrap_angle(vertex_heading_[i + 1] - seg_heading_[i])) < 1e-12;
  }
}

ReferenceLine ReferenceLine::straight(Point2 start, double heading_rad, double length_m) {
  return ReferenceLine(
      {start, {start.x_m + length_m * std::cos(heading_rad), start.y_m + length_m * std::sin(heading_rad)}});
}

int ReferenceLine::segment_of(double s_m) const {
  const auto it = std::upper_bound(s_.begin(), s_.end(), s_m);
  const int idx = static_cast<int>(it - s_.begin()) - 1;
  return std::clamp(idx, 0, static_cast<int>(s_.size()) - 2);
}

ReferenceLinePoint ReferenceLine::evaluate(double s_m) const {
  ReferenceLinePoint r;
  const std::size_t last = s_.size() - 1;
  if (s_m <= 0.0 || s_m >= s_[last]) {
    const bool at_start = s_m <= 0.0;
    const Point2& p = at_start ? points_[0] : points_[last];
    const double h = at_start ? seg_heading_.front() : seg_heading_.back();
    const double ds = at_start ? s_m : s_m - s_[last];
    r.x_m = p.x_m + ds * std::cos(h);
    r.y_m = p.y_m + ds * std::sin(h);
    r.heading_rad = h;
    r.curvature_1pm = 0.0;
    return r;
  }
  const int i = segment_of(s_m);
  const double len = s_[i + 1] - s_[i];
  const double f = (s_m - s_[i]) / len;
  if (straight_[static_cast<std::size_t>(i)]) {
    r.x_m = points_[i].x_m + f * (points_[i + 1].x_m - points_[i].x_m);
    r.y_m = points_[i].y_m + f * (points_[i + 1].y_m - points_[i].y_m);
    r.heading_rad = seg_heading_[i];
    r.curvature_1pm = vertex_curvature_[i] + f * (vertex_curvature_[i + 1] - vertex_curvature_[i]);
    return r;
  }
  // Cubic Hermite between the vertices with the vertex headings as tangents (magnitude: the chord length):
  // through every vertex, and its heading is the direction of its own motion, so a path at constant d is
  // as smooth as the road. (Linear chords with interpolated headings put the position up to the chord's
  // sagitta off the curve the heading describes: 0.11 m for 20 m chords on R = 450 m, which made every
  // replan on a curve start from a lateral jump.) A straight segment stays linear.
  const double f2 = f * f;
  const double f3 = f2 * f;
  const double h00 = 2.0 * f3 - 3.0 * f2 + 1.0;
  const double h10 = f3 - 2.0 * f2 + f;
  const double h01 = -2.0 * f3 + 3.0 * f2;
  const double h11 = f3 - f2;
  const double t0x = len * tangent_[i].x_m;
  const double t0y = len * tangent_[i].y_m;
  const double t1x = len * tangent_[i + 1].x_m;
  const double t1y = len * tangent_[i + 1].y_m;
  const Point2& p0 = points_[i];
  const Point2& p1 = points_[i + 1];
  r.x_m = h00 * p0.x_m + h10 * t0x + h01 * p1.x_m + h11 * t1x;
  r.y_m = h00 * p0.y_m + h10 * t0y + h01 * p1.y_m + h11 * t1y;
  const double d00 = 6.0 * f2 - 6.0 * f;
  const double d10 = 3.0 * f2 - 4.0 * f + 1.0;
  const double d11 = 3.0 * f2 - 2.0 * f;
  const double dx = d00 * (p0.x_m - p1.x_m) + d10 * t0x + d11 * t1x;
  const double dy = d00 * (p0.y_m - p1.y_m) + d10 * t0y + d11 * t1y;
  r.heading_rad = std::atan2(dy, dx);
  r.curvature_1pm = vertex_curvature_[i] + f * (vertex_curvature_[i + 1] - vertex_curvature_[i]);
  return r;
}

Point2 ReferenceLine::to_world(double s_m, double d_m) const {
  const ReferenceLinePoint r = evaluate(s_m);
  return {r.x_m - d_m * std::sin(r.heading_rad), r.y_m + d_m * std::cos(r.heading_rad)};
}

Frenet ReferenceLine::to_frenet(Point2 p) const {
  Frenet best;
  double best_dist = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < points_.size(); ++i) {
    const double ux = std::cos(seg_heading_[i]);
    const double uy = std::sin(seg_heading_[i]);
    const double dx = p.x_m - points_[i].x_m;
    const double dy = p.y_m - points_[i].y_m;
    double along = dx * ux + dy * uy;
    const double len = s_[i + 1] - s_[i];
    const bool first = i == 0;
    const bool last = i + 2 == points_.size();
    if (!first) {
      along = std::max(along, 0.0);
    }
    if (!last) {
      along = std::min(along, len);
    }
    const double lateral = -dx * uy + dy * ux;
    const double cx = dx - along * ux;
    const double cy = dy - along * uy;
    const double dist = std::hypot(cx, cy);
    if (dist < best_dist) {
      best_dist = dist;
      best.s_m = s_[i] + along;
      best.d_m = lateral;
    }
  }
  // Refine along the interpolated heading so that to_frenet inverts to_world (which offsets along the
  // interpolated normal): a few Newton steps on the along-track error.
  for (int k = 0; k < 3; ++k) {
    const ReferenceLinePoint r = evaluate(best.s_m);
    const double tx = std::cos(r.heading_rad);
    const double ty = std::sin(r.heading_rad);
    const double dx = p.x_m - r.x_m;
    const double dy = p.y_m - r.y_m;
    const double along = dx * tx + dy * ty;
    best.d_m = -dx * ty + dy * tx;
    if (std::abs(along) < 1e-9) {
      break;
    }
    best.s_m += along / std::max(0.1, 1.0 - r.curvature_1pm * best.d_m);
  }
  return best;
}

}  // namespace iaplan
