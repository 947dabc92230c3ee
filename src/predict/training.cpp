#include "iaplan/predict/training.hpp"

#include "model.hpp"

#include "iaplan/common/error.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace iaplan::predict {

TrainingStage parse_training_stage(const std::string& name) {
  if (name == "teacher") return TrainingStage::kTeacher;
  if (name == "hint") return TrainingStage::kHint;
  if (name == "distill") return TrainingStage::kDistill;
  throw InputError("unknown training stage '" + name + "' (known: teacher, hint, distill)");
}

const char* to_string(TrainingStage stage) {
  switch (stage) {
    case TrainingStage::kTeacher:
      return "teacher";
    case TrainingStage::kHint:
      return "hint";
    case TrainingStage::kDistill:
      return "distill";
  }
  return "unknown";
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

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
  auto [delta_offset, delta_scale] =
      offset_scale(delta.select(2, 0).flatten(), delta.select(2, 1).flatten(), 1e-3, 1e-3);
  model->set_normalisation(pos_offset, pos_scale, vel_offset, vel_scale, delta_offset, delta_scale);
}

struct Evaluation {
  double ade_m = 0.0;
  double fde_m = 0.0;
  torch::Tensor errors;  // (N, 25, 2) prediction − truth
};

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

/// The stage's loss on one batch (teacher may be null for the teacher stage).
torch::Tensor stage_loss(TrainingStage stage, InteractionPredictor& model, InteractionPredictor* teacher,
                         const Batch& b, const TrainingConfig& tc) {
  switch (stage) {
    case TrainingStage::kTeacher:
      return torch::smooth_l1_loss(model->forward(b), b.target_future);
    case TrainingStage::kHint: {
      torch::Tensor h0_teacher;
      {
        torch::NoGradGuard no_grad;
        h0_teacher = (*teacher)->encode(b).h0;
      }
      return 0.5 * (model->encode(b).h0 - h0_teacher).pow(2).sum(1).mean();  // Eq. (6)
    }
    case TrainingStage::kDistill: {
      torch::Tensor teacher_prediction;
      {
        torch::NoGradGuard no_grad;
        teacher_prediction = (*teacher)->forward(b);
      }
      auto prediction = model->forward(b);
      return torch::smooth_l1_loss(prediction, b.target_future) +
             tc.distill_weight *
                 bounded_teacher_loss(prediction, teacher_prediction, b.target_future, tc.distill_margin_m2);
    }
  }
  throw std::logic_error("unhandled training stage");
}

double mean_stage_loss(TrainingStage stage, InteractionPredictor& model, InteractionPredictor* teacher,
                       const torch::Tensor& records, const TrainingConfig& tc) {
  torch::NoGradGuard no_grad;
  model->eval();
  double sum = 0.0;
  const auto n = records.size(0);
  for (std::int64_t i = 0; i < n; i += 256) {
    const auto count = std::min<std::int64_t>(256, n - i);
    sum += stage_loss(stage, model, teacher, batch_from_records(records.narrow(0, i, count)), tc).item<double>() *
           static_cast<double>(count);
  }
  return sum / static_cast<double>(std::max<std::int64_t>(n, 1));
}

std::vector<torch::Tensor> snapshot(InteractionPredictor& model) {
  std::vector<torch::Tensor> state;
  for (const auto& p : model->parameters()) state.push_back(p.detach().clone());
  return state;
}

void restore(InteractionPredictor& model, const std::vector<torch::Tensor>& state) {
  torch::NoGradGuard no_grad;
  auto params = model->parameters();
  for (std::size_t i = 0; i < params.size(); ++i) params[i].copy_(state[i]);
}

}  // namespace

