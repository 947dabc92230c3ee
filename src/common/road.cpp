#include "iaplan/common/road.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/json_read.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace iaplan {

double RoadGeometry::left_edge_d_m() const {
  if (lanes.empty()) {
    return 0.0;
  }
  return lanes.back().centre_d_m + 0.5 * lanes.back().width_m;
}

int RoadGeometry::lane_at(double d_m) const {
  for (const auto& lane : lanes) {
    if (d_m >= lane.centre_d_m - 0.5 * lane.width_m && d_m < lane.centre_d_m + 0.5 * lane.width_m) {
      return lane.index;
    }
  }
  return -1;
}

RoadSample RoadGeometry::sample(double s_m, int lane) const {
  RoadSample out;
  out.s_m = s_m;
  if (lanes.empty()) {
    return out;
  }
  const auto& info = lanes[static_cast<std::size_t>(std::clamp(lane, 0, static_cast<int>(lanes.size()) - 1))];
  out.centre_d_m = info.centre_d_m;
  out.left_d_m = left_edge_d_m();
  out.right_d_m = right_edge_d_m();
  out.speed_limit_mps = info.speed_limit_mps;
  out.curvature_1pm = reference.curvature_1pm(s_m);
  out.valid = s_m >= 0.0 && s_m <= reference.length_m();
  return out;
}

std::array<RoadSample, kRoadPoints> RoadGeometry::samples(double start_s_m, double origin_s_m, int lane) const {
  std::array<RoadSample, kRoadPoints> out{};
  for (int i = 0; i < kRoadPoints; ++i) {
    const double s = start_s_m + i * kRoadSpacing_m;
    out[static_cast<std::size_t>(i)] = sample(s, lane);
    out[static_cast<std::size_t>(i)].s_m = s - origin_s_m;
  }
  return out;
}

std::string RoadGeometry::to_json() const {
  nlohmann::json j;
  j["format"] = "iaplan-road";
  j["version"] = 1;
  nlohmann::json pts = nlohmann::json::array();
  for (const auto& p : reference.points()) {
    pts.push_back({p.x_m, p.y_m});
  }
  j["reference_line"] = pts;
  nlohmann::json ls = nlohmann::json::array();
  for (const auto& l : lanes) {
    ls.push_back({{"index", l.index},
                  {"width_m", l.width_m},
                  {"centre_d_m", l.centre_d_m},
                  {"speed_limit_mps", l.speed_limit_mps}});
  }
  j["lanes"] = ls;
  return j.dump(1) + "\n";
}

RoadGeometry RoadGeometry::from_json(const std::string& text, const std::string& source) {
  namespace jr = json_read;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source + ": not a valid road.json (" + std::string(e.what()) + ")");
  }
  constexpr double kMaxCoordinate_m = 1e7;  // SUMO networks are local frames of at most a few hundred km
  RoadGeometry road;
  const nlohmann::json& line = jr::array(j, "reference_line", source);
  std::vector<Point2> pts;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const std::string what = "reference_line[" + std::to_string(i) + "]";
    if (!line[i].is_array() || line[i].size() != 2) {
      throw InputError(source + ": " + what + ": expected an [x, y] pair, found " + jr::shown(line[i]));
    }
    Point2 p{jr::number_value(line[i][0], what + "[0]", source), jr::number_value(line[i][1], what + "[1]", source)};
    if (std::abs(p.x_m) > kMaxCoordinate_m || std::abs(p.y_m) > kMaxCoordinate_m) {
      throw InputError(source + ": " + what + ": coordinates must lie in [-1e7, 1e7] m, found " + jr::shown(line[i]));
    }
    pts.push_back(p);
  }
  try {
    road.reference = ReferenceLine(pts);
  } catch (const InputError& e) {
    throw InputError(source + ": 'reference_line': " + e.what());
  }
  const nlohmann::json& lanes = jr::array(j, "lanes", source);
  if (lanes.empty()) {
    throw InputError(source + ": 'lanes' is empty");
  }
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    const std::string where = source + ": lanes[" + std::to_string(i) + "]";
    LaneInfo lane;
    lane.index = static_cast<int>(jr::integer(lanes[i], "index", where, static_cast<std::int64_t>(i),
                                              static_cast<std::int64_t>(i)));  // lanes listed in index order
    lane.width_m = jr::number(lanes[i], "width_m", where, 0.1, 100.0);
    lane.centre_d_m = jr::number(lanes[i], "centre_d_m", where, -kMaxCoordinate_m, kMaxCoordinate_m);
    lane.speed_limit_mps = jr::number(lanes[i], "speed_limit_mps", where, 0.0, 1000.0);
    road.lanes.push_back(lane);
  }
  return road;
}

}  // namespace iaplan
