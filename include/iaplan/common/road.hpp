#pragma once
// Road geometry in our conventions (DESIGN.md §3): a reference line (the right edge of the rightmost lane,
// followed along the route) with arc length s and a lateral offset d positive to the left, and the lanes as
// offsets from it. Built by sim/ from the SUMO network; read back from road.json by data/.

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

/// The road the encounter runs on: a reference line and parallel lanes.
struct RoadGeometry {
  ReferenceLine reference;
  std::vector<LaneInfo> lanes;  ///< by index, rightmost first

  double left_edge_d_m() const;
  double right_edge_d_m() const { return 0.0; }
  /// Lane whose lateral band contains d, or -1 off the road.
  int lane_at(double d_m) const;
  /// The road sample for the predictor at arc length s, with the centre of `lane` (clamped to the lanes).
  RoadSample sample(double s_m, int lane) const;
  /// kRoadPoints samples from `start_s_m`, spaced kRoadSpacing_m, relative to `origin_s_m`.
  std::array<RoadSample, kRoadPoints> samples(double start_s_m, double origin_s_m, int lane) const;

  /// JSON text of the geometry (road.json, next to episode logs).
  std::string to_json() const;
  /// Parses road.json text; throws InputError naming `source` on a malformed file.
  static RoadGeometry from_json(const std::string& text, const std::string& source);
};

}  // namespace iaplan
