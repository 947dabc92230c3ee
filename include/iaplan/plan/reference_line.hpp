#pragma once
// The road reference line: the planner's only link to world coordinates (DESIGN.md §8). A polyline in the
// world frame parameterised by arc length s; the road-aligned frame has d to the left of the line.

#include <vector>

namespace iaplan::plan {

/// A world-frame point [m].
struct WorldPoint {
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
struct FrenetPoint {
  double s_m = 0.0;
  double d_m = 0.0;
};

/// A polyline reference line. Position is linear along each segment; heading is interpolated linearly
/// between vertex headings (the mean of the adjacent segment headings), so offsets d ≠ 0 map continuously;
/// curvature is the vertex heading change over the mean adjacent segment length, interpolated linearly and
/// zero at the end vertices. Beyond either end the line continues straight along the end heading.
class ReferenceLine {
 public:
  /// Throws InputError if fewer than two points remain after dropping consecutive points closer than 1 mm.
  explicit ReferenceLine(const std::vector<WorldPoint>& points);

  /// A straight line from `start` with the given heading and length (convenience for tests and benches).
  static ReferenceLine straight(WorldPoint start, double heading_rad, double length_m);

  double length_m() const { return s_.back(); }
  /// The reference line at arc length s_m (any real s; extrapolated beyond the ends).
  ReferenceLinePoint evaluate(double s_m) const;
  /// World position of the road-frame point (s, d): evaluate(s) + d · left normal at s.
  WorldPoint to_world(double s_m, double d_m) const;
  /// Nearest-segment projection of a world point (O(number of segments)).
  FrenetPoint to_frenet(WorldPoint p) const;

 private:
  int segment_of(double s_m) const;
  std::vector<WorldPoint> points_;
  std::vector<double> s_;            // arc length at each vertex
  std::vector<double> seg_heading_;  // heading of each segment
  std::vector<double> vertex_heading_;
  std::vector<double> vertex_curvature_;
};

}  // namespace iaplan::plan
