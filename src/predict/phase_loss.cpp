#include "phase_loss.hpp"

#include <algorithm>
#include <stdexcept>

namespace iaplan::predict::detail {

/// Offset (mean) and scale (std, floored) of a set of values.
std::pair<torch::Tensor, torch::Tensor> offset_scale(const torch::Tensor& s, const torch::Tensor& d, double min_s,
                                                     double min_d) {
  auto offset = torch::stack({s.mean(), d.mean()});
  auto scale = torch::stack({s.std().clamp_min(min_s), d.std().clamp_min(min_d)});
  return {offset, scale};
}

/// Normalisation statistics from the training records (DESIGN.md §3 predictor frame).
void fit_normalisation(InteractionPredictor& model, const torch::Tensor& records) {
  torch::NoGradGuard no_grad;
  const Batch b = batch_from_records(records);
  auto hist = torch::cat({b.ego_history, b.target_history}, 1);  // (N, 32, 4)
  auto fut = torch::cat({b.plan, b.target_future}, 1);           // (N, 50, 2)
  auto s = torch::cat({hist.select(2, 0).flatten(), fut.select(2, 0).flatten()});
  auto d = torch::cat({hist.select(2, 1).flatten(), fut.select(2, 1).flatten()});
  auto [pos_offset, pos_scale] = offset_scale(s, d, 1.0, 0.1);
  auto [vel_offset, vel_scale] = offset_scale(hist.select(2, 2).flatten(), hist.select(2, 3).flatten(), 0.1, 0.01);
  auto now = b.target_history.select(1, kHistoryPoints - 1).narrow(1, 0, 2).unsqueeze(1);
  auto steps = torch::cat({now, b.target_future}, 1);
  auto delta = steps.narrow(1, 1, kHorizonPoints) - steps.narrow(1, 0, kHorizonPoints);
  if (model->config().step_offset == "current_velocity") {  // deviations from the current-velocity step
    delta = delta - b.target_history.select(1, kHistoryPoints - 1).narrow(1, 2, 2).unsqueeze(1) * kPredictorStep_s;
  }
  auto [delta_offset, delta_scale] =
      offset_scale(delta.select(2, 0).flatten(), delta.select(2, 1).flatten(), 1e-3, 1e-3);
  model->set_normalisation(pos_offset, pos_scale, vel_offset, vel_scale, delta_offset, delta_scale);
}

Evaluation evaluate(InteractionPredictor& model, const torch::Tensor& records, int batch_size) {
  torch::NoGradGuard no_grad;
  model->eval();
  std::vector<torch::Tensor> errors;
  const auto n = records.size(0);
  for (std::int64_t i = 0; i < n; i += batch_size) {
    const Batch b = batch_from_records(records.narrow(0, i, std::min<std::int64_t>(batch_size, n - i)));
    errors.push_back(model->forward(b) - b.target_future);
  }
  Evaluation ev;
  ev.errors = torch::cat(errors, 0);
  auto dist = ev.errors.norm(2, 2);  // (N, 25)
  ev.ade_m = dist.mean().item<double>();
  ev.fde_m = dist.select(1, kHorizonPoints - 1).mean().item<double>();
  return ev;
}

/// The distill phase's loss on one batch: Eqs. (3)-(4), plus our additions when their weights are on: the gate
/// regularisation (gate_weight · gate_loss against the teacher's eps on the same scenes) and what-if
/// distillation (whatif_weight · SmoothL1 to the teacher's answers to perturbed plans). The student's forward
/// pass is encode then decode, the same operations and random draws as forward().
torch::Tensor distill_batch_loss(InteractionPredictor& model, InteractionPredictor& teacher, const Batch& b,
                                 const TrainingConfig& tc) {
  const torch::Tensor target_state = b.target_history.select(1, kHistoryPoints - 1);
  Encoding teacher_encoding;
  torch::Tensor teacher_prediction;
  {
    torch::NoGradGuard no_grad;
    teacher_encoding = teacher->encode(b);
    teacher_prediction = teacher->decode(teacher_encoding, target_state, b.plan);
  }
  const Encoding encoding = model->encode(b);
  auto loss = distillation_loss(model->decode(encoding, target_state, b.plan), teacher_prediction, b.target_future,
                                tc.distill_weight, tc.distill_margin_m2);  // Eqs. (3)-(4)
  if (tc.gate_weight > 0.0) loss = loss + tc.gate_weight * gate_loss(encoding.eps, teacher_encoding.eps);
  if (tc.whatif_weight > 0.0) {
    Batch alternative = b;
    alternative.plan = whatif_plans(b.plan, tc.whatif_accel_mps2, tc.whatif_lateral_m);
    torch::Tensor teacher_answer;
    {
      torch::NoGradGuard no_grad;
      teacher_answer = teacher->forward(alternative);
    }
    loss = loss + tc.whatif_weight * torch::smooth_l1_loss(model->forward(alternative), teacher_answer);
  }
  return loss;
}

/// The phase's loss on one batch (teacher may be null for the teacher loss).
torch::Tensor phase_loss(PhaseLoss loss, InteractionPredictor& model, InteractionPredictor* teacher, const Batch& b,
                         const TrainingConfig& tc) {
  switch (loss) {
    case PhaseLoss::kTeacher:
      return torch::smooth_l1_loss(model->forward(b), b.target_future);
    case PhaseLoss::kHint: {
      torch::Tensor h0_teacher;
      {
        torch::NoGradGuard no_grad;
        h0_teacher = (*teacher)->encode(b).h0;
      }
      return hint_loss(model->encode(b).h0, h0_teacher);  // Eq. (6)
    }
    case PhaseLoss::kDistill:
      return distill_batch_loss(model, *teacher, b, tc);
  }
  throw std::logic_error("unhandled training phase");
}

double mean_phase_loss(PhaseLoss loss, InteractionPredictor& model, InteractionPredictor* teacher,
                       const torch::Tensor& records, const TrainingConfig& tc) {
  torch::NoGradGuard no_grad;
  model->eval();
  double sum = 0.0;
  const auto n = records.size(0);
  for (std::int64_t i = 0; i < n; i += 256) {
    const auto count = std::min<std::int64_t>(256, n - i);
    sum += phase_loss(loss, model, teacher, batch_from_records(records.narrow(0, i, count)), tc).item<double>() *
           static_cast<double>(count);
  }
  return sum / static_cast<double>(std::max<std::int64_t>(n, 1));
}

}  // namespace iaplan::predict::detail
