#include "iaplan/predict/training.hpp"

#include "checkpoint.hpp"
#include "model.hpp"
#include "phase_loss.hpp"
#include "recipe.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"

#include <ATen/CPUGeneratorImpl.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace iaplan::predict {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct RecipeName {
  TrainingRecipe recipe;
  const char* name;
};
constexpr RecipeName kRecipeNames[] = {
    {TrainingRecipe::kTeacher, "teacher"},   {TrainingRecipe::kHint, "hint"}, {TrainingRecipe::kDistill, "distill"},
    {TrainingRecipe::kStudent, "student"},   {TrainingRecipe::kHai, "hai"},   {TrainingRecipe::kCtf, "ctf"},
    {TrainingRecipe::kFinetune, "finetune"},
};

}  // namespace

TrainingRecipe parse_training_recipe(const std::string& name) {
  for (const auto& r : kRecipeNames) {
    if (name == r.name) return r.recipe;
  }
  std::string known;
  for (const auto& r : kRecipeNames) known += (known.empty() ? "" : ", ") + std::string(r.name);
  throw InputError("unknown training stage '" + name + "' (known: " + known + ")");
}

const char* to_string(TrainingRecipe recipe) {
  for (const auto& r : kRecipeNames) {
    if (recipe == r.recipe) return r.name;
  }
  return "unknown";
}

std::vector<std::string> training_recipe_names() {
  std::vector<std::string> out;
  for (const auto& r : kRecipeNames) out.emplace_back(r.name);
  return out;
}

fs::path checkpoint_path(const fs::path& out) {
  fs::path p = out;
  return p.replace_extension(".ckpt");
}

fs::path hint_model_path(const fs::path& out) {
  fs::path p = out;
  return p.replace_extension(".hint.pt");
}

