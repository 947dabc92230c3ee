#include "iaplan/sim/frame.hpp"

#include <cmath>

namespace iaplan::sim {

double heading_from_sumo_angle(double angle_deg) {
  const double heading = (90.0 - angle_deg) * M_PI / 180.0;
  double wrapped = std::remainder(heading, 2.0 * M_PI);
  if (wrapped <= -M_PI) {
    wrapped += 2.0 * M_PI;
  }
  return wrapped;
}

double sumo_angle_from_heading(double heading_rad) {
  double deg = 90.0 - heading_rad * 180.0 / M_PI;
  deg = std::fmod(deg, 360.0);
  if (deg < 0.0) {
    deg += 360.0;
  }
  return deg;
}

PoseWorld from_sumo(const PoseSumo& pose, double length_m) {
  const double heading = heading_from_sumo_angle(pose.angle_deg);
  return {pose.front_x_m - 0.5 * length_m * std::cos(heading), pose.front_y_m - 0.5 * length_m * std::sin(heading),
          heading};
}

PoseSumo to_sumo(const PoseWorld& pose, double length_m) {
  return {pose.x_m + 0.5 * length_m * std::cos(pose.heading_rad),
          pose.y_m + 0.5 * length_m * std::sin(pose.heading_rad), sumo_angle_from_heading(pose.heading_rad)};
}

std::optional<double> from_sumo_value(double value) {
  if (!std::isfinite(value) || value <= kSumoInvalid * 0.999) {
    return std::nullopt;
  }
  return value;
}

}  // namespace iaplan::sim
