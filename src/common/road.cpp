#include "iaplan/common/road.hpp"

#include "iaplan/common/error.hpp"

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
  RoadGeometry road;
  try {
    const auto j = nlohmann::json::parse(text);
    std::vector<Point2> pts;
    for (const auto& p : j.at("reference_line")) {
      pts.push_back({p.at(0).get<double>(), p.at(1).get<double>()});
    }
    if (pts.size() < 2) {
      throw InputError(source + ": 'reference_line' needs at least two points");
    }
    road.reference = ReferenceLine(pts);
    for (const auto& l : j.at("lanes")) {
      road.lanes.push_back({l.at("index").get<int>(), l.at("width_m").get<double>(), l.at("centre_d_m").get<double>(),
                            l.at("speed_limit_mps").get<double>()});
    }
    if (road.lanes.empty()) {
      throw InputError(source + ": 'lanes' is empty");
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source + ": not a valid road.json (" + std::string(e.what()) + ")");
  }
  return road;
}

}  // namespace iaplan
