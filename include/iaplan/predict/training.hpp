#pragma once
// `iaplan train`: the stages of the paper's transfer-learning scheme (Section III-B, Fig. 5, Algorithm 1):
// (a) teacher, (b) hint (student encoder guided by the frozen teacher's h0), (c) bounded distillation; the
// named recipes that compose them (student = hint then distillation; the HAI, CTF and fine-tuning baselines);
// checkpoints after every epoch and resumption from them.

#include "iaplan/predict/config.hpp"
#include "iaplan/predict/dataset.hpp"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace iaplan::predict {

/// What `iaplan train --stage` names. A recipe runs one or two phases; each phase optimises one loss:
/// SmoothL1 on the data ("teacher" loss), L_gui of Eq. (6) ("hint") or SmoothL1 + ν·L_T of Eqs. (3)–(4)
/// ("distill").
enum class TrainingRecipe {
  kTeacher,   ///< one teacher-loss phase; 80/20 split (training.validation_fraction); with init_model: fine-tuning
  kHint,      ///< one hint phase against the frozen teacher (90/10 split)
  kDistill,   ///< one distillation phase (90/10); from init_model if given (the hint-stage student), else fresh
  kStudent,   ///< Algorithm 1: fresh student, hint phase, then distillation from the hint phase's best weights
  kHai,       ///< HAI baseline: teacher loss from a fresh network on the (AV–HDV) data only (90/10)
  kCtf,       ///< CTF baseline: distillation of a fresh student without the hint phase (90/10)
  kFinetune,  ///< fine-tuning baseline: the teacher's weights trained further with the teacher loss (90/10)
};

/// Parses "teacher", "hint", "distill", "student", "hai", "ctf", "finetune"; throws InputError listing the
/// known names otherwise.
TrainingRecipe parse_training_recipe(const std::string& name);
const char* to_string(TrainingRecipe recipe);
/// The recipe names in declaration order (for help texts and checks).
std::vector<std::string> training_recipe_names();

/// Progress after one epoch (printed on stderr by the CLI).
struct EpochProgress {
  std::string phase;  ///< "teacher", "hint" or "distill" (the loss being optimised)
  int phase_index = 1;
  int phase_count = 1;
  int epoch = 0;  ///< 1-based, within the phase
  int max_epochs = 0;
  double train_loss = 0.0;       ///< mean phase loss over the epoch's training batches
  double validation_loss = 0.0;  ///< phase loss on the validation split (the early-stopping criterion for hint)
  double validation_ade_m = 0.0;
  double validation_fde_m = 0.0;
  double learning_rate = 0.0;
  double samples_per_s = 0.0;
  double eta_s = 0.0;  ///< to max_epochs at the current rate
  bool improved = false;
};

/// Reported once when a phase has set up its network and optimiser, before its first epoch.
struct PhaseStart {
  std::string phase;
  int phase_index = 1;
  int resumed_after_epoch = 0;         ///< 0: fresh start; k: state restored from the checkpoint after epoch k
  std::string parameters_fingerprint;  ///< FNV-1a of every parameter's bytes at this moment
  /// The file the weights came from: the init model, the teacher when training.student_init copied (some of) its
  /// weights into a fresh student, empty for a fresh random initialisation.
  std::filesystem::path init_model;
};

struct TrainingRequest {
  TrainingRecipe recipe = TrainingRecipe::kTeacher;
  PredictorConfig model;
  TrainingConfig training;
  std::uint64_t seed = 1;
  std::filesystem::path teacher_model;  ///< hint, distill, student, ctf, finetune: the frozen teacher (required)
  /// Optional start weights for the teacher, hint and distill recipes; the architecture and normalisation
  /// then come from this file (`model` is ignored). Not allowed with student, hai, ctf, finetune (their
  /// initialisation is part of the recipe).
  std::filesystem::path init_model;
  /// Continue from the checkpoints next to the output (checkpoint_path) when they exist; a checkpoint of a
  /// different run (data, teacher, seed, configuration) is refused naming the difference.
  bool resume = false;
  std::function<void(const EpochProgress&)> on_epoch;     ///< optional
  std::function<void(const PhaseStart&)> on_phase_start;  ///< optional
  /// Optional; polled before every batch. When it returns true the current epoch is abandoned, the last
  /// checkpoint stays as it is and train_model returns with `interrupted` set (no model file is written).
  std::function<bool()> stop_requested;
};

