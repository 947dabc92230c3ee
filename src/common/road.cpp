#include "iaplan/common/road.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/json_read.hpp"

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

namespace {

double left_of(const std::vector<LaneInfo>& lanes) {
  return lanes.empty() ? 0.0 : lanes.back().centre_d_m + 0.5 * lanes.back().width_m;
}

double right_of(const std::vector<LaneInfo>& lanes) {
  return lanes.empty() ? 0.0 : lanes.front().centre_d_m - 0.5 * lanes.front().width_m;
}

// The drivable edge at s: the lanes' edge there, or along a taper the linear blend from the previous layout's
// edge to the next section's.
template <typename Edge>
double drivable_edge(const RoadGeometry& road, double s_m, Edge edge) {
  const std::vector<LaneInfo>* previous = &road.lanes;
  for (const RoadSection& section : road.sections) {
    if (s_m < section.s_begin_m) {
      const double taper_begin_m = section.s_begin_m - section.taper_m;
      if (section.taper_m > 0.0 && s_m >= taper_begin_m) {
        const double f = (s_m - taper_begin_m) / section.taper_m;
        return (1.0 - f) * edge(*previous) + f * edge(section.lanes);
      }
      break;
    }
    previous = &section.lanes;
  }
  return edge(*previous);
}

}  // namespace

double RoadGeometry::left_edge_d_m(double s_m) const { return left_of(lanes_at(s_m)); }

double RoadGeometry::right_edge_d_m(double s_m) const { return right_of(lanes_at(s_m)); }

double RoadGeometry::drivable_left_edge_d_m(double s_m) const { return drivable_edge(*this, s_m, left_of); }

double RoadGeometry::drivable_right_edge_d_m(double s_m) const { return drivable_edge(*this, s_m, right_of); }

bool RoadGeometry::on_road(double s_m, double d_m) const {
  return lane_at(s_m, d_m) >= 0 && d_m >= drivable_right_edge_d_m(s_m) && d_m < drivable_left_edge_d_m(s_m);
}

int RoadGeometry::lane_at(double s_m, double d_m) const {
  for (const auto& lane : lanes_at(s_m)) {
    if (d_m >= lane.centre_d_m - 0.5 * lane.width_m && d_m < lane.centre_d_m + 0.5 * lane.width_m) {
      return lane.index;
    }
  }
  return -1;
}

int RoadGeometry::nearest_lane(double s_m, double d_m) const {
  int best = -1;
  double nearest = std::numeric_limits<double>::infinity();
  for (const auto& lane : lanes_at(s_m)) {
    if (std::abs(d_m - lane.centre_d_m) < nearest) {
      nearest = std::abs(d_m - lane.centre_d_m);
      best = lane.index;
    }
  }
  return best;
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
      nlohmann::json section = {{"s_begin_m", s.s_begin_m}, {"lanes", lanes_json(s.lanes)}};
      if (s.taper_m > 0.0) {
        section["taper_m"] = s.taper_m;
      }
      ss.push_back(section);
    }
    j["sections"] = ss;
  }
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
  auto read_lanes = [&](const nlohmann::json& list, const std::string& key) {
    if (list.empty()) {
      throw InputError(source + ": '" + key + "' is empty");
    }
    std::vector<LaneInfo> out;
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string where = source + ": " + key + "[" + std::to_string(i) + "]";
      LaneInfo lane;
      lane.index = static_cast<int>(jr::integer(list[i], "index", where, static_cast<std::int64_t>(i),
                                                static_cast<std::int64_t>(i)));  // lanes listed in index order
      lane.width_m = jr::number(list[i], "width_m", where, 0.1, 100.0);
      lane.centre_d_m = jr::number(list[i], "centre_d_m", where, -kMaxCoordinate_m, kMaxCoordinate_m);
      lane.speed_limit_mps = jr::number(list[i], "speed_limit_mps", where, 0.0, 1000.0);
      out.push_back(lane);
    }
    return out;
  };
  road.lanes = read_lanes(jr::array(j, "lanes", source), "lanes");
  if (j.contains("sections")) {
    const nlohmann::json& sections = jr::array(j, "sections", source);
    double previous_m = 0.0;
    for (std::size_t i = 0; i < sections.size(); ++i) {
      const std::string key = "sections[" + std::to_string(i) + "]";
      if (!sections[i].is_object()) {
        throw InputError(source + ": " + key + ": expected an object, found " + jr::shown(sections[i]));
      }
      RoadSection section;
      section.s_begin_m = jr::number(sections[i], "s_begin_m", source + ": " + key, 0.0, kMaxCoordinate_m);
      if (!(section.s_begin_m > previous_m)) {
        throw InputError(source + ": " + key + ".s_begin_m: expected sections at increasing arc lengths > 0, found " +
                         jr::shown(sections[i]["s_begin_m"]));
      }
      if (sections[i].contains("taper_m")) {  // optional: files written before tapers have none
        section.taper_m = jr::number(sections[i], "taper_m", source + ": " + key, 0.0, section.s_begin_m - previous_m);
      }
      previous_m = section.s_begin_m;
      section.lanes = read_lanes(jr::array(sections[i], "lanes", source + ": " + key), key + ".lanes");
      road.sections.push_back(std::move(section));
    }
  }
  return road;
}

}  // namespace iaplan