namespace {

using detail::effective_request;
using detail::evaluate;
using detail::Evaluation;
using detail::fit_normalisation;
using detail::mean_phase_loss;
using detail::Phase;
using detail::phase_loss;
using detail::phase_name;
using detail::PhaseLoss;
using detail::plan_recipe;
using detail::RecipePlan;
using detail::training_settings;

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string file_checksum(const fs::path& path) { return path.empty() ? std::string() : fnv1a_hex(read_file(path)); }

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

void set_learning_rate(torch::optim::Optimizer& optimiser, double learning_rate) {
  for (auto& group : optimiser.param_groups()) {
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(learning_rate);
  }
}

/// What every phase of one recipe shares.
struct RecipeContext {
  const TrainingRequest& req;
  const Dataset& data;
  const RecipePlan& plan;
  const EpisodeSplit& split;
  const torch::Tensor& train_records;
  const torch::Tensor& validation_records;
  const torch::Tensor& branch_records;  ///< training.branch_data, (0, 432) when there is none
  /// Rows of branch_records by scene (first row, count), scenes with at least two records: the groups of the
  /// what-if difference loss (training.branch_difference_weight).
  const std::vector<std::pair<std::int64_t, std::int64_t>>& branch_scenes;
  std::string run_key;
};

/// The architecture keys (differences() entries, student vs teacher) that keep the student from taking the
/// teacher's weights under training.student_init = `init`: for "teacher_decoder" those that shape or drive
/// the gate and decoder, for "teacher" every key except dropout (no weights).
std::vector<std::string> init_blockers(const std::string& init, const PredictorConfig& student,
                                       const PredictorConfig& teacher) {
  static const std::vector<std::string> kDecoderKeys = {"model_dim",  "decoder_hidden", "head_hidden", "gate_hidden",
                                                        "plan_input", "decoder_input",  "step_offset"};
  std::vector<std::string> out;
  for (const std::string& d : differences(student, teacher)) {
    const std::string key = d.substr(0, d.find(':'));
    const bool decoder_key = std::find(kDecoderKeys.begin(), kDecoderKeys.end(), key) != kDecoderKeys.end();
    if (key == "dropout" || (init == "teacher_decoder" && !decoder_key)) continue;
    out.push_back(d);
  }
  return out;
}

/// Applies training.student_init to a fresh student (TrainingConfig::student_init): the teacher's gate and
/// decoder ("teacher_decoder") or all its weights ("teacher"); nothing for "random". Throws InputError naming
/// the key, the teacher file and the differing architecture keys when the student cannot take the weights.
void initialise_student(const TrainingRequest& req, LoadedModel& teacher, InteractionPredictor& student) {
  const std::string& init = req.training.student_init;
  if (init == "random") return;
  const auto blockers = init_blockers(init, req.model, teacher.metadata.config);
  if (!blockers.empty()) {
    std::string msg = "training.student_init '" + init + "': the student's architecture differs from the teacher's ('" +
                      req.teacher_model.string() + "'; student vs teacher):";
    for (const auto& b : blockers) msg += " " + b + ";";
    throw InputError(msg);
  }
  copy_parameters(teacher.model, student, init == "teacher" ? std::vector<std::string>{} : decoder_module_names());
}

/// Per-step error covariance of the model on the validation split (uncertainty, DESIGN.md §7).
std::vector<Covariance2> validation_covariance(InteractionPredictor& model, const torch::Tensor& validation_records) {
  std::vector<Covariance2> out;
  const Evaluation ev = evaluate(model, validation_records, 256);
  auto e = ev.errors.to(torch::kFloat64);
  auto centred = e - e.mean(0, true);
  const double n = static_cast<double>(std::max<std::int64_t>(e.size(0) - 1, 1));
  for (int t = 0; t < kHorizonPoints; ++t) {
    auto c = centred.select(1, t);  // (N, 2)
    auto cov = c.t().mm(c) / n;
    out.push_back({cov[0][0].item<double>(), cov[0][1].item<double>(), cov[1][1].item<double>()});
  }
  return out;
}

/// The networks of one phase: the frozen teacher (when the recipe has one), the network it trains (fresh or
/// from the init file) and that network's architecture.
struct PhaseNetworks {
  LoadedModel teacher;
  InteractionPredictor model{nullptr};
  PredictorConfig architecture;
};

/// Step 1 of a phase: seed, teacher, network (fresh with the teacher's or fitted normalisation and
/// training.student_init, or the init file's), exactly as a standalone run of its loss would.
PhaseNetworks phase_networks(const RecipeContext& ctx, const Phase& phase) {
  const TrainingRequest& req = ctx.req;
  PhaseNetworks n;
  torch::manual_seed(req.seed);
  if (ctx.plan.frozen_teacher) {
    n.teacher = load_model_file(req.teacher_model);
    n.teacher.model->eval();
  }
  n.architecture = req.model;
  if (!phase.init.empty()) {
    LoadedModel init = load_model_file(phase.init);
    n.model = init.model;
    n.architecture = init.metadata.config;
  } else {
    torch::manual_seed(req.seed);  // loading the teacher drew from the generator: initialise from the seed alone
    n.model = InteractionPredictor(req.model);
    if (ctx.plan.frozen_teacher) {
      copy_normalisation(n.teacher.model, n.model);
      initialise_student(req, n.teacher, n.model);
    } else {
      fit_normalisation(n.model, ctx.train_records);
    }
  }
  if (phase.loss == PhaseLoss::kHint && n.architecture.model_dim != n.teacher.metadata.config.model_dim) {
    throw InputError("hint stage: the student's h0 (model_dim " + std::to_string(n.architecture.model_dim) +
                     ") must match the teacher's (model_dim " + std::to_string(n.teacher.metadata.config.model_dim) +
                     " in '" + req.teacher_model.string() + "')");
  }
  return n;
}

/// Step 4 of a phase: the best weights, the validation covariance and the model file with its provenance.
void write_phase_model(const RecipeContext& ctx, const Phase& phase, PhaseNetworks& n, const PhaseState& s,
                       bool with_branches, const TrainingReport& report) {
  const TrainingRequest& req = ctx.req;
  const TrainingConfig& tc = req.training;
  restore(n.model, s.best_state);
  ModelMetadata meta;
  meta.config = n.architecture;
  meta.step_covariance = validation_covariance(n.model, ctx.validation_records);
  meta.training_json = json{{"recipe", to_string(req.recipe)},
                            {"stage", phase_name(phase.loss)},
                            {"seed", req.seed},
                            {"data", ctx.data.source},
                            {"teacher", req.teacher_model.string()},
                            {"init", phase.init.string()},
                            {"student_init", tc.student_init},
                            {"branch_data", tc.branch_data},
                            {"branch_samples", with_branches ? ctx.branch_records.size(0) : 0},
                            {"train_episodes", ctx.split.train.size()},
                            {"validation_episodes", ctx.split.validation.size()},
                            {"train_samples", report.train_samples},
                            {"validation_samples", report.validation_samples},
                            {"epochs_run", report.epochs_run},
                            {"best_epoch", report.best_epoch},
                            {"validation_ade_m", report.best_validation_ade_m},
                            {"validation_fde_m", report.best_validation_fde_m},
                            {"batch_size", tc.batch_size},
                            {"learning_rate", tc.learning_rate},
                            {"lr_decay_per_epoch", tc.lr_decay_per_epoch},
                            {"run_key", json::parse(ctx.run_key)}}
                           .dump();
  save_model_file(phase.out, n.model, meta);
}

/// After an epoch: validation (ADE; hint: the hint loss as the criterion), best weights, early stopping,
/// learning-rate schedule; returns the progress line's content.
EpochProgress finish_epoch(const RecipeContext& ctx, std::size_t phase_index, PhaseNetworks& n,
                           torch::optim::Adam& optimiser, PhaseState& s, int epoch, double train_loss) {
  const TrainingConfig& tc = ctx.req.training;
  const Phase& phase = ctx.plan.phases[phase_index];
  InteractionPredictor* teacher_net = ctx.plan.frozen_teacher ? &n.teacher.model : nullptr;
  const Evaluation ev = evaluate(n.model, ctx.validation_records, 256);
  const double validation_loss = ctx.plan.frozen_teacher
                                     ? mean_phase_loss(phase.loss, n.model, teacher_net, ctx.validation_records, tc)
                                     : torch::smooth_l1_loss(ev.errors, torch::zeros_like(ev.errors)).item<double>();
  const double criterion = phase.loss == PhaseLoss::kHint ? validation_loss : ev.ade_m;
  EpochProgress progress;
  progress.phase = phase_name(phase.loss);
  progress.phase_index = static_cast<int>(phase_index) + 1;
  progress.phase_count = static_cast<int>(ctx.plan.phases.size());
  progress.epoch = epoch;
  progress.max_epochs = tc.epochs;
  progress.train_loss = train_loss;
  progress.validation_loss = validation_loss;
  progress.validation_ade_m = ev.ade_m;
  progress.validation_fde_m = ev.fde_m;
  progress.learning_rate = s.learning_rate;
  if (epoch == 1) s.first_train_loss = train_loss;
  s.last_train_loss = train_loss;
  s.epoch = epoch;
  if (std::isfinite(criterion) && (!s.best_criterion || criterion < *s.best_criterion)) {
    s.best_criterion = criterion;
    s.best_ade_m = ev.ade_m;
    s.best_fde_m = ev.fde_m;
    s.best_epoch = epoch;
    s.best_state = snapshot(n.model);
    s.epochs_without_improvement = 0;
    progress.improved = true;
  } else {
    ++s.epochs_without_improvement;
  }
  if (s.epochs_without_improvement >= tc.early_stopping_patience) {
    s.stopped_early = true;
  } else {
    s.learning_rate *= tc.lr_decay_per_epoch;
    set_learning_rate(optimiser, s.learning_rate);
  }
  return progress;
}

/// The what-if difference loss (TrainingConfig::branch_difference_weight) on branch_difference_scenes scenes
/// drawn from ctx.branch_scenes with `rng`: SmoothL1 between the predicted and the true responses, each minus
/// its scene's mean over the scene's plans.
torch::Tensor branch_difference_loss(const RecipeContext& ctx, InteractionPredictor& model, std::mt19937_64& rng) {
  const int scenes = ctx.req.training.branch_difference_scenes;
  std::vector<std::int64_t> rows;
  std::vector<std::int64_t> group;
  for (int g = 0; g < scenes; ++g) {
    const auto& [first, count] = ctx.branch_scenes[rng() % ctx.branch_scenes.size()];
    for (std::int64_t r = 0; r < count; ++r) {
      rows.push_back(first + r);
      group.push_back(g);
    }
  }
  const Batch b = batch_from_records(ctx.branch_records.index_select(0, torch::tensor(rows, torch::kInt64)));
  return scene_centred_loss(model->forward(b), b.target_future, torch::tensor(group, torch::kInt64), scenes);
}

/// One epoch's pass over the phase's training records in the order the state's generator shuffles them;
/// the mean batch loss (the what-if difference loss included when it is on), or nothing when a stop was
/// requested (the pass is abandoned).
std::optional<double> train_pass(const RecipeContext& ctx, const Phase& phase, PhaseNetworks& n,
                                 torch::optim::Adam& optimiser, PhaseState& s, const torch::Tensor& records) {
  const TrainingRequest& req = ctx.req;
  const TrainingConfig& tc = req.training;
  InteractionPredictor* teacher_net = ctx.plan.frozen_teacher ? &n.teacher.model : nullptr;
  const bool with_difference =
      tc.branch_difference_weight > 0.0 && phase.loss != PhaseLoss::kHint && !ctx.branch_scenes.empty();
  for (std::size_t i = s.order.size(); i > 1; --i) {
    std::swap(s.order[i - 1], s.order[s.rng() % i]);
  }
  n.model->train();
  double loss_sum = 0.0;
  std::int64_t batches = 0;
  for (std::size_t first = 0; first < s.order.size(); first += static_cast<std::size_t>(tc.batch_size)) {
    if (req.stop_requested && req.stop_requested()) {
      return std::nullopt;
    }
    const auto count = std::min<std::size_t>(static_cast<std::size_t>(tc.batch_size), s.order.size() - first);
    const torch::Tensor rows =
        torch::from_blob(s.order.data() + first, {static_cast<std::int64_t>(count)}, torch::kInt64);
    const Batch b = batch_from_records(records.index_select(0, rows));
    optimiser.zero_grad();
    auto loss = phase_loss(phase.loss, n.model, teacher_net, b, tc);
    if (with_difference) loss = loss + tc.branch_difference_weight * branch_difference_loss(ctx, n.model, s.rng);
    loss.backward();
    if (tc.grad_clip_norm > 0.0) torch::nn::utils::clip_grad_norm_(n.model->parameters(), tc.grad_clip_norm);
    optimiser.step();
    loss_sum += loss.item<double>();
    ++batches;
  }
  return loss_sum / static_cast<double>(std::max<std::int64_t>(batches, 1));
}

/// One phase: set up its networks (phase_networks), restore the checkpoint if resuming, train epoch by epoch
/// with a checkpoint after each, then write the best weights (write_phase_model).
TrainingReport run_phase(const RecipeContext& ctx, std::size_t phase_index) {
  const TrainingRequest& req = ctx.req;
  const TrainingConfig& tc = req.training;
  const Phase& phase = ctx.plan.phases[phase_index];
  const auto t_start = Clock::now();
  const std::string label = std::string(phase_name(phase.loss)) + " " + std::to_string(phase_index + 1) + "/" +
                            std::to_string(ctx.plan.phases.size());

  // 1. Teacher, network (fresh or from the init file), normalisation, optimiser.
  PhaseNetworks n = phase_networks(ctx, phase);
  InteractionPredictor& model = n.model;
  // The branch records join the training split of every phase that fits the data (not the hint stage).
  const bool with_branches = phase.loss != PhaseLoss::kHint && ctx.branch_records.size(0) > 0;
  const torch::Tensor phase_records =
      with_branches ? torch::cat({ctx.train_records, ctx.branch_records}, 0) : ctx.train_records;
  const std::int64_t phase_samples = phase_records.size(0);
  torch::optim::Adam optimiser(phase.loss == PhaseLoss::kHint ? encoder_parameters(model) : model->parameters(),
                               torch::optim::AdamOptions(tc.learning_rate).weight_decay(tc.weight_decay));

  // 2. Fresh state, or the checkpoint's.
  PhaseState s;
  s.learning_rate = tc.learning_rate;
  s.rng.seed(req.seed ^ 0x9e3779b97f4a7c15ULL);
  s.order.resize(static_cast<std::size_t>(phase_samples));
  for (std::size_t i = 0; i < s.order.size(); ++i) s.order[i] = static_cast<std::int64_t>(i);
  s.best_state = snapshot(model);
  const fs::path checkpoint = checkpoint_path(phase.out);
  const std::string init_checksum = file_checksum(phase.init);
  int resumed_after = 0;
  if (req.resume && fs::exists(checkpoint)) {
    if (load_checkpoint(checkpoint, ctx.run_key, label, init_checksum, model, optimiser, s) ==
        CheckpointLoad::kRestored) {
      resumed_after = s.epoch;
      set_learning_rate(optimiser, s.learning_rate);
    }
  }
  if (req.on_phase_start) {
    const bool from_teacher = phase.init.empty() && ctx.plan.frozen_teacher && tc.student_init != "random";
    req.on_phase_start({phase_name(phase.loss), static_cast<int>(phase_index) + 1, resumed_after,
                        parameters_fingerprint(model), from_teacher ? req.teacher_model : phase.init});
  }

  TrainingReport report;
  report.train_samples = phase_samples;
  report.validation_samples = ctx.validation_records.size(0);
  report.checkpoint = checkpoint;
  double step_time_s = 0.0;
  std::int64_t stepped_samples = 0;
  const auto fill_report = [&] {
    report.epochs_run = s.epoch;
    report.best_epoch = s.best_epoch;
    report.best_validation_ade_m = s.best_ade_m;
    report.best_validation_fde_m = s.best_fde_m;
    report.first_train_loss = s.first_train_loss;
    report.last_train_loss = s.last_train_loss;
    report.samples_per_s = static_cast<double>(stepped_samples) / std::max(step_time_s, 1e-9);
    report.wall_time_s = seconds_since(t_start);
  };

  // 3. Epochs: a shuffled pass over the training split, then validation, schedule and checkpoint.
  while (!s.stopped_early && s.epoch < tc.epochs) {
    const int epoch = s.epoch + 1;
    const auto t_epoch = Clock::now();
    const auto t_steps = Clock::now();
    const std::optional<double> train_loss = train_pass(ctx, phase, n, optimiser, s, phase_records);
    if (!train_loss) {
      fill_report();
      report.interrupted = true;
      return report;  // the epoch is abandoned; the checkpoint holds the previous one
    }
    step_time_s += seconds_since(t_steps);
    stepped_samples += phase_samples;
    EpochProgress progress = finish_epoch(ctx, phase_index, n, optimiser, s, epoch, *train_loss);
    progress.samples_per_s = static_cast<double>(stepped_samples) / std::max(step_time_s, 1e-9);
    progress.eta_s = seconds_since(t_epoch) * (tc.epochs - epoch);
    save_checkpoint(checkpoint, ctx.run_key, label, init_checksum, model, optimiser, s);
    if (req.on_epoch) req.on_epoch(progress);
  }

  // 4. Best weights, validation covariance, model file with its provenance.
  fill_report();
  write_phase_model(ctx, phase, n, s, with_branches, report);
  return report;
}

/// Flattens nested objects into dotted keys.
void flatten(const json& j, const std::string& prefix, std::map<std::string, json>& out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      flatten(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), out);
    }
  } else {
    out[prefix] = j;
  }
}

}  // namespace

