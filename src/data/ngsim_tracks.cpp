#include "ngsim_tracks.hpp"

#include "iaplan/common/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace iaplan::data::ngsim_detail {

namespace {

constexpr double kFoot_m = 0.3048;
constexpr double kMinLaneWidth_m = 1.0;
constexpr double kMaxLaneWidth_m = 20.0;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

/// Throws InputError naming `source` when the lane centres give a lane width road.json would refuse.
RoadApproximation approximate_road(const std::vector<NgsimRow>& rows, const std::string& source) {
  RoadApproximation road;
  std::map<int, std::vector<double>> lateral_by_lane;
  for (const auto& r : rows) lateral_by_lane[r.lane_id].push_back(r.local_x_m);
  for (const auto& [lane, xs] : lateral_by_lane) road.centres.emplace_back(median(xs), lane);
  std::sort(road.centres.begin(), road.centres.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<double> spacing;
  for (std::size_t i = 1; i < road.centres.size(); ++i) {
    spacing.push_back(road.centres[i - 1].first - road.centres[i].first);
  }
  road.lane_width_m = spacing.empty() ? 12.0 * kFoot_m : median(spacing);
  // road.json's readers accept lane widths of 0.1-100 m; a real road's lanes are 2.5-5 m wide.
  if (road.lane_width_m < kMinLaneWidth_m || road.lane_width_m > kMaxLaneWidth_m) {
    char width[32];
    std::snprintf(width, sizeof width, "%.3g", road.lane_width_m);
    throw InputError(source + ": the lane centres (median Local_X of each of " + std::to_string(road.centres.size()) +
                     " Lane_IDs) give a lane width of " + width + " m, expected 1 to 20 m (are Local_X and Lane_ID " +
                     "consistent?)");
  }
  road.right_edge_local_x = road.centres.front().first + 0.5 * road.lane_width_m;
  for (std::size_t i = 0; i < road.centres.size(); ++i)
    road.lane_index_of[road.centres[i].second] = static_cast<int>(i);
  return road;
}

/// Tracks on a 100 ms grid keyed on Global_Time: short gaps interpolated, long gaps split the track.
std::vector<Track> build_tracks(const std::vector<NgsimRow>& rows, const NgsimImportOptions& o, double& s_min,
                                double& s_max) {
  std::map<std::int64_t, std::vector<const NgsimRow*>> by_vehicle;
  for (const auto& r : rows) by_vehicle[r.vehicle_id].push_back(&r);
  std::vector<Track> tracks;
  const std::int64_t max_gap_ms = static_cast<std::int64_t>(std::llround(o.max_interpolated_gap_s * 1000.0));
  s_min = 1e300;
  s_max = -1e300;
  for (auto& [id, list] : by_vehicle) {
    std::stable_sort(list.begin(), list.end(),
                     [](const NgsimRow* a, const NgsimRow* b) { return a->global_time_ms < b->global_time_ms; });
    Track track;
    track.vehicle_id = id;
    const auto flush = [&] {
      if (track.samples.size() >= 2) tracks.push_back(track);
      track.samples.clear();
    };
    for (const NgsimRow* r : list) {
      Sample s;
      s.t_ms = (r->global_time_ms + kStep_ms / 2) / kStep_ms * kStep_ms;
      s.s_m = r->local_y_m;
      s.local_x_m = r->local_x_m;
      s.speed_mps = r->speed_mps;
      s.acceleration_mps2 = r->acceleration_mps2;
      s.lane_id = r->lane_id;
      s.length_m = r->length_m;
      s.width_m = r->width_m;
      s_min = std::min(s_min, s.s_m);
      s_max = std::max(s_max, s.s_m);
      if (!track.samples.empty()) {
        const Sample prev = track.samples.back();  // a copy: the interpolation below appends to samples
        const std::int64_t gap = s.t_ms - prev.t_ms;
        if (gap <= 0) continue;  // duplicate instant: keep the first row
        if (gap > max_gap_ms) {
          flush();
        } else {
          for (std::int64_t t = prev.t_ms + kStep_ms; t < s.t_ms; t += kStep_ms) {
            const double w = static_cast<double>(t - prev.t_ms) / static_cast<double>(gap);
            Sample m = track.samples.back();
            m.t_ms = t;
            m.s_m = prev.s_m + w * (s.s_m - prev.s_m);
            m.local_x_m = prev.local_x_m + w * (s.local_x_m - prev.local_x_m);
            m.speed_mps = prev.speed_mps + w * (s.speed_mps - prev.speed_mps);
            m.acceleration_mps2 = prev.acceleration_mps2 + w * (s.acceleration_mps2 - prev.acceleration_mps2);
            track.samples.push_back(m);
          }
        }
      }
      track.samples.push_back(s);
    }
    flush();
  }
  return tracks;
}

/// Road frame and derivatives: d from the right edge (positive left); vd from a 0.5 s moving average of d; vs
/// from the speed magnitude; heading from (vs, vd); yaw rate by central differences.
void derive_kinematics(std::vector<Track>& tracks, const RoadApproximation& road) {
  for (auto& tr : tracks) {
    auto& ss = tr.samples;
    const int n = static_cast<int>(ss.size());
    std::vector<double> smooth(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      ss[i].d_m = road.right_edge_local_x - ss[i].local_x_m;
      ss[i].lane_index = road.lane_index_of.at(ss[i].lane_id);
    }
    for (int i = 0; i < n; ++i) {
      double sum = 0.0;
      int count = 0;
      for (int j = std::max(0, i - 2); j <= std::min(n - 1, i + 2); ++j, ++count) sum += ss[j].d_m;
      smooth[i] = sum / count;
    }
    for (int i = 0; i < n; ++i) {
      const int a = std::max(0, i - 1), b = std::min(n - 1, i + 1);
      ss[i].vd_mps = (smooth[b] - smooth[a]) / ((b - a) * kStep_ms / 1000.0);
      ss[i].vs_mps = std::sqrt(std::max(ss[i].speed_mps * ss[i].speed_mps - ss[i].vd_mps * ss[i].vd_mps, 0.0));
      ss[i].heading_rad = std::atan2(ss[i].vd_mps, std::max(ss[i].vs_mps, 1e-3));
    }
    for (int i = 0; i < n; ++i) {
      const int a = std::max(0, i - 1), b = std::min(n - 1, i + 1);
      ss[i].yaw_rate_radps = (ss[b].heading_rad - ss[a].heading_rad) / ((b - a) * kStep_ms / 1000.0);
    }
  }
}

}  // namespace iaplan::data::ngsim_detail
