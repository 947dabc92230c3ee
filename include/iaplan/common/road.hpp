#pragma once
// Road geometry in our conventions (DESIGN.md §3): a reference line (the right edge of the rightmost lane at
// the route's start, followed continuously along the lanes it connects to) with arc length s and a lateral
// offset d positive to the left, and the lanes as offsets from it. Where the lane layout changes along the
// route (a lane added or dropped), a section starts; lanes added to the right of the reference line have
// negative offsets. Built by sim/ from the SUMO network; read back from road.json by data/.

#include "iaplan/common/prediction.hpp"
#include "iaplan/common/reference_line.hpp"

#include <string>
#include <vector>

namespace iaplan {

struct LaneInfo {
  int index = 0;  ///< SUMO lane index: 0 is the rightmost lane
  double width_m = 3.5;
  double centre_d_m = 1.75;  ///< lateral offset of the lane centre from the reference line
  double speed_limit_mps = 0.0;
};

/// A stretch of road from `s_begin_m` on (to the next section) whose lanes differ from the previous one.
struct RoadSection {
  double s_begin_m = 0.0;
  std::vector<LaneInfo> lanes;  ///< by SUMO index on that stretch, rightmost first
  /// The taper before it (SUMO's junction between the edges): over [s_begin_m − taper_m, s_begin_m) the lanes
  /// are still the previous layout's, but the drivable edges move linearly from the previous layout's to this
  /// one's (a dropped lane narrows to nothing, an added one opens). 0: the layout changes in a step.
  double taper_m = 0.0;
};

/// The road the encounter runs on: a reference line and its lanes.
struct RoadGeometry {
  ReferenceLine reference;
  std::vector<LaneInfo> lanes;        ///< where the route begins (and everywhere when `sections` is empty)
  std::vector<RoadSection> sections;  ///< later stretches with another layout, by increasing s_begin_m

  /// The lanes at arc length s.
  const std::vector<LaneInfo>& lanes_at(double s_m) const;
  /// The edges of the lanes at s (the predictor's road features).
  double left_edge_d_m(double s_m = 0.0) const;
  double right_edge_d_m(double s_m = 0.0) const;
  /// The edges of the drivable surface at s: the lanes' edges, narrowed or widened along a section's taper.
  double drivable_left_edge_d_m(double s_m) const;
  double drivable_right_edge_d_m(double s_m) const;
  /// Whether (s, d) lies on the drivable surface (between the drivable edges).
  bool on_road(double s_m, double d_m) const;
  /// SUMO index of the lane whose lateral band contains d at arc length s, or -1 off the road.
  int lane_at(double s_m, double d_m) const;
  /// The lane at the route's start (a road with one layout).
  int lane_at(double d_m) const { return lane_at(0.0, d_m); }
  /// SUMO index of the lane at s whose centre is nearest to d (on the road or off it).
  int nearest_lane(double s_m, double d_m) const;
  /// The lane of index `lane` at s (clamped to the lanes there).
  const LaneInfo& lane(double s_m, int lane) const;
  /// The road sample for the predictor at arc length s, with the centre of `lane` (clamped to the lanes at s).
  RoadSample sample(double s_m, int lane) const;
  /// kRoadPoints samples from `start_s_m`, spaced kRoadSpacing_m, relative to `origin_s_m`.
  std::array<RoadSample, kRoadPoints> samples(double start_s_m, double origin_s_m, int lane) const;

  /// JSON text of the geometry (road.json, next to episode logs).
  std::string to_json() const;
  /// Parses road.json text; throws InputError naming `source` on a malformed file.
  static RoadGeometry from_json(const std::string& text, const std::string& source);
};

}  // namespace iaplan
