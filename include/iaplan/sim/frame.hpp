#pragma once
// The one place where SUMO's conventions meet ours (DESIGN.md §3). SUMO reports a vehicle's front-bumper
// centre and a navigational angle (degrees, clockwise from north) and uses -2^30 for "invalid"; we use the
// vehicle centre, heading in radians counter-clockwise from +x, and std::optional for "no value".
// Pure functions: no SUMO headers, tested by round trips.

#include <optional>

namespace iaplan::sim {

/// SUMO's invalid-value sentinel (libsumo::INVALID_DOUBLE_VALUE).
inline constexpr double kSumoInvalid = -1073741824.0;

/// A vehicle pose in our world frame: centre of the bounding box [m], heading [rad, CCW from +x].
struct PoseWorld {
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;
};

/// A vehicle pose as SUMO reports or accepts it: front-bumper centre [m], angle [deg, CW from north].
struct PoseSumo {
  double front_x_m = 0.0;
  double front_y_m = 0.0;
  double angle_deg = 0.0;
};

/// Navigational degrees (CW from north) to heading [rad, CCW from +x], wrapped to (-pi, pi].
double heading_from_sumo_angle(double angle_deg);
/// Heading [rad, CCW from +x] to navigational degrees in [0, 360).
double sumo_angle_from_heading(double heading_rad);

/// Front bumper → centre, moving back by length/2 along the heading.
PoseWorld from_sumo(const PoseSumo& pose, double length_m);
/// Centre → front bumper.
PoseSumo to_sumo(const PoseWorld& pose, double length_m);

/// Empty for SUMO's sentinel (or anything at or below it, or non-finite), the value otherwise.
std::optional<double> from_sumo_value(double value);

}  // namespace iaplan::sim
