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

}  // namespace iaplan
