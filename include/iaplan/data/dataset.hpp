#pragma once
// Sliding-window predictor datasets built from episode logs (format: docs/dataset_format.md).

#include <filesystem>
#include <string>

namespace iaplan::data {

struct DatasetOptions {
  double stride_s = 0.2;        ///< time between consecutive windows of one episode
  bool include_failed = false;  ///< also use episodes whose status is "failed"
};

struct DatasetStats {
  int episodes_used = 0;
  int episodes_skipped = 0;  ///< failed, or too short for one window
  long long samples = 0;
};

/// Reads every episode of the run directory `logs` (manifest.json, road.json, episodes/*.csv) and writes
/// `out/meta.json` and `out/samples.f32`. The ego is the vehicle with id "ego" (else the one AV-role
/// vehicle), the target the vehicle "target" (else the one HDV-role vehicle). Throws InputError naming the
/// file on unusable input.
DatasetStats build_dataset(const std::filesystem::path& logs, const std::filesystem::path& out,
                           const DatasetOptions& options);

/// Floats per sample record.
int dataset_record_floats();

}  // namespace iaplan::data
