#pragma once
// The experiment's per-episode metrics as one table (docs/experiments.md defines each): the manifest's JSON
// writer and reader, metrics.csv and summary.md all iterate over it, so a metric is added in one place.

#include "iaplan/sim/episode.hpp"

#include <nlohmann/json.hpp>

#include <vector>

namespace iaplan::experiment {

struct MetricField {
  enum class Kind {
    kRate,      ///< a 0/1 outcome: JSON bool, CSV 0/1, Wilson interval
    kCount,     ///< an integer count: JSON integer, bootstrap mean
    kQuantity,  ///< a number (NaN: not applicable, JSON null, empty CSV cell), bootstrap mean
  };
  const char* name;
  Kind kind;
  double (*get)(const sim::EpisodeMetrics&);
  void (*set)(sim::EpisodeMetrics&, double);
  bool in_summary = true;  ///< a row of summary.md's tables (false: per-event details, listed apart)
  bool rate() const { return kind == Kind::kRate; }
};

/// Every metric, in the column order of metrics.csv and the row order of summary.md.
const std::vector<MetricField>& metric_fields();

/// The metrics as the manifest stores them, and back (missing or null entries stay at their defaults,
/// quantities at NaN).
nlohmann::json metrics_json(const sim::EpisodeMetrics& metrics);
sim::EpisodeMetrics metrics_from_json(const nlohmann::json& j);

}  // namespace iaplan::experiment