namespace {

/// The data sets of training.branch_data: an `iaplan counterfactual` run directory's branches/, or the
/// directory itself. Throws InputError naming the key and the directory when one cannot be read.
std::vector<Dataset> read_branch_data(const TrainingConfig& tc) {
  std::vector<Dataset> out;
  for (const std::string& dir : tc.branch_data) {
    const fs::path branches = fs::path(dir) / "branches";
    try {
      out.push_back(read_dataset(fs::exists(branches / "meta.json") ? branches : fs::path(dir)));
    } catch (const InputError& e) {
      throw InputError("training.branch_data '" + dir + "': " + e.what());
    }
  }
  return out;
}

/// All branch records as one (N, 432) tensor; (0, 432) without branch data.
torch::Tensor branch_records_tensor(const std::vector<Dataset>& sets) {
  std::vector<torch::Tensor> parts;
  for (const Dataset& d : sets) {
    if (d.samples() > 0) parts.push_back(records_tensor(d));
  }
  return parts.empty() ? torch::zeros({0, layout::kRecordFloats}) : torch::cat(parts, 0);
}

/// The scenes (episodes) of the branch data sets as (first row, count) in branch_records_tensor's rows, those
/// with at least two records (a driven motion and one branch, or more).
std::vector<std::pair<std::int64_t, std::int64_t>> branch_scenes(const std::vector<Dataset>& sets) {
  std::vector<std::pair<std::int64_t, std::int64_t>> out;
  std::int64_t offset = 0;
  for (const Dataset& d : sets) {
    for (const DatasetEpisode& e : d.episodes) {
      if (e.samples >= 2) out.emplace_back(offset + e.first_sample, e.samples);
    }
    offset += d.samples();
  }
  return out;
}

/// training_run_key with the branch data sets already read.
std::string run_key_of(const Dataset& data, const TrainingRequest& req, const std::vector<Dataset>& branches) {
  const RecipePlan plan = plan_recipe(req, "model.pt");
  json key{{"recipe", to_string(req.recipe)},
           {"seed", req.seed},
           {"data_checksum", dataset_checksum(data)},
           {"data_samples", data.samples()},
           {"data_episodes", data.episodes.size()},
           {"teacher_checksum", file_checksum(req.teacher_model)},
           {"init_checksum", file_checksum(req.init_model)},
           {"training", training_settings(req.training)}};
  // The architecture comes from the init file when there is one (its checksum covers it).
  if (plan.phases.front().init.empty()) key["predictor"] = json::parse(to_json(req.model));
  if (!branches.empty()) {  // contents, not paths: only when set, so older run keys stay valid
    json sets = json::array();
    for (const Dataset& d : branches) sets.push_back({{"checksum", dataset_checksum(d)}, {"samples", d.samples()}});
    key["branch_data"] = sets;
  }
  return key.dump();
}

}  // namespace

