#pragma once
// Oriented vehicle boxes: overlap (collision) and separation distance, used every logged step.

namespace iaplan {

/// A vehicle footprint: centre [m], heading [rad, CCW from +x], length and width [m].
struct OrientedBox {
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;
  double length_m = 4.5;
  double width_m = 1.8;
};

/// True if the two boxes overlap (separating-axis test; touching counts as overlap).
bool boxes_overlap(const OrientedBox& a, const OrientedBox& b);

/// Euclidean distance between the two footprints [m]; 0 when they overlap.
double box_distance_m(const OrientedBox& a, const OrientedBox& b);

}  // namespace iaplan
