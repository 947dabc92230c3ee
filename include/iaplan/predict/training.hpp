#pragma once
// `iaplan train`: the teacher stage of the paper's transfer-learning scheme (Section III-B, Algorithm 1
// step (a)). The stage enum leaves room for the student stages (hint, distillation), not implemented yet.

#include "iaplan/predict/config.hpp"
#include "iaplan/predict/dataset.hpp"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

namespace iaplan::predict {

enum class TrainingStage {
  kTeacher,  ///< HDV–HDV data, the "plan" input is the other vehicle's actual future; 80/20 split by episode
};

/// Parses "teacher"; throws InputError listing the known stages otherwise.
TrainingStage parse_training_stage(const std::string& name);
const char* to_string(TrainingStage stage);

/// Progress after one epoch (printed on stderr by the CLI).
struct EpochProgress {
  int epoch = 0;  ///< 1-based
  int max_epochs = 0;
  double train_loss = 0.0;  ///< mean SmoothL1 [m] over the epoch's training batches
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

/// Trains a model on `data` (split by episode with `request.seed`), keeps the weights with the best
/// validation ADE (early stopping), computes the per-step validation error covariance, and writes the model
/// file to `out` atomically. Deterministic for a seed with training.threads = 1. Throws InputError if the
/// data cannot be split (fewer than two episodes or an empty side).
TrainingReport train_model(const Dataset& data, const TrainingRequest& request, const std::filesystem::path& out);

}  // namespace iaplan::predict
