#pragma once
// A training recipe as phases (docs/predictor.md, "Transfer"): which loss each phase optimises, from which
// start weights, on which split, and the settings that enter a run's key. Internal to src/predict
// (training.cpp is the user).

#include "iaplan/predict/training.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace iaplan::predict::detail {

namespace fs = std::filesystem;

/// The loss one phase optimises.
enum class PhaseLoss { kTeacher, kHint, kDistill };

struct Phase {
  PhaseLoss loss = PhaseLoss::kTeacher;
  fs::path out;
  fs::path init;  ///< start weights (empty: fresh, seeded initialisation)
};

/// A recipe as a sequence of phases on one split.
struct RecipePlan {
  double validation_fraction = 0.2;
  bool frozen_teacher = false;  ///< the phases need the teacher's outputs (hint, distill)
  std::vector<Phase> phases;
};

const char* phase_name(PhaseLoss loss);

/// The request as trained: training.student_init is "random" where it does not apply.
TrainingRequest effective_request(const TrainingRequest& req);

/// The recipe's phases for output `out`; throws InputError for a teacher, --init or student_init the recipe
/// does not take (or lacks).
RecipePlan plan_recipe(const TrainingRequest& req, const fs::path& out);

/// The training settings that enter the run key (options off by default only when on).
nlohmann::json training_settings(const TrainingConfig& c);

}  // namespace iaplan::predict::detail
