#pragma once
// One sample record of the predictor dataset (docs/dataset_format.md "Record fields"): the float offsets of
// its fields and the writer from the planner-facing types. Shared by the dataset builder (data/) and the
// predictor's reader and synthetic generator (predict/).

#include "iaplan/common/prediction.hpp"

#include <array>
#include <vector>

namespace iaplan::data {

/// Float offsets of the record fields (docs/dataset_format.md "Record fields").
namespace layout {
inline constexpr int kEgoHistory = 0;                                          // 16×4 s, d, vs, vd
inline constexpr int kTargetHistory = kEgoHistory + kHistoryPoints * 4;        // 16×4
inline constexpr int kEgoHistoryValid = kTargetHistory + kHistoryPoints * 4;   // 16
inline constexpr int kTargetHistoryValid = kEgoHistoryValid + kHistoryPoints;  // 16
inline constexpr int kEgoFuture = kTargetHistoryValid + kHistoryPoints;        // 25×2 s, d
inline constexpr int kTargetFuture = kEgoFuture + kHorizonPoints * 2;          // 25×2
inline constexpr int kRoad = kTargetFuture + kHorizonPoints * 2;               // 24×6
inline constexpr int kRoadFloats = 6;
inline constexpr int kRoadValid = kRoad + kRoadPoints * kRoadFloats;  // 24
inline constexpr int kMeta = kRoadValid + kRoadPoints;                // 4
inline constexpr int kRecordFloatsV1 = kMeta + 4;                     // 432: format version 1 ends here
inline constexpr int kNeighbourHistory = kRecordFloatsV1;             // 8×16×4
inline constexpr int kNeighbourValid = kNeighbourHistory + kMaxNeighbours * kHistoryPoints * 4;  // 8×16
inline constexpr int kRecordFloats = kNeighbourValid + kMaxNeighbours * kHistoryPoints;          // 1072
/// The dataset format version this build writes (version 1: the first kRecordFloatsV1 floats, no neighbours).
inline constexpr int kFormatVersion = 2;

/// One named field of the record: its shape and float offset, as listed in meta.json's "fields".
struct Field {
  const char* name;
  std::vector<int> shape;
  int offset;
};

/// Every field of the record in order (the one table behind the writer, the reader and meta.json).
const std::vector<Field>& fields();
/// The fields of format version 1 (the same offsets; no neighbour fields).
const std::vector<Field>& fields_v1();
}  // namespace layout

/// Writes a scene, plan and target future into one record (inverse of predict::scene_of, ego_future_of and
/// target_future_of).
void write_record(const PredictionScene& scene, const PlanPath& plan, const PredictedPath& target,
                  const std::array<float, 4>& meta, float* record);

}  // namespace iaplan::data
