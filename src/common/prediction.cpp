#include "iaplan/common/prediction.hpp"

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

std::vector<PredictionResult> HdvPredictor::predict_many(const std::vector<PredictionScene>& scenes,
                                                         const std::vector<PlanPath>& plans) const {
  std::vector<PredictionResult> results;
  results.reserve(scenes.size());
  for (const PredictionScene& scene : scenes) {
    results.push_back(predict(scene, plans));
  }
  return results;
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
