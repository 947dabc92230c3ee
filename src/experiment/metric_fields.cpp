#include "iaplan/experiment/metric_fields.hpp"

#include <cmath>
#include <limits>

namespace iaplan::experiment {
namespace {

using M = sim::EpisodeMetrics;
using Kind = MetricField::Kind;

// A field of EpisodeMetrics as a table row: bool fields are rates, int fields counts, double fields quantities.
#define IAPLAN_RATE(field)                                                                                          \
  MetricField {                                                                                                     \
#field, Kind::kRate, [](const M& m) { return m.field ? 1.0 : 0.0; }, [](M & m, double v) { m.field = v > 0.5; } \
  }
#define IAPLAN_COUNT(field)                                                                                           \
  MetricField {                                                                                                       \
#field, Kind::kCount,                                                                                             \
        [](const M&                                                                                                   \
               m) { return static_cast<double>(m.field); },                                                           \
                                                         [](M & m,                                                    \
                                                            double v) { m.field = static_cast<int>(std::lround(v)); } \
  }
#define IAPLAN_QUANTITY(field)                                                                        \
  MetricField {                                                                                       \
#field, Kind::kQuantity, [](const M& m) { return m.field; }, [](M & m, double v) { m.field = v; } \
  }

// A field that summary.md lists per event rather than averaging.
MetricField detail(MetricField f) {
  f.in_summary = false;
  return f;
}

}  // namespace

const std::vector<MetricField>& metric_fields() {
  static const std::vector<MetricField> fields = {
      IAPLAN_RATE(crash),
      IAPLAN_RATE(collision),
      IAPLAN_RATE(at_fault_collision),
      IAPLAN_RATE(road_departure),
      IAPLAN_RATE(safety_violation),
      IAPLAN_QUANTITY(min_distance_m),
      IAPLAN_QUANTITY(min_ttc_s),
      IAPLAN_QUANTITY(min_road_edge_margin_m),
      IAPLAN_QUANTITY(max_abs_beta_rad),
      IAPLAN_QUANTITY(max_abs_yaw_rate_radps),
      IAPLAN_QUANTITY(comfort_heading_rate_sq),
      IAPLAN_QUANTITY(max_abs_lat_accel_mps2),
      IAPLAN_QUANTITY(max_abs_lat_jerk_mps3),
      IAPLAN_QUANTITY(rms_tracking_error_m),
      IAPLAN_RATE(lane_change_completed),
      IAPLAN_QUANTITY(lane_change_time_s),
      IAPLAN_QUANTITY(lane_change_distance_m),
      IAPLAN_RATE(merge_success),
      IAPLAN_RATE(frozen),
      IAPLAN_COUNT(aborted_manoeuvres),
      IAPLAN_QUANTITY(max_imposed_decel_mps2),
      IAPLAN_RATE(imposed_hard_braking),
      IAPLAN_QUANTITY(mean_speed_mps),
      IAPLAN_COUNT(mpc_fallbacks),
      IAPLAN_COUNT(mpc_unchecked_constraints),
      IAPLAN_COUNT(mpc_iterations),
      IAPLAN_COUNT(planner_fallbacks),
      IAPLAN_COUNT(prediction_fallbacks),
      IAPLAN_COUNT(hdvs_beyond_perception),
      detail(IAPLAN_QUANTITY(road_departure_time_s)),
      detail(IAPLAN_QUANTITY(road_departure_x_m)),
      detail(IAPLAN_QUANTITY(road_departure_y_m)),
      detail(IAPLAN_QUANTITY(road_departure_d_m)),
  };
  return fields;
}

#undef IAPLAN_RATE
#undef IAPLAN_COUNT
#undef IAPLAN_QUANTITY

nlohmann::json metrics_json(const sim::EpisodeMetrics& m) {
  nlohmann::json j = nlohmann::json::object();
  for (const MetricField& f : metric_fields()) {
    const double v = f.get(m);
    switch (f.kind) {
      case Kind::kRate:
        j[f.name] = v > 0.5;
        break;
      case Kind::kCount:
        j[f.name] = static_cast<int>(std::lround(v));
        break;
      case Kind::kQuantity:
        j[f.name] = std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
        break;
    }
  }
  return j;
}

sim::EpisodeMetrics metrics_from_json(const nlohmann::json& j) {
  sim::EpisodeMetrics m;
  for (const MetricField& f : metric_fields()) {
    const bool present = j.contains(f.name);
    const nlohmann::json& v = present ? j.at(f.name) : nlohmann::json();
    switch (f.kind) {
      case Kind::kRate:
        if (v.is_boolean()) f.set(m, v.get<bool>() ? 1.0 : 0.0);
        break;
      case Kind::kCount:
        if (v.is_number()) f.set(m, v.get<double>());
        break;
      case Kind::kQuantity:
        f.set(m, v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN());
        break;
    }
  }
  if (!j.contains("crash")) {  // manifests written before the crash rate
    m.crash = m.collision || m.road_departure;
  }
  if (!j.contains("imposed_hard_braking")) {  // manifests written before the rate
    m.imposed_hard_braking = m.max_imposed_decel_mps2 >= sim::kHardBraking_mps2;
  }
  if (!j.contains("min_road_edge_margin_m")) {
    m.min_road_edge_margin_m = std::numeric_limits<double>::quiet_NaN();
  }
  return m;
}

}  // namespace iaplan::experiment