TrainingReport train_model(const Dataset& data, const TrainingRequest& req, const std::filesystem::path& out) {
  const TrainingConfig& tc = req.training;
  const bool student = req.stage != TrainingStage::kTeacher;
  set_compute_threads(tc.threads);
  torch::manual_seed(req.seed);
  const auto t_start = Clock::now();

  // 1. Split by episode (never by window) and build tensors.
  const double validation_fraction = student ? tc.student_validation_fraction : tc.validation_fraction;
  const EpisodeSplit split = split_episodes(static_cast<int>(data.episodes.size()), validation_fraction, req.seed);
  const Dataset train = select_episodes(data, split.train);
  const Dataset validation = select_episodes(data, split.validation);
  if (train.samples() == 0 || validation.samples() == 0) {
    throw InputError("dataset '" + data.source + "': cannot split " + std::to_string(data.episodes.size()) +
                     " episodes into non-empty training and validation sets (" + std::to_string(train.samples()) +
                     " / " + std::to_string(validation.samples()) + " samples)");
  }
  const torch::Tensor train_records = records_tensor(train);
  const torch::Tensor validation_records = records_tensor(validation);

  // 2. Teacher (student stages), network (fresh or from init_model), normalisation, optimiser.
  LoadedModel teacher;
  if (student) {
    if (req.teacher_model.empty()) {
      throw InputError(std::string("training stage '") + to_string(req.stage) + "' needs a teacher model (--teacher)");
    }
    teacher = load_model_file(req.teacher_model);
    teacher.model->eval();
  }
  InteractionPredictor model{nullptr};
  PredictorConfig architecture = req.model;
  if (!req.init_model.empty()) {
    LoadedModel init = load_model_file(req.init_model);
    model = init.model;
    architecture = init.metadata.config;
  } else {
    torch::manual_seed(req.seed);  // loading the teacher drew from the generator: initialise from the seed alone
    model = InteractionPredictor(req.model);
    if (student) {
      copy_normalisation(teacher.model, model);
    } else {
      fit_normalisation(model, train_records);
    }
  }
  if (req.stage == TrainingStage::kHint && architecture.model_dim != teacher.metadata.config.model_dim) {
    throw InputError("hint stage: the student's h0 (model_dim " + std::to_string(architecture.model_dim) +
                     ") must match the teacher's (model_dim " + std::to_string(teacher.metadata.config.model_dim) +
                     " in '" + req.teacher_model.string() + "')");
  }
  InteractionPredictor* teacher_net = student ? &teacher.model : nullptr;
  torch::optim::Adam optimiser(req.stage == TrainingStage::kHint ? encoder_parameters(model) : model->parameters(),
                               torch::optim::AdamOptions(tc.learning_rate).weight_decay(tc.weight_decay));

  TrainingReport report;
  report.train_samples = train.samples();
  report.validation_samples = validation.samples();
  report.best_validation_ade_m = std::numeric_limits<double>::infinity();
  double best_criterion = std::numeric_limits<double>::infinity();
  std::vector<torch::Tensor> best_state = snapshot(model);
  std::mt19937_64 rng(req.seed ^ 0x9e3779b97f4a7c15ULL);
  std::vector<std::int64_t> order(static_cast<std::size_t>(train.samples()));
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<std::int64_t>(i);
  double learning_rate = tc.learning_rate;
  double step_time_s = 0.0;
  std::int64_t stepped_samples = 0;
  int epochs_without_improvement = 0;

  for (int epoch = 1; epoch <= tc.epochs; ++epoch) {
    const auto t_epoch = Clock::now();
    // 3. One pass over the shuffled training samples.
    for (std::size_t i = order.size(); i > 1; --i) {
      std::swap(order[i - 1], order[rng() % i]);
    }
    model->train();
    double loss_sum = 0.0;
    std::int64_t batches = 0;
    const auto t_steps = Clock::now();
    for (std::size_t first = 0; first < order.size(); first += static_cast<std::size_t>(tc.batch_size)) {
      const auto count = std::min<std::size_t>(static_cast<std::size_t>(tc.batch_size), order.size() - first);
      auto index = torch::from_blob(order.data() + first, {static_cast<std::int64_t>(count)}, torch::kInt64);
      const Batch b = batch_from_records(train_records.index_select(0, index));
      optimiser.zero_grad();
      auto loss = stage_loss(req.stage, model, teacher_net, b, tc);
      loss.backward();
      if (tc.grad_clip_norm > 0.0) torch::nn::utils::clip_grad_norm_(model->parameters(), tc.grad_clip_norm);
      optimiser.step();
      loss_sum += loss.item<double>();
      ++batches;
    }
    step_time_s += seconds_since(t_steps);
    stepped_samples += train.samples();
    const double train_loss = loss_sum / static_cast<double>(std::max<std::int64_t>(batches, 1));

    // 4. Validation, early stopping (ADE; hint stage: the hint loss), learning-rate schedule.
    const Evaluation ev = evaluate(model, validation_records, 256);
    const double validation_loss = student
                                       ? mean_stage_loss(req.stage, model, teacher_net, validation_records, tc)
                                       : torch::smooth_l1_loss(ev.errors, torch::zeros_like(ev.errors)).item<double>();
    const double criterion = req.stage == TrainingStage::kHint ? validation_loss : ev.ade_m;
    EpochProgress progress;
    progress.epoch = epoch;
    progress.max_epochs = tc.epochs;
    progress.train_loss = train_loss;
    progress.validation_loss = validation_loss;
    progress.validation_ade_m = ev.ade_m;
    progress.validation_fde_m = ev.fde_m;
    progress.learning_rate = learning_rate;
    progress.samples_per_s = stepped_samples / std::max(step_time_s, 1e-9);
    progress.eta_s = seconds_since(t_epoch) * (tc.epochs - epoch);
    if (epoch == 1) report.first_train_loss = train_loss;
    report.last_train_loss = train_loss;
    report.epochs_run = epoch;
    if (std::isfinite(criterion) && criterion < best_criterion) {
      best_criterion = criterion;
      report.best_validation_ade_m = ev.ade_m;
      report.best_validation_fde_m = ev.fde_m;
      report.best_epoch = epoch;
      best_state = snapshot(model);
      epochs_without_improvement = 0;
      progress.improved = true;
    } else {
      ++epochs_without_improvement;
    }
    if (req.on_epoch) req.on_epoch(progress);
    if (epochs_without_improvement >= tc.early_stopping_patience) break;
    learning_rate *= tc.lr_decay_per_epoch;
    for (auto& group : optimiser.param_groups()) {
      static_cast<torch::optim::AdamOptions&>(group.options()).lr(learning_rate);
    }
  }
  restore(model, best_state);

  // 5. Per-step error covariance of the best model on the validation split (uncertainty, DESIGN.md §7).
  ModelMetadata meta;
  meta.config = architecture;
  {
    const Evaluation ev = evaluate(model, validation_records, 256);
    auto e = ev.errors.to(torch::kFloat64);
    auto centred = e - e.mean(0, true);
    const double n = static_cast<double>(std::max<std::int64_t>(e.size(0) - 1, 1));
    for (int t = 0; t < kHorizonPoints; ++t) {
      auto c = centred.select(1, t);  // (N, 2)
      auto cov = c.t().mm(c) / n;
      meta.step_covariance.push_back({cov[0][0].item<double>(), cov[0][1].item<double>(), cov[1][1].item<double>()});
    }
  }
  report.samples_per_s = stepped_samples / std::max(step_time_s, 1e-9);
  report.wall_time_s = seconds_since(t_start);
  meta.training_json = nlohmann::json{{"stage", to_string(req.stage)},
                                      {"seed", req.seed},
                                      {"data", data.source},
                                      {"teacher", req.teacher_model.string()},
                                      {"init", req.init_model.string()},
                                      {"train_episodes", split.train.size()},
                                      {"validation_episodes", split.validation.size()},
                                      {"train_samples", report.train_samples},
                                      {"validation_samples", report.validation_samples},
                                      {"epochs_run", report.epochs_run},
                                      {"best_epoch", report.best_epoch},
                                      {"validation_ade_m", report.best_validation_ade_m},
                                      {"validation_fde_m", report.best_validation_fde_m},
                                      {"batch_size", tc.batch_size},
                                      {"learning_rate", tc.learning_rate},
                                      {"lr_decay_per_epoch", tc.lr_decay_per_epoch}}
                           .dump();
  save_model_file(out, model, meta);
  return report;
}

}  // namespace iaplan::predict