std::string training_run_key(const Dataset& data, const TrainingRequest& request) {
  const TrainingRequest req = effective_request(request);
  return run_key_of(data, req, read_branch_data(req.training));
}

std::vector<std::string> run_key_differences(const std::string& stored, const std::string& current,
                                             bool ignore_epochs) {
  std::map<std::string, json> a, b;
  try {
    // The architecture is compared as the model loader reads it: keys added since a key was written take
    // their defaults for old files (e.g. predictor.step_offset "mean").
    const auto normalised = [](json key) {
      if (key.contains("predictor")) {
        key["predictor"] = json::parse(to_json(predictor_config_from_json(key["predictor"].dump(), "run key")));
      }
      return key;
    };
    flatten(normalised(json::parse(stored)), "", a);
    flatten(normalised(json::parse(current)), "", b);
  } catch (const json::exception& e) {
    return {std::string("run key is not valid JSON: ") + e.what()};
  } catch (const InputError& e) {
    return {std::string("run key: ") + e.what()};
  }
  std::vector<std::string> out;
  for (const auto& [key, value] : b) {
    if (ignore_epochs && key == "training.epochs") continue;
    const auto it = a.find(key);
    if (it == a.end()) {
      out.push_back(key + ": (missing) vs " + value.dump());
    } else if (it->second != value) {
      out.push_back(key + ": " + it->second.dump() + " vs " + value.dump());
    }
  }
  for (const auto& [key, value] : a) {
    if (!b.count(key)) out.push_back(key + ": " + value.dump() + " vs (missing)");
  }
  return out;
}

