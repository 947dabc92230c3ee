#include "iaplan/data/record.hpp"

#include <cstddef>

namespace iaplan::data {

const std::vector<layout::Field>& layout::fields() {
  static const std::vector<Field> table = {
      {"ego_history", {kHistoryPoints, 4}, kEgoHistory},
      {"target_history", {kHistoryPoints, 4}, kTargetHistory},
      {"ego_history_valid", {kHistoryPoints}, kEgoHistoryValid},
      {"target_history_valid", {kHistoryPoints}, kTargetHistoryValid},
      {"ego_future", {kHorizonPoints, 2}, kEgoFuture},
      {"target_future", {kHorizonPoints, 2}, kTargetFuture},
      {"road", {kRoadPoints, kRoadFloats}, kRoad},
      {"road_valid", {kRoadPoints}, kRoadValid},
      {"meta", {4}, kMeta},
      {"neighbour_history", {kMaxNeighbours, kHistoryPoints, 4}, kNeighbourHistory},
      {"neighbour_valid", {kMaxNeighbours, kHistoryPoints}, kNeighbourValid},
  };
  return table;
}

const std::vector<layout::Field>& layout::fields_v1() {
  static const std::vector<Field> table(fields().begin(), fields().begin() + 9);
  return table;
}

void write_record(const PredictionScene& scene, const PlanPath& plan, const PredictedPath& target,
                  const std::array<float, 4>& meta, float* r) {
  for (std::ptrdiff_t k = 0; k < kHistoryPoints; ++k) {
    const auto& e = scene.av_history[k];
    const auto& t = scene.hdv_history[k];
    float* pe = r + layout::kEgoHistory + 4 * k;
    float* pt = r + layout::kTargetHistory + 4 * k;
    pe[0] = static_cast<float>(e.s_m);
    pe[1] = static_cast<float>(e.d_m);
    pe[2] = static_cast<float>(e.vs_mps);
    pe[3] = static_cast<float>(e.vd_mps);
    pt[0] = static_cast<float>(t.s_m);
    pt[1] = static_cast<float>(t.d_m);
    pt[2] = static_cast<float>(t.vs_mps);
    pt[3] = static_cast<float>(t.vd_mps);
    r[layout::kEgoHistoryValid + k] = scene.av_history_valid[k] ? 1.0f : 0.0f;
    r[layout::kTargetHistoryValid + k] = scene.hdv_history_valid[k] ? 1.0f : 0.0f;
  }
  for (std::ptrdiff_t k = 0; k < kHorizonPoints; ++k) {
    r[layout::kEgoFuture + 2 * k] = static_cast<float>(plan[k].s_m);
    r[layout::kEgoFuture + 2 * k + 1] = static_cast<float>(plan[k].d_m);
    r[layout::kTargetFuture + 2 * k] = static_cast<float>(target[k].s_m);
    r[layout::kTargetFuture + 2 * k + 1] = static_cast<float>(target[k].d_m);
  }
  for (std::ptrdiff_t k = 0; k < kRoadPoints; ++k) {
    const auto& p = scene.road[k];
    float* q = r + layout::kRoad + layout::kRoadFloats * k;
    q[0] = static_cast<float>(p.s_m);
    q[1] = static_cast<float>(p.centre_d_m);
    q[2] = static_cast<float>(p.left_d_m);
    q[3] = static_cast<float>(p.right_d_m);
    q[4] = static_cast<float>(p.speed_limit_mps);
    q[5] = static_cast<float>(p.curvature_1pm);
    r[layout::kRoadValid + k] = p.valid ? 1.0f : 0.0f;
  }
  for (int k = 0; k < 4; ++k) r[layout::kMeta + k] = meta[k];
  for (std::ptrdiff_t n = 0; n < kMaxNeighbours; ++n) {
    const NeighbourHistory& nb = scene.neighbours[n];
    for (std::ptrdiff_t k = 0; k < kHistoryPoints; ++k) {
      float* q = r + layout::kNeighbourHistory + (n * kHistoryPoints + k) * 4;
      const bool valid = nb.valid[k];
      const RoadState& st = nb.history[k];
      q[0] = valid ? static_cast<float>(st.s_m) : 0.0f;
      q[1] = valid ? static_cast<float>(st.d_m) : 0.0f;
      q[2] = valid ? static_cast<float>(st.vs_mps) : 0.0f;
      q[3] = valid ? static_cast<float>(st.vd_mps) : 0.0f;
      r[layout::kNeighbourValid + n * kHistoryPoints + k] = valid ? 1.0f : 0.0f;
    }
  }
}

}  // namespace iaplan::data
