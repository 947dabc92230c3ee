#pragma once
// A training phase's checkpoint (written after every epoch, src/predict/training.cpp): the weights, the
// optimiser, the best weights so far, the shuffling order and both random generators, and the run key and
// phase it belongs to, so that `iaplan train --resume` continues to the same final weights.

#include "model.hpp"

#include <torch/torch.h>

#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace iaplan::predict {

/// Everything a phase carries from one epoch to the next (what a checkpoint holds besides the weights and
/// the optimiser).
struct PhaseState {
  int epoch = 0;  ///< completed epochs
  bool stopped_early = false;
  double learning_rate = 0.0;
  std::optional<double> best_criterion;
  int best_epoch = 0;
  double best_ade_m = std::numeric_limits<double>::infinity();
  double best_fde_m = std::numeric_limits<double>::infinity();
  int epochs_without_improvement = 0;
  double first_train_loss = 0.0;
  double last_train_loss = 0.0;
  std::mt19937_64 rng;
  std::vector<std::int64_t> order;
  std::vector<torch::Tensor> best_state;
};

/// How a checkpoint was restored. kStaleInit: the checkpoint started from other init weights (the student's
/// hint phase was continued since), so the phase must start afresh.
enum class CheckpointLoad { kRestored, kStaleInit };

/// Writes the phase's checkpoint atomically.
void save_checkpoint(const std::filesystem::path& path, const std::string& run_key, const std::string& phase_label,
                     const std::string& init_checksum, InteractionPredictor& model, torch::optim::Optimizer& optimiser,
                     const PhaseState& s);

/// Restores a phase from its checkpoint. Throws InputError naming the file if it is not a checkpoint or
/// belongs to a different run.
CheckpointLoad load_checkpoint(const std::filesystem::path& path, const std::string& run_key,
                               const std::string& phase_label, const std::string& init_checksum,
                               InteractionPredictor& model, torch::optim::Optimizer& optimiser, PhaseState& s);

}  // namespace iaplan::predict
