#include "iaplan/common/prediction.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace iaplan {

const char* to_string(PredictionStatus status) {
  switch (status) {
    case PredictionStatus::kOk:
      return "ok";
    case PredictionStatus::kInvalidInput:
      return "invalid_input";
    case PredictionStatus::kNonFinite:
      return "non_finite";
    case PredictionStatus::kModelError:
      return "model_error";
  }
  return "unknown";
}

int ErrorRegions::speed_class(double speed_limit_mps) const {
  if (classes.empty() || !std::isfinite(speed_limit_mps)) {
    return 0;
  }
  return static_cast<int>(
      std::upper_bound(speed_limit_edges_mps.begin(), speed_limit_edges_mps.end(), speed_limit_mps) -
      speed_limit_edges_mps.begin());
}

const std::vector<StepUncertainty>& ErrorRegions::for_speed_limit(double speed_limit_mps) const {
  if (classes.empty() || !std::isfinite(speed_limit_mps)) {
    return pooled;
  }
  return classes[static_cast<std::size_t>(speed_class(speed_limit_mps))];
}

double hdv_speed_limit_mps(const PredictionScene& scene) {
  const double s = scene.hdv_history[kHistoryPoints - 1].s_m;
  double best = std::numeric_limits<double>::infinity();
  double limit = std::numeric_limits<double>::quiet_NaN();
  for (const RoadSample& r : scene.road) {
    if (r.valid && std::abs(r.s_m - s) < best) {
      best = std::abs(r.s_m - s);
      limit = r.speed_limit_mps;
    }
  }
  return limit;
}

std::vector<PredictionResult> HdvPredictor::predict_many(const std::vector<PredictionScene>& scenes,
                                                         const std::vector<PlanPath>& plans) const {
  std::vector<PredictionResult> results;
  results.reserve(scenes.size());
  for (const PredictionScene& scene : scenes) {
    results.push_back(predict(scene, plans));
  }
  return results;
}

std::vector<int> select_neighbours(const RoadState& target, int target_lane,
                                   const std::vector<NeighbourCandidate>& candidates, int k) {
  std::vector<int> chosen;
  if (k <= 0) return chosen;
  std::vector<bool> taken(candidates.size(), false);
  const auto in_range = [&](const NeighbourCandidate& c) {
    return std::isfinite(c.now.s_m) && std::isfinite(c.now.d_m) &&
           std::abs(c.now.s_m - target.s_m) <= kNeighbourRange_m;
  };
  // 1. Leader and follower in the own lane, then the left and the right lane.
  for (const int lane : {target_lane, target_lane + 1, target_lane - 1}) {
    if (target_lane < 0) break;
    for (const bool ahead : {true, false}) {
      int best = -1;
      double best_gap = 0.0;
      for (std::size_t i = 0; i < candidates.size(); ++i) {
        const NeighbourCandidate& c = candidates[i];
        if (taken[i] || c.lane != lane || !in_range(c)) continue;
        const double gap = ahead ? c.now.s_m - target.s_m : target.s_m - c.now.s_m;
        if (gap < 0.0 || (gap == 0.0 && !ahead)) continue;  // level with the target: counts as ahead
        if (best < 0 || gap < best_gap) {
          best = static_cast<int>(i);
          best_gap = gap;
        }
      }
      if (best >= 0 && static_cast<int>(chosen.size()) < k) {
        taken[static_cast<std::size_t>(best)] = true;
        chosen.push_back(best);
      }
    }
  }
  // 2. The rest by distance.
  std::vector<std::pair<double, int>> rest;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (taken[i] || !in_range(candidates[i])) continue;
    rest.emplace_back(std::hypot(candidates[i].now.s_m - target.s_m, candidates[i].now.d_m - target.d_m),
                      static_cast<int>(i));
  }
  std::sort(rest.begin(), rest.end());
  for (const auto& [distance, i] : rest) {
    if (static_cast<int>(chosen.size()) >= k) break;
    chosen.push_back(i);
  }
  return chosen;
}

}  // namespace iaplan

#include "iaplan/common/episode_log.hpp"

namespace iaplan {

const char* to_string(Role role) {
  switch (role) {
    case Role::kAv:
      return "AV";
    case Role::kHdv:
      return "HDV";
    case Role::kBackground:
      return "BG";
  }
  return "?";
}

bool role_from_string(const std::string& text, Role& role) {
  if (text == "AV") {
    role = Role::kAv;
  } else if (text == "HDV") {
    role = Role::kHdv;
  } else if (text == "BG") {
    role = Role::kBackground;
  } else {
    return false;
  }
  return true;
}

}  // namespace iaplan
