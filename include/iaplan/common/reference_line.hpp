#pragma once
// The road reference line (DESIGN.md §3, §8): a polyline in the world frame parameterised by arc length s;
// the road-aligned frame has d to the left of the line. The co-simulation builds it from the network (the
// right edge of lane 0 along the route); it is the planner's only link to world coordinates.

#include <vector>

namespace iaplan {

/// A world-frame point [m].
struct Point2 {
  double x_m = 0.0;
  double y_m = 0.0;
};

/// The reference line at one arc length: position, heading (CCW from +x) and signed curvature (left
/// positive).
struct ReferenceLinePoint {
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;
  double curvature_1pm = 0.0;
};

/// A world-frame point expressed in the road-aligned frame.
struct Frenet {
  double s_m = 0.0;
  double d_m = 0.0;
};

/// A reference line through a polyline's vertices. Between two vertices the position is the cubic Hermite
/// curve whose tangents are the vertex headings (the mean of the adjacent segment headings weighted by their
/// lengths, so that a long straight beside a short segment stays straight), and the heading
/// is that curve's own direction, so position and heading agree and offsets d ≠ 0 map smoothly (a straight
/// segment stays linear). s is the chord length along the polyline. Curvature is the vertex heading change
/// over the mean adjacent segment length, interpolated linearly and zero at the end vertices. Beyond either
/// end the line continues straight along the end heading.
class ReferenceLine {
 public:
  /// An empty line (length 0) to assign to later; evaluate() and the projections need a real line.
  ReferenceLine() = default;
  /// Throws InputError if fewer than two points remain after dropping consecutive points closer than 1 mm.
  explicit ReferenceLine(const std::vector<Point2>& points);

  /// A straight line from `start` with the given heading and length (convenience for tests and benches).
  static ReferenceLine straight(Point2 start, double heading_rad, double length_m);

  double length_m() const { return s_.empty() ? 0.0 : s_.back(); }
  /// The reference line at arc length s_m (any real s; extrapolated beyond the ends).
  ReferenceLinePoint evaluate(double s_m) const;
  /// World position of the road-frame point (s, d): evaluate(s) + d · left normal at s.
  Point2 to_world(double s_m, double d_m) const;
  Point2 to_world(const Frenet& f) const { return to_world(f.s_m, f.d_m); }
  /// Nearest-segment projection of a world point (O(number of segments)), refined along the interpolated
  /// heading so that to_frenet(to_world(s, d)) = (s, d).
  Frenet to_frenet(Point2 p) const;
  /// Heading [rad, CCW from +x] and signed curvature [1/m, left positive] at s (as evaluate()).
  double heading_rad(double s_m) const { return evaluate(s_m).heading_rad; }
  double curvature_1pm(double s_m) const { return evaluate(s_m).curvature_1pm; }
  const std::vector<Point2>& points() const { return points_; }

 private:
  int segment_of(double s_m) const;
  std::vector<Point2> points_;
  std::vector<double> s_;            // arc length at each vertex
  std::vector<double> seg_heading_;  // heading of each segment
  std::vector<double> vertex_heading_;
  std::vector<double> vertex_curvature_;
  std::vector<Point2> tangent_;  // unit tangent at each vertex (cos, sin of its heading)
  std::vector<char> straight_;   // per segment: both vertex tangents along the chord
};

}  // namespace iaplan
