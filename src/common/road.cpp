#include "iaplan/common/road.hpp"

#include "iaplan/common/error.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace iaplan {

ReferenceLine::ReferenceLine(std::vector<Point2> points) : points_(std::move(points)) {
  assert(points_.size() >= 2);
  cumulative_s_.reserve(points_.size());
  cumulative_s_.push_back(0.0);
  for (std::size_t i = 1; i < points_.size(); ++i) {
    const double dx = points_[i].x_m - points_[i - 1].x_m;
    const double dy = points_[i].y_m - points_[i - 1].y_m;
    cumulative_s_.push_back(cumulative_s_.back() + std::hypot(dx, dy));
  }
}

std::size_t ReferenceLine::segment_at(double s_m) const {
  const auto it = std::upper_bound(cumulative_s_.begin(), cumulative_s_.end(), s_m);
  std::size_t i = static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - cumulative_s_.begin(), 1)) - 1;
  return std::min(i, points_.size() - 2);
}

Frenet ReferenceLine::to_frenet(const Point2& p) const {
  double best_dist2 = std::numeric_limits<double>::infinity();
  Frenet best;
  const std::size_t n = points_.size() - 1;
  for (std::size_t i = 0; i < n; ++i) {
    const Point2& a = points_[i];
    const Point2& b = points_[i + 1];
    const double ux = b.x_m - a.x_m;
    const double uy = b.y_m - a.y_m;
    const double len = cumulative_s_[i + 1] - cumulative_s_[i];
    double t = ((p.x_m - a.x_m) * ux + (p.y_m - a.y_m) * uy) / (len * len);
    // Extend the first and last segments beyond the ends of the line.
    const double lo = (i == 0) ? -std::numeric_limits<double>::infinity() : 0.0;
    const double hi = (i == n - 1) ? std::numeric_limits<double>::infinity() : 1.0;
    t = std::clamp(t, lo, hi);
    const double cx = a.x_m + t * ux;
    const double cy = a.y_m + t * uy;
    const double dist2 = (p.x_m - cx) * (p.x_m - cx) + (p.y_m - cy) * (p.y_m - cy);
    if (dist2 < best_dist2) {
      best_dist2 = dist2;
      const double cross = ux * (p.y_m - a.y_m) - uy * (p.x_m - a.x_m);
      best.s_m = cumulative_s_[i] + t * len;
      best.d_m = (cross >= 0.0 ? 1.0 : -1.0) * std::sqrt(dist2);
    }
  }
  return best;
}

Point2 ReferenceLine::to_world(const Frenet& f) const {
  const std::size_t i = segment_at(f.s_m);
  const Point2& a = points_[i];
  const Point2& b = points_[i + 1];
  const double len = cumulative_s_[i + 1] - cumulative_s_[i];
  const double ux = (b.x_m - a.x_m) / len;
  const double uy = (b.y_m - a.y_m) / len;
  const double t = f.s_m - cumulative_s_[i];
  return {a.x_m + t * ux - f.d_m * uy, a.y_m + t * uy + f.d_m * ux};
}

double ReferenceLine::heading_rad(double s_m) const {
  const std::size_t i = segment_at(s_m);
  return std::atan2(points_[i + 1].y_m - points_[i].y_m, points_[i + 1].x_m - points_[i].x_m);
}

double ReferenceLine::curvature_1pm(double s_m) const {
  // Heading interpolated between segment midpoints (a polyline's own heading is piecewise constant), then
  // differentiated over ±5 m.
  auto smooth_heading = [this](double s) {
    const std::size_t i = segment_at(s);
    const double mid_i = 0.5 * (cumulative_s_[i] + cumulative_s_[i + 1]);
    std::size_t j = i;
    if (s < mid_i && i > 0) {
      j = i - 1;
    } else if (s >= mid_i && i + 2 < points_.size()) {
      j = i + 1;
    }
    if (j == i) {
      return heading_rad(s);
    }
    const std::size_t a = std::min(i, j);
    const std::size_t b = std::max(i, j);
    const double mid_a = 0.5 * (cumulative_s_[a] + cumulative_s_[a + 1]);
    const double mid_b = 0.5 * (cumulative_s_[b] + cumulative_s_[b + 1]);
    const double ha = heading_rad(mid_a);
    const double hb = ha + std::remainder(heading_rad(mid_b) - ha, 2.0 * M_PI);
    const double w = std::clamp((s - mid_a) / (mid_b - mid_a), 0.0, 1.0);
    return ha + w * (hb - ha);
  };
  constexpr double kHalfWindow_m = 5.0;
  const double s0 = std::max(0.0, s_m - kHalfWindow_m);
  const double s1 = std::min(length_m(), s_m + kHalfWindow_m);
  if (s1 - s0 < 1e-6) {
    return 0.0;
  }
  return std::remainder(smooth_heading(s1) - smooth_heading(s0), 2.0 * M_PI) / (s1 - s0);
}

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
    road.reference = ReferenceLine(std::move(pts));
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
