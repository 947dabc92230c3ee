#include "iaplan/common/road.hpp"

#include "iaplan/common/error.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace iaplan {

const std::vector<LaneInfo>& RoadGeometry::lanes_at(double s_m) const {
  const std::vector<LaneInfo>* current = &lanes;
  for (const RoadSection& section : sections) {
    if (s_m < section.s_begin_m) {
      break;
    }
    current = &section.lanes;
  }
  return *current;
}

double RoadGeometry::left_edge_d_m(double s_m) const {
  const auto& here = lanes_at(s_m);
  return here.empty() ? 0.0 : here.back().centre_d_m + 0.5 * here.back().width_m;
}

double RoadGeometry::right_edge_d_m(double s_m) const {
  const auto& here = lanes_at(s_m);
  return here.empty() ? 0.0 : here.front().centre_d_m - 0.5 * here.front().width_m;
}

int RoadGeometry::lane_at(double s_m, double d_m) const {
  for (const auto& lane : lanes_at(s_m)) {
    if (d_m >= lane.centre_d_m - 0.5 * lane.width_m && d_m < lane.centre_d_m + 0.5 * lane.width_m) {
      return lane.index;
    }
  }
  return -1;
}

const LaneInfo& RoadGeometry::lane(double s_m, int index) const {
  const auto& here = lanes_at(s_m);
  assert(!here.empty());
  return here[static_cast<std::size_t>(std::clamp(index, 0, static_cast<int>(here.size()) - 1))];
}

RoadSample RoadGeometry::sample(double s_m, int lane) const {
  RoadSample out;
  out.s_m = s_m;
  if (lanes_at(s_m).empty()) {
    return out;
  }
  const LaneInfo& info = this->lane(s_m, lane);
  out.centre_d_m = info.centre_d_m;
  out.left_d_m = left_edge_d_m(s_m);
  out.right_d_m = right_edge_d_m(s_m);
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
  auto lanes_json = [](const std::vector<LaneInfo>& lanes_here) {
    nlohmann::json ls = nlohmann::json::array();
    for (const auto& l : lanes_here) {
      ls.push_back({{"index", l.index},
                    {"width_m", l.width_m},
                    {"centre_d_m", l.centre_d_m},
                    {"speed_limit_mps", l.speed_limit_mps}});
    }
    return ls;
  };
  j["lanes"] = lanes_json(lanes);
  if (!sections.empty()) {
    nlohmann::json ss = nlohmann::json::array();
    for (const auto& s : sections) {
      ss.push_back({{"s_begin_m", s.s_begin_m}, {"lanes", lanes_json(s.lanes)}});
    }
    j["sections"] = ss;
  }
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
    auto read_lanes = [&](const nlohmann::json& list, const std::string& key) {
      std::vector<LaneInfo> out;
      for (const auto& l : list) {
        out.push_back({l.at("index").get<int>(), l.at("width_m").get<double>(), l.at("centre_d_m").get<double>(),
                       l.at("speed_limit_mps").get<double>()});
      }
      if (out.empty()) {
        throw InputError(source + ": '" + key + "' is empty");
      }
      return out;
    };
    road.lanes = read_lanes(j.at("lanes"), "lanes");
    if (j.contains("sections")) {
      double previous = 0.0;
      for (const auto& s : j.at("sections")) {
        RoadSection section;
        section.s_begin_m = s.at("s_begin_m").get<double>();
        if (!(section.s_begin_m > previous)) {
          throw InputError(source + ": 'sections' must start at increasing s_begin_m > 0");
        }
        previous = section.s_begin_m;
        section.lanes = read_lanes(s.at("lanes"), "sections[].lanes");
        road.sections.push_back(std::move(section));
      }
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source + ": not a valid road.json (" + std::string(e.what()) + ")");
  }
  return road;
}

}  // namespace iaplan