TrainingReport train_model(const Dataset& data, const TrainingRequest& request, const fs::path& out) {
  const TrainingRequest req = effective_request(request);
  const TrainingConfig& tc = req.training;
  set_compute_threads(tc.threads);
  const RecipePlan plan = plan_recipe(req, out);

  // 1. Split by episode group (never by window) and build tensors.
  const EpisodeSplit split = split_episode_groups(data, plan.validation_fraction, req.seed);
  const Dataset train = select_episodes(data, split.train);
  const Dataset validation = select_episodes(data, split.validation);
  if (train.samples() == 0 || validation.samples() == 0) {
    throw InputError("dataset '" + data.source + "': cannot split " + std::to_string(data.episodes.size()) +
                     " episodes into non-empty training and validation sets (" + std::to_string(train.samples()) +
                     " / " + std::to_string(validation.samples()) + " samples)");
  }
  const torch::Tensor train_records = records_tensor(train);
  const torch::Tensor validation_records = records_tensor(validation);
  const std::vector<Dataset> branches = read_branch_data(tc);
  const torch::Tensor branch_records = branch_records_tensor(branches);
  const std::vector<std::pair<std::int64_t, std::int64_t>> scenes = branch_scenes(branches);
  if (tc.branch_difference_weight > 0.0 && scenes.empty()) {
    throw InputError("training.branch_difference_weight " + std::to_string(tc.branch_difference_weight) +
                     ": training.branch_data holds no scene with two or more branches");
  }
  const RecipeContext ctx{req,
                          data,
                          plan,
                          split,
                          train_records,
                          validation_records,
                          branch_records,
                          scenes,
                          run_key_of(data, req, branches)};

  // 2. The recipe's phases in order; a phase that is interrupted ends the run.
  TrainingReport report;
  for (std::size_t i = 0; i < plan.phases.size(); ++i) {
    report = run_phase(ctx, i);
    if (report.interrupted) break;
  }
  return report;
}

}  // namespace iaplan::predict
