#include "recipe.hpp"

#include "iaplan/common/error.hpp"

namespace iaplan::predict::detail {

using nlohmann::json;

const char* phase_name(PhaseLoss loss) {
  switch (loss) {
    case PhaseLoss::kTeacher:
      return "teacher";
    case PhaseLoss::kHint:
      return "hint";
    case PhaseLoss::kDistill:
      return "distill";
  }
  return "unknown";
}

namespace {

/// Whether training.student_init applies: the student recipe and its stages (hint, distill, student). The
/// baselines start as the paper defines them (teacher, HAI: random; CTF: random; finetune: the teacher), so one
/// training config serves every stage of a comparison.
bool takes_student_init(TrainingRecipe recipe) {
  return recipe == TrainingRecipe::kHint || recipe == TrainingRecipe::kDistill || recipe == TrainingRecipe::kStudent;
}

/// A student_init other than "random" and --init both set the start weights. Throws InputError naming the
/// key, its value and the stage.
void check_student_init(const TrainingRequest& req, const std::string& name) {
  const std::string& init = req.training.student_init;
  if (init == "random") return;
  const std::string what = "training.student_init '" + init + "'";
  if (!req.init_model.empty()) {
    throw InputError(what + " and --init both set the start weights of training stage '" + name + "'");
  }
}

}  // namespace

/// The request as trained: training.student_init is "random" where it does not apply (so the baselines' run
/// keys do not depend on it).
TrainingRequest effective_request(const TrainingRequest& req) {
  TrainingRequest out = req;
  if (!takes_student_init(req.recipe)) out.training.student_init = "random";
  return out;
}

RecipePlan plan_recipe(const TrainingRequest& req, const fs::path& out) {
  const std::string name = to_string(req.recipe);
  const bool has_teacher = !req.teacher_model.empty();
  const auto no_init = [&] {
    if (!req.init_model.empty()) {
      throw InputError("training stage '" + name + "' does not take --init (its initialisation is part of the recipe)");
    }
  };
  const auto need_teacher = [&] {
    if (!has_teacher) throw InputError("training stage '" + name + "' needs a teacher model (--teacher)");
  };
  const auto no_teacher = [&] {
    if (has_teacher) {
      throw InputError("training stage '" + name + "' trains on the data alone; --teacher is not used by it");
    }
  };
  check_student_init(req, name);
  const double student_fraction = req.training.student_validation_fraction;
  RecipePlan plan;
  plan.validation_fraction = student_fraction;
  switch (req.recipe) {
    case TrainingRecipe::kTeacher:
      no_teacher();
      plan.validation_fraction = req.training.validation_fraction;
      plan.phases = {{PhaseLoss::kTeacher, out, req.init_model}};
      break;
    case TrainingRecipe::kHint:
      need_teacher();
      plan.frozen_teacher = true;
      plan.phases = {{PhaseLoss::kHint, out, req.init_model}};
      break;
    case TrainingRecipe::kDistill:
      need_teacher();
      plan.frozen_teacher = true;
      plan.phases = {{PhaseLoss::kDistill, out, req.init_model}};
      break;
    case TrainingRecipe::kStudent:
      no_init();
      need_teacher();
      plan.frozen_teacher = true;
      plan.phases = {{PhaseLoss::kHint, hint_model_path(out), {}}, {PhaseLoss::kDistill, out, hint_model_path(out)}};
      break;
    case TrainingRecipe::kHai:
      no_init();
      no_teacher();
      plan.phases = {{PhaseLoss::kTeacher, out, {}}};
      break;
    case TrainingRecipe::kCtf:
      no_init();
      need_teacher();
      plan.frozen_teacher = true;
      plan.phases = {{PhaseLoss::kDistill, out, {}}};
      break;
    case TrainingRecipe::kFinetune:
      no_init();
      need_teacher();
      plan.phases = {{PhaseLoss::kTeacher, out, req.teacher_model}};
      break;
  }
  return plan;
}

json training_settings(const TrainingConfig& c) {
  json j{{"epochs", c.epochs},
         {"batch_size", c.batch_size},
         {"learning_rate", c.learning_rate},
         {"lr_decay_per_epoch", c.lr_decay_per_epoch},
         {"weight_decay", c.weight_decay},
         {"grad_clip_norm", c.grad_clip_norm},
         {"early_stopping_patience", c.early_stopping_patience},
         {"validation_fraction", c.validation_fraction},
         {"student_validation_fraction", c.student_validation_fraction},
         {"distill_weight", c.distill_weight},
         {"distill_margin_m2", c.distill_margin_m2}};
  if (c.whatif_weight > 0.0) {  // only when on: the run keys of models trained before the option stay valid
    j["whatif_weight"] = c.whatif_weight;
    j["whatif_accel_mps2"] = c.whatif_accel_mps2;
    j["whatif_lateral_m"] = c.whatif_lateral_m;
  }
  if (c.student_init != "random") j["student_init"] = c.student_init;  // likewise for the options below
  if (c.gate_weight > 0.0) j["gate_weight"] = c.gate_weight;
  if (c.branch_difference_weight > 0.0) {
    j["branch_difference_weight"] = c.branch_difference_weight;
    j["branch_difference_scenes"] = c.branch_difference_scenes;
  }
  return j;
}

}  // namespace iaplan::predict::detail
