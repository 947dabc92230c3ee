#pragma once
// `iaplan train`: the stages of the paper's transfer-learning scheme (Section III-B, Fig. 5, Algorithm 1):
// (a) teacher, (b) hint (student encoder guided by the frozen teacher's h0), (c) bounded distillation.

#include "iaplan/predict/config.hpp"
#include "iaplan/predict/dataset.hpp"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

namespace iaplan::predict {

enum class TrainingStage {
  kTeacher,  ///< SmoothL1 on the data (HDV–HDV for the teacher; AV–HDV for HAI, or fine-tuning with init_model)
  kHint,     ///< student encoder only: L_gui = ½‖h0_T − h0_S‖² (Eq. 6) against the frozen teacher
  kDistill,  ///< whole student: SmoothL1(X̂_S, X_R) + ν·L_T (Eqs. 3–4), bounded by the frozen teacher
};

/// Parses "teacher", "hint", "distill"; throws InputError listing the known stages otherwise.
TrainingStage parse_training_stage(const std::string& name);
const char* to_string(TrainingStage stage);

/// Progress after one epoch (printed on stderr by the CLI).
struct EpochProgress {
  int epoch = 0;  ///< 1-based
  int max_epochs = 0;
  double train_loss = 0.0;       ///< mean stage loss over the epoch's training batches
  double validation_loss = 0.0;  ///< stage loss on the validation split (the early-stopping criterion for hint)
  double validation_ade_m = 0.0;
  double validation_fde_m = 0.0;
  double learning_rate = 0.0;
  double samples_per_s = 0.0;
  double eta_s = 0.0;  ///< to max_epochs at the current rate
  bool improved = false;
};

struct TrainingRequest {
  TrainingStage stage = TrainingStage::kTeacher;
  PredictorConfig model;
  TrainingConfig training;
  std::uint64_t seed = 1;
  std::filesystem::path teacher_model;  ///< hint, distill: the frozen teacher (required)
  /// Optional start weights; the architecture and normalisation then come from this file (`model` is
  /// ignored). Teacher stage: fine-tuning; distill: the hint-stage student.
  std::filesystem::path init_model;
  std::function<void(const EpochProgress&)> on_epoch;  ///< optional
};

struct TrainingReport {
  int epochs_run = 0;
  int best_epoch = 0;
  double best_validation_ade_m = 0.0;
  double best_validation_fde_m = 0.0;
  double first_train_loss = 0.0;
  double last_train_loss = 0.0;
  std::int64_t train_samples = 0;
  std::int64_t validation_samples = 0;
  double samples_per_s = 0.0;  ///< training samples processed per wall-clock second (optimiser steps only)
  double wall_time_s = 0.0;
};

/// Trains a model on `data` (split by episode with `request.seed`: training.validation_fraction for the
/// teacher stage, training.student_validation_fraction for hint/distill), keeps the weights with the best
/// validation criterion (ADE; the hint loss for the hint stage), computes the per-step validation error
/// covariance, and writes the model file to `out` atomically. Students use the teacher's normalisation.
/// Deterministic for a seed with training.threads = 1. Throws InputError if the data cannot be split, a
/// model file is unusable (named), the teacher is missing for a student stage, or the hint stage's student
/// and teacher h0 sizes differ.
TrainingReport train_model(const Dataset& data, const TrainingRequest& request, const std::filesystem::path& out);

}  // namespace iaplan::predict
