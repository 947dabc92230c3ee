#pragma once
// The track stage of `iaplan import-ngsim` (src/data/ngsim.cpp): NGSIM rows → one gap-free 100 ms track per
// vehicle, in the road frame of the approximated straight road (DESIGN.md §3). Private to data/.

#include "iaplan/data/ngsim.hpp"

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace iaplan::data::ngsim_detail {

constexpr std::int64_t kStep_ms = 100;  // NGSIM is 10 Hz

struct Sample {
  std::int64_t t_ms = 0;
  double s_m = 0.0;        // longitudinal (Local_Y)
  double local_x_m = 0.0;  // lateral from the left edge
  double speed_mps = 0.0;
  double acceleration_mps2 = 0.0;
  int lane_id = 0;
  double length_m = 0.0;
  double width_m = 0.0;
  // Derived.
  double d_m = 0.0, vs_mps = 0.0, vd_mps = 0.0, heading_rad = 0.0, yaw_rate_radps = 0.0;
  int lane_index = 0;
};

struct Track {
  std::int64_t vehicle_id = 0;
  std::vector<Sample> samples;  // every 100 ms, no gaps
  std::int64_t t0() const { return samples.front().t_ms; }
  std::int64_t t1() const { return samples.back().t_ms; }
  const Sample* at(std::int64_t t_ms) const {
    if (t_ms < t0() || t_ms > t1()) return nullptr;
    return &samples[static_cast<std::size_t>((t_ms - t0()) / kStep_ms)];
  }
};

/// The road of DESIGN.md §3 approximated from the data: lane centres as medians of the lateral position per
/// NGSIM lane (rightmost first), the median spacing as the width.
struct RoadApproximation {
  std::vector<std::pair<double, int>> centres;  // (local_x centre, NGSIM lane id), rightmost first
  double lane_width_m = 0.0;
  double right_edge_local_x = 0.0;
  std::map<int, int> lane_index_of;  // NGSIM lane id → our index (0 = rightmost)
};

/// Throws InputError naming `source` when the lane centres give a lane width road.json would refuse.
RoadApproximation approximate_road(const std::vector<NgsimRow>& rows, const std::string& source);

/// Tracks on a 100 ms grid keyed on Global_Time: short gaps interpolated, long gaps split the track.
std::vector<Track> build_tracks(const std::vector<NgsimRow>& rows, const NgsimImportOptions& o, double& s_min,
                                double& s_max);

/// Road frame and derivatives: d from the right edge (positive left); vd from a 0.5 s moving average of d; vs
/// from the speed magnitude; heading from (vs, vd); yaw rate by central differences.
void derive_kinematics(std::vector<Track>& tracks, const RoadApproximation& road);

}  // namespace iaplan::data::ngsim_detail
