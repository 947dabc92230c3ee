#pragma once
// The losses and measurements of the training phases (paper Eqs. 3-6 and our additions, docs/predictor.md):
// normalisation statistics, evaluation on records, and each phase's batch loss. Internal to src/predict.

#include "model.hpp"
#include "recipe.hpp"

#include "iaplan/predict/config.hpp"

#include <torch/torch.h>

#include <utility>

namespace iaplan::predict::detail {

/// Offset (mean) and scale (std, floored) of a set of values.
std::pair<torch::Tensor, torch::Tensor> offset_scale(const torch::Tensor& s, const torch::Tensor& d, double min_s,
                                                     double min_d);

/// Normalisation statistics from the training records (DESIGN.md §3 predictor frame).
void fit_normalisation(InteractionPredictor& model, const torch::Tensor& records);

struct Evaluation {
  double ade_m = 0.0;
  double fde_m = 0.0;
  torch::Tensor errors;  // (N, 25, 2) prediction − truth
};

/// ADE, FDE and the errors of the model on the records (evaluation mode, no gradients).
Evaluation evaluate(InteractionPredictor& model, const torch::Tensor& records, int batch_size);

/// The distill phase's loss on one batch: Eqs. (3)-(4), plus the gate regularisation and what-if distillation
/// when their weights are on.
torch::Tensor distill_batch_loss(InteractionPredictor& model, InteractionPredictor& teacher, const Batch& b,
                                 const TrainingConfig& tc);

/// The phase's loss on one batch (teacher may be null for the teacher loss).
torch::Tensor phase_loss(PhaseLoss loss, InteractionPredictor& model, InteractionPredictor* teacher, const Batch& b,
                         const TrainingConfig& tc);

/// The phase's mean loss over the records (evaluation mode, no gradients).
double mean_phase_loss(PhaseLoss loss, InteractionPredictor& model, InteractionPredictor* teacher,
                       const torch::Tensor& records, const TrainingConfig& tc);

}  // namespace iaplan::predict::detail