struct TrainingReport {
  bool interrupted = false;  ///< stop_requested returned true; the checkpoint holds epoch `epochs_run`
  int epochs_run = 0;        ///< of the last phase run (completed epochs, including resumed ones)
  int best_epoch = 0;
  double best_validation_ade_m = 0.0;
  double best_validation_fde_m = 0.0;
  double first_train_loss = 0.0;
  double last_train_loss = 0.0;
  std::int64_t train_samples = 0;
  std::int64_t validation_samples = 0;
  double samples_per_s = 0.0;  ///< training samples processed per wall-clock second (optimiser steps only)
  double wall_time_s = 0.0;
  std::filesystem::path checkpoint;  ///< checkpoint of the last phase run
};

/// Trains a model on `data` with the request's recipe and writes the model file to `out` atomically.
/// The episodes are split (by episode group, see split_episode_groups) with `request.seed`:
/// training.validation_fraction for the teacher recipe, training.student_validation_fraction otherwise; every
/// phase of a recipe uses the same split. Each phase keeps the weights with the best validation criterion
/// (ADE; the hint loss for the hint phase) and stops after training.early_stopping_patience epochs without
/// improvement. The student recipe writes its hint phase's model to hint_model_path(out) and starts the
/// distillation from it, exactly as `--stage hint` followed by `--stage distill --init` would. Students use the
/// teacher's normalisation. After every epoch the phase's state (weights, optimiser, epoch, shuffle order and
/// both random generators, best-so-far weights and criterion, learning rate) is written atomically to its
/// checkpoint; with `request.resume` a run continues from there and reaches the same weights as an
/// uninterrupted run (training.threads = 1). Deterministic for a seed with training.threads = 1. A fresh student
/// starts as training.student_init says; training.branch_data joins the training split of every phase but the
/// hint stage (TrainingConfig). Throws InputError if the data cannot be split, a model file or branch data set is
/// unusable (named), the teacher is missing or not wanted, init_model is given to a recipe that does not take it,
/// training.student_init is not "random" for a recipe without a fresh student or together with init_model, or the
/// student's architecture cannot take the teacher's weights (naming the keys), the hint phase's student and
/// teacher h0 sizes differ, or a checkpoint belongs to a different run.
TrainingReport train_model(const Dataset& data, const TrainingRequest& request, const std::filesystem::path& out);

/// OUT with its extension replaced by ".ckpt" (the checkpoint of the recipe's last phase).
std::filesystem::path checkpoint_path(const std::filesystem::path& out);
/// OUT with its extension replaced by ".hint.pt": the student recipe's hint-phase model (its checkpoint is
/// checkpoint_path of this path).
std::filesystem::path hint_model_path(const std::filesystem::path& out);

/// The identity of a training run as a JSON object string: recipe, seed, checksums of the data, of the branch
/// data sets and of the teacher and init files, the architecture and every training setting except `threads`
/// (the options added after the paper's recipe only when they are not at their defaults). Stored in every
/// model file (training_json "run_key") and checkpoint; compared on resume. Throws InputError if a named
/// teacher or init file cannot be read.
std::string training_run_key(const Dataset& data, const TrainingRequest& request);
/// `key: stored vs current` for every differing entry of two run keys (empty when equal). `ignore_epochs`:
/// the epoch budget may differ (resuming with a larger budget continues the same run).
std::vector<std::string> run_key_differences(const std::string& stored, const std::string& current, bool ignore_epochs);

}  // namespace iaplan::predict
