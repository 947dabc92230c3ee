// The training loop: it learns (a tiny set is overfitted), it is deterministic for a seed, and it writes a
// loadable model with its provenance.
#include "predict/model.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/predict/evaluation.hpp"
#include "iaplan/predict/training.hpp"
#include "iaplan/predict/transformer_predictor.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>

namespace fs = std::filesystem;
using namespace iaplan;
using namespace iaplan::predict;

namespace {

PredictorConfig small_config() {
  PredictorConfig c;
  c.model_dim = 16;
  c.attention_heads = 2;
  c.feedforward_dim = 32;
  c.decoder_hidden = 32;
  c.head_hidden = 32;
  c.gate_hidden = 8;
  c.dropout = 0.0;
  return c;
}

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("iaplan_test_training_" + std::to_string(::getpid()) + "_" + name);
}

// A trained model file with the checkpoints and hint model training leaves next to it.
void remove_run(const fs::path& out) {
  for (const auto& p : {out, checkpoint_path(out), hint_model_path(out), checkpoint_path(hint_model_path(out))}) {
    fs::remove(p);
  }
}

Dataset tiny_data(int episodes, int stride) {
  SyntheticOptions opt;
  opt.episodes = episodes;
  opt.window_stride = stride;
  opt.duration_s = 12.0;
  return make_synthetic_dataset(opt);
}

}  // namespace

TEST(Training, OverfitsATinyDataset) {
  const Dataset data = tiny_data(3, 6);
  TrainingRequest req;
  req.model = small_config();
  req.training.epochs = 300;
  req.training.batch_size = 8;
  req.training.learning_rate = 3e-3;
  req.training.lr_decay_per_epoch = 0.99;
  req.training.early_stopping_patience = 100000;
  req.training.validation_fraction = 0.34;
  req.seed = 3;
  const fs::path out = temp_file("overfit.pt");
  const TrainingReport report = train_model(data, req, out);
  EXPECT_EQ(report.epochs_run, 300);
  EXPECT_GT(report.first_train_loss, 0.0);
  EXPECT_LT(report.last_train_loss, report.first_train_loss / 100.0)
      << "first " << report.first_train_loss << " last " << report.last_train_loss;
  remove_run(out);
}

TEST(Training, SameSeedSameModelDifferentSeedDifferentModel) {
  const Dataset data = tiny_data(4, 4);
  TrainingRequest req;
  req.model = small_config();
  req.model.dropout = 0.1;  // dropout must be seeded too
  req.training.epochs = 2;
  req.training.batch_size = 8;
  int epochs_seen = 0;
  req.on_epoch = [&](const EpochProgress& p) {
    ++epochs_seen;
    EXPECT_EQ(p.max_epochs, 2);
    EXPECT_GT(p.samples_per_s, 0.0);
    EXPECT_GT(p.validation_ade_m, 0.0);
  };
  const fs::path a = temp_file("a.pt"), b = temp_file("b.pt"), c = temp_file("c.pt");
  req.seed = 9;
  train_model(data, req, a);
  train_model(data, req, b);
  req.seed = 10;
  train_model(data, req, c);
  EXPECT_EQ(epochs_seen, 6);
  const LoadedModel ma = load_model_file(a), mb = load_model_file(b), mc = load_model_file(c);
  const auto pa = ma.model->parameters(), pb = mb.model->parameters(), pc = mc.model->parameters();
  bool any_different = false;
  for (std::size_t i = 0; i < pa.size(); ++i) {
    EXPECT_TRUE(torch::equal(pa[i], pb[i])) << "parameter " << i;
    any_different |= !torch::equal(pa[i], pc[i]);
  }
  EXPECT_TRUE(any_different);
  auto qa = TransformerPredictor::load(a), qb = TransformerPredictor::load(b);
  const auto ra = qa->predict_records(data, 0, 10), rb = qb->predict_records(data, 0, 10);
  ASSERT_TRUE(ra.ok() && rb.ok());
  for (int i = 0; i < 10; ++i) EXPECT_EQ(ra.hdv[i][24].s_m, rb.hdv[i][24].s_m);

  const auto provenance = nlohmann::json::parse(qa->training_json());
  EXPECT_EQ(provenance["stage"], "teacher");
  EXPECT_EQ(provenance["seed"], 9);
  EXPECT_EQ(provenance["validation_episodes"], 1);
  // Per-step covariance from the validation errors: positive variances growing over the horizon.
  const auto& cov = qa->validation_covariance();
  ASSERT_EQ(cov.size(), static_cast<std::size_t>(kHorizonPoints));
  EXPECT_GT(cov[0].ss, 0.0);
  EXPECT_GT(cov[24].ss, cov[0].ss);
  for (const auto& p : {a, b, c}) remove_run(p);
}

TEST(Training, NoPlanInputIsStoredInTheModel) {
  const Dataset data = tiny_data(3, 6);
  TrainingRequest req;
  req.model = small_config();
  req.model.plan_input = false;
  req.training.epochs = 1;
  const fs::path out = temp_file("noplan.pt");
  train_model(data, req, out);
  auto predictor = TransformerPredictor::load(out);
  EXPECT_FALSE(predictor->config().plan_input);
  remove_run(out);
}

TEST(Training, UnsplittableDataIsAnInputError) {
  const Dataset data = tiny_data(1, 6);
  TrainingRequest req;
  req.model = small_config();
  EXPECT_THROW(train_model(data, req, temp_file("never.pt")), InputError);
  EXPECT_THROW(parse_training_recipe("distil"), InputError);
  EXPECT_EQ(parse_training_recipe("hint"), TrainingRecipe::kHint);
  EXPECT_EQ(parse_training_recipe("teacher"), TrainingRecipe::kTeacher);
  EXPECT_EQ(parse_training_recipe("student"), TrainingRecipe::kStudent);
  EXPECT_EQ(parse_training_recipe("finetune"), TrainingRecipe::kFinetune);
}

TEST(Training, BoundedTeacherLossFollowsEquation3) {
  // Sample 0: student MSE 1, teacher MSE 0.25 → active. Sample 1: student 0.25, teacher 1 → inactive unless
  // the margin lifts it above the teacher's.
  auto truth = torch::zeros({2, kHorizonPoints, 2});
  auto student = torch::cat({torch::full({1, kHorizonPoints, 2}, 1.0f), torch::full({1, kHorizonPoints, 2}, 0.5f)});
  auto teacher = torch::cat({torch::full({1, kHorizonPoints, 2}, 0.5f), torch::full({1, kHorizonPoints, 2}, 1.0f)});
  EXPECT_NEAR(bounded_teacher_loss(student, teacher, truth, 0.0).item<double>(), 0.5, 1e-6);
  EXPECT_NEAR(bounded_teacher_loss(student, teacher, truth, 1.0).item<double>(), (1.0 + 0.25) / 2, 1e-6);
}

TEST(Training, BoundedTeacherLossIsZeroOnlyWhenTheStudentWinsByTheMargin) {
  // One sample: student error 0.5 per coordinate (e_S = 0.25 m²), teacher 1.0 (e_T = 1 m²).
  auto truth = torch::zeros({1, kHorizonPoints, 2});
  auto student = torch::full({1, kHorizonPoints, 2}, 0.5f).requires_grad_(true);
  auto teacher = torch::full({1, kHorizonPoints, 2}, 1.0f).requires_grad_(true);
  // e_S + n = 0.25 + 0.5 < 1: the student beats the teacher by more than the margin → no teacher loss.
  EXPECT_EQ(bounded_teacher_loss(student, teacher, truth, 0.5).item<double>(), 0.0);
  // e_S + n = 1 is not > e_T = 1 (Eq. 3 is strict) → still 0.
  EXPECT_EQ(bounded_teacher_loss(student, teacher, truth, 0.75).item<double>(), 0.0);
  // e_S + n = 1.05 > 1 → the L2 term e_S = 0.25, the same as the plain mean squared error.
  auto active = bounded_teacher_loss(student, teacher, truth, 0.8);
  EXPECT_NEAR(active.item<double>(), 0.25, 1e-7);
  EXPECT_NEAR(active.item<double>(), (student - truth).pow(2).mean().item<double>(), 1e-7);
  // Gradient of e_S = mean((s − r)²) over 50 values: 2 · 0.5 / 50 per element; none reaches the teacher.
  active.backward();
  EXPECT_NEAR(student.grad()[0][7][1].item<double>(), 2.0 * 0.5 / 50.0, 1e-7);
  EXPECT_FALSE(teacher.grad().defined());
}

TEST(Training, DistillationLossIsSmoothL1PlusBoundedTeacherTerm) {
  auto truth = torch::zeros({1, kHorizonPoints, 2});
  auto teacher = torch::full({1, kHorizonPoints, 2}, 0.5f);  // e_T = 0.25 m²
  // Student error 1 m everywhere: SmoothL1 (β = 1) = |x| − 0.5 = 0.5; e_S = 1 > e_T → + 0.4 · 1.
  auto student = torch::full({1, kHorizonPoints, 2}, 1.0f);
  EXPECT_NEAR(distillation_loss(student, teacher, truth, 0.4, 0.0).item<double>(), 0.5 + 0.4 * 1.0, 1e-6);
  // Student error 0.2 m: SmoothL1 = 0.5 · 0.04 = 0.02; e_S = 0.04 + 0 < 0.25 → the teacher term is off.
  student = torch::full({1, kHorizonPoints, 2}, 0.2f);
  EXPECT_NEAR(distillation_loss(student, teacher, truth, 0.4, 0.0).item<double>(), 0.02, 1e-6);
  // With a margin of 0.3 m² the same student is within the margin of the teacher → 0.02 + 0.4 · 0.04.
  EXPECT_NEAR(distillation_loss(student, teacher, truth, 0.4, 0.3).item<double>(), 0.02 + 0.4 * 0.04, 1e-6);
}

TEST(Training, HintLossIsHalfTheSquaredH0DistanceAveragedOverTheBatch) {
  // Sample 0: h0_S − h0_T = (−1, −2) → ½ · 5 = 2.5; sample 1: (3, 4) → ½ · 25 = 12.5; mean 7.5.
  const auto teacher = torch::tensor({{1.0f, 2.0f}, {0.0f, 0.0f}});
  auto student = torch::tensor({{0.0f, 0.0f}, {3.0f, 4.0f}}).requires_grad_(true);
  auto loss = hint_loss(student, teacher);
  EXPECT_NEAR(loss.item<double>(), 7.5, 1e-6);
  loss.backward();  // d/dh0_S = (h0_S − h0_T) / batch
  EXPECT_NEAR(student.grad()[1][1].item<double>(), 4.0 / 2.0, 1e-6);
  EXPECT_NEAR(student.grad()[0][0].item<double>(), -1.0 / 2.0, 1e-6);
}

TEST(Training, HintThenDistillTrainTheStudent) {
  const Dataset data = tiny_data(5, 4);
  const fs::path teacher = temp_file("teacher.pt"), hint = temp_file("hint.pt"), distill = temp_file("distill.pt");
  TrainingRequest t;
  t.model = small_config();
  t.training.epochs = 3;
  t.seed = 1;
  train_model(data, t, teacher);

  // (b) Hint: only the encoder learns, towards the teacher's h0; the decoder keeps its initial weights.
  TrainingRequest h;
  h.recipe = TrainingRecipe::kHint;
  h.model = small_config();
  h.model.feedforward_dim = 16;  // same family, smaller FFN; h0 size must match
  h.teacher_model = teacher;
  h.training.epochs = 25;
  h.training.learning_rate = 3e-3;
  h.training.early_stopping_patience = 1000;
  h.training.student_validation_fraction = 0.2;
  h.seed = 2;
  std::vector<double> losses;
  h.on_epoch = [&](const EpochProgress& p) { losses.push_back(p.train_loss); };
  train_model(data, h, hint);
  ASSERT_EQ(losses.size(), 25u);
  EXPECT_LT(losses.back(), losses.front() / 5.0) << losses.front() << " -> " << losses.back();
  torch::manual_seed(2);
  InteractionPredictor fresh(h.model);
  LoadedModel student = load_model_file(hint), frozen = load_model_file(teacher);
  auto fresh_params = fresh->named_parameters(), student_params = student.model->named_parameters();
  EXPECT_TRUE(torch::equal(fresh_params["gru.weight_hh"], student_params["gru.weight_hh"]));
  EXPECT_TRUE(torch::equal(fresh_params["head.0.weight"], student_params["head.0.weight"]));
  EXPECT_FALSE(torch::equal(fresh_params["v2r1.ff1.weight"], student_params["v2r1.ff1.weight"]));
  EXPECT_TRUE(torch::equal(student.model->named_buffers()["pos_scale"], frozen.model->named_buffers()["pos_scale"]));
  EXPECT_EQ(nlohmann::json::parse(student.metadata.training_json)["stage"], "hint");
  // L_gui over the whole data set: the fresh student (its initialisation, with the teacher's normalisation)
  // against the trained one.
  {
    torch::NoGradGuard no_grad;
    copy_normalisation(frozen.model, fresh);
    for (auto* m : {&fresh, &student.model, &frozen.model}) (*m)->eval();
    const Batch all = batch_from_records(records_tensor(data));
    const auto h0_teacher = frozen.model->encode(all).h0;
    const double before = hint_loss(fresh->encode(all).h0, h0_teacher).item<double>();
    const double after = hint_loss(student.model->encode(all).h0, h0_teacher).item<double>();
    EXPECT_LT(after, before / 5.0) << before << " -> " << after;
  }

  // (c) Distillation of the whole student from the hint-stage weights.
  TrainingRequest d;
  d.recipe = TrainingRecipe::kDistill;
  d.teacher_model = teacher;
  d.init_model = hint;
  d.training.epochs = 6;
  d.training.early_stopping_patience = 1000;
  d.seed = 3;
  const TrainingReport r = train_model(data, d, distill);
  EXPECT_LT(r.last_train_loss, r.first_train_loss);
  const LoadedModel distilled = load_model_file(distill);
  EXPECT_EQ(distilled.metadata.config, h.model);  // architecture from --init
  EXPECT_EQ(nlohmann::json::parse(distilled.metadata.training_json)["teacher"], teacher.string());
  for (const auto& p : {teacher, hint, distill}) remove_run(p);
}

TEST(Training, StudentStagesNeedAUsableTeacher) {
  const Dataset data = tiny_data(4, 6);
  TrainingRequest h;
  h.recipe = TrainingRecipe::kHint;
  h.model = small_config();
  h.training.epochs = 1;
  EXPECT_THROW(train_model(data, h, temp_file("x.pt")), InputError);
  const fs::path teacher = temp_file("t.pt");
  TrainingRequest t;
  t.model = small_config();
  t.training.epochs = 1;
  train_model(data, t, teacher);
  h.teacher_model = teacher;
  h.model.model_dim = 8;
  try {
    train_model(data, h, temp_file("x.pt"));
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("model_dim 8"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("model_dim 16"), std::string::npos) << e.what();
  }
  h.teacher_model = temp_file("missing.pt");
  EXPECT_THROW(train_model(data, h, temp_file("x.pt")), InputError);
  remove_run(teacher);
}

namespace {

/// Trains a small teacher on `data` (3 epochs) and returns its file.
fs::path train_teacher(const Dataset& data, const std::string& name) {
  const fs::path teacher = temp_file(name);
  TrainingRequest t;
  t.model = small_config();
  t.training.epochs = 3;
  t.seed = 1;
  train_model(data, t, teacher);
  return teacher;
}

std::string fingerprint_of(const fs::path& model_file) {
  LoadedModel m = load_model_file(model_file);
  return parameters_fingerprint(m.model);
}

}  // namespace

TEST(Training, StudentRecipeDistilsFromTheHintStageWeights) {
  const Dataset data = tiny_data(5, 4);
  const fs::path teacher = train_teacher(data, "s_teacher.pt"), out = temp_file("student.pt");
  TrainingRequest req;
  req.recipe = TrainingRecipe::kStudent;
  req.model = small_config();
  req.teacher_model = teacher;
  req.training.epochs = 3;
  req.seed = 4;
  std::vector<PhaseStart> starts;
  std::vector<std::string> phases_per_epoch;
  req.on_phase_start = [&](const PhaseStart& p) { starts.push_back(p); };
  req.on_epoch = [&](const EpochProgress& p) { phases_per_epoch.push_back(p.phase); };
  train_model(data, req, out);
  ASSERT_EQ(starts.size(), 2u);
  EXPECT_EQ(starts[0].phase, "hint");
  EXPECT_TRUE(starts[0].init_model.empty());  // random initialisation (Algorithm 1)
  EXPECT_EQ(starts[1].phase, "distill");
  EXPECT_EQ(starts[1].init_model, hint_model_path(out));
  // The distillation's weights at its start are the hint stage's result, not a new initialisation.
  EXPECT_EQ(starts[1].parameters_fingerprint, fingerprint_of(hint_model_path(out)));
  EXPECT_NE(starts[1].parameters_fingerprint, starts[0].parameters_fingerprint);
  EXPECT_EQ(phases_per_epoch, (std::vector<std::string>{"hint", "hint", "hint", "distill", "distill", "distill"}));
  const auto provenance = nlohmann::json::parse(load_model_file(out).metadata.training_json);
  EXPECT_EQ(provenance["recipe"], "student");
  EXPECT_EQ(provenance["stage"], "distill");
  remove_run(out);
  remove_run(teacher);
}

TEST(Training, BaselineRecipesStartWhereThePaperSays) {
  const Dataset data = tiny_data(5, 6);
  const fs::path teacher = train_teacher(data, "b_teacher.pt"), out = temp_file("baseline.pt");
  std::vector<PhaseStart> starts;
  TrainingRequest req;
  req.model = small_config();
  req.training.epochs = 1;
  req.seed = 6;
  req.on_phase_start = [&](const PhaseStart& p) { starts.push_back(p); };
  // Fine-tuning starts from the teacher's weights.
  req.recipe = TrainingRecipe::kFinetune;
  req.teacher_model = teacher;
  train_model(data, req, out);
  ASSERT_EQ(starts.size(), 1u);
  EXPECT_EQ(starts[0].parameters_fingerprint, fingerprint_of(teacher));
  // HAI and CTF start from the seeded random initialisation (the same network for the same seed).
  torch::manual_seed(6);
  InteractionPredictor fresh(small_config());
  req.recipe = TrainingRecipe::kCtf;
  train_model(data, req, out);
  EXPECT_EQ(starts[1].parameters_fingerprint, parameters_fingerprint(fresh));
  req.recipe = TrainingRecipe::kHai;
  req.teacher_model.clear();
  train_model(data, req, out);
  EXPECT_EQ(starts[2].parameters_fingerprint, parameters_fingerprint(fresh));
  EXPECT_EQ(nlohmann::json::parse(load_model_file(out).metadata.training_json)["recipe"], "hai");
  remove_run(out);
  remove_run(teacher);
}

TEST(Training, RecipesRefuseMissingOrUnusedModels) {
  const Dataset data = tiny_data(4, 6);
  const auto message = [&](TrainingRecipe recipe, const fs::path& teacher, const fs::path& init) {
    TrainingRequest req;
    req.recipe = recipe;
    req.model = small_config();
    req.training.epochs = 1;
    req.teacher_model = teacher;
    req.init_model = init;
    try {
      train_model(data, req, temp_file("never.pt"));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  for (auto recipe : {TrainingRecipe::kStudent, TrainingRecipe::kCtf, TrainingRecipe::kFinetune}) {
    EXPECT_NE(message(recipe, {}, {}).find("needs a teacher model (--teacher)"), std::string::npos)
        << to_string(recipe);
  }
  EXPECT_NE(message(TrainingRecipe::kStudent, "t.pt", "i.pt").find("does not take --init"), std::string::npos);
  EXPECT_NE(message(TrainingRecipe::kHai, "t.pt", {}).find("--teacher is not used"), std::string::npos);
}

namespace {

TrainingRequest resumable_request(TrainingRecipe recipe, const fs::path& teacher) {
  TrainingRequest req;
  req.recipe = recipe;
  req.model = small_config();
  req.model.dropout = 0.1;  // the torch generator must be restored too
  req.teacher_model = teacher;
  req.training.epochs = 4;
  req.training.batch_size = 8;
  req.training.early_stopping_patience = 100;
  req.seed = 5;
  return req;
}

}  // namespace

TEST(Training, ResumingFromACheckpointReachesTheUninterruptedWeights) {
  const Dataset data = tiny_data(5, 4);
  const fs::path full = temp_file("full.pt"), part = temp_file("part.pt");
  TrainingRequest req = resumable_request(TrainingRecipe::kTeacher, {});
  train_model(data, req, full);
  EXPECT_TRUE(fs::exists(checkpoint_path(full)));

  // Interrupted by a smaller epoch budget, then resumed with the full one.
  req.training.epochs = 2;
  EXPECT_EQ(train_model(data, req, part).epochs_run, 2);
  req.training.epochs = 4;
  req.resume = true;
  std::vector<int> resumed;
  req.on_phase_start = [&](const PhaseStart& p) { resumed.push_back(p.resumed_after_epoch); };
  EXPECT_EQ(train_model(data, req, part).epochs_run, 4);
  EXPECT_EQ(resumed, std::vector<int>{2});
  EXPECT_TRUE(read_file(part) == read_file(full));

  // Interrupted in the middle of epoch 3 (the epoch is abandoned), then resumed.
  remove_run(part);
  req.resume = false;
  req.on_phase_start = nullptr;
  int batches = 0;
  int epochs_done = 0;
  req.on_epoch = [&](const EpochProgress&) { ++epochs_done; };
  req.stop_requested = [&] { return epochs_done == 2 && ++batches > 3; };
  const TrainingReport stopped = train_model(data, req, part);
  EXPECT_TRUE(stopped.interrupted);
  EXPECT_EQ(stopped.epochs_run, 2);
  EXPECT_FALSE(fs::exists(part));  // no model file from an interrupted run
  req.stop_requested = nullptr;
  req.resume = true;
  train_model(data, req, part);
  EXPECT_TRUE(read_file(part) == read_file(full));
  remove_run(full);
  remove_run(part);
}

TEST(Training, StudentRecipeResumesInEitherPhase) {
  const Dataset data = tiny_data(6, 2);  // 9 batches of 8 per epoch
  const fs::path teacher = train_teacher(data, "r_teacher.pt");
  const fs::path out = temp_file("student_resume.pt");
  TrainingRequest req = resumable_request(TrainingRecipe::kStudent, teacher);
  req.training.epochs = 3;
  train_model(data, req, out);
  const std::string full = read_file(out), full_hint = read_file(hint_model_path(out));
  for (const int stop_in_phase : {1, 2}) {
    remove_run(out);
    TrainingRequest r = req;
    int phase = 0;
    int batches = 0;
    r.on_phase_start = [&](const PhaseStart& p) { phase = p.phase_index; };
    r.stop_requested = [&] { return phase == stop_in_phase && ++batches > 12; };  // in the phase's epoch 2
    ASSERT_TRUE(train_model(data, r, out).interrupted) << stop_in_phase;
    r.stop_requested = nullptr;
    r.resume = true;
    std::vector<int> resumed;
    r.on_phase_start = [&](const PhaseStart& p) { resumed.push_back(p.resumed_after_epoch); };
    train_model(data, r, out);
    ASSERT_EQ(resumed.size(), 2u) << stop_in_phase;
    EXPECT_EQ(resumed, stop_in_phase == 1 ? (std::vector<int>{1, 0}) : (std::vector<int>{3, 1}));
    EXPECT_TRUE(read_file(out) == full) << "stopped in phase " << stop_in_phase;
    EXPECT_TRUE(read_file(hint_model_path(out)) == full_hint) << "stopped in phase " << stop_in_phase;
  }
  remove_run(out);
  remove_run(teacher);
}

TEST(Training, ResumeRefusesTheCheckpointOfAnotherRun) {
  const Dataset data = tiny_data(4, 6);
  const fs::path out = temp_file("other.pt");
  TrainingRequest req = resumable_request(TrainingRecipe::kTeacher, {});
  req.training.epochs = 1;
  train_model(data, req, out);
  req.seed = 6;
  req.training.learning_rate = 2e-3;
  req.resume = true;
  try {
    train_model(data, req, out);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(checkpoint_path(out).string()), std::string::npos) << msg;
    EXPECT_NE(msg.find("seed: 5 vs 6"), std::string::npos) << msg;
    EXPECT_NE(msg.find("training.learning_rate: 0.001 vs 0.002"), std::string::npos) << msg;
  }
  remove_run(out);
}

TEST(Training, RunKeysCompareArchitecturesAsTheLoaderReadsThem) {
  const Dataset data = tiny_data(2, 6);
  TrainingRequest req;
  req.model = small_config();
  auto key = nlohmann::json::parse(training_run_key(data, req));
  EXPECT_EQ(key["predictor"]["step_offset"], "mean");
  auto older = key;
  older["predictor"].erase("step_offset");  // written before the option existed
  EXPECT_TRUE(run_key_differences(older.dump(), key.dump(), false).empty());
  req.model.step_offset = "current_velocity";
  const auto diff = run_key_differences(older.dump(), training_run_key(data, req), false);
  ASSERT_EQ(diff.size(), 1u);
  EXPECT_EQ(diff[0], R"(predictor.step_offset: "mean" vs "current_velocity")");
  req.training.epochs = 7;
  EXPECT_EQ(run_key_differences(key.dump(), training_run_key(data, req), true).size(), 1u);  // epochs ignored
  EXPECT_EQ(run_key_differences(key.dump(), training_run_key(data, req), false).size(), 2u);
}

TEST(Training, WhatIfPlansAreTheDrivenPlanPlusASpeedChangeAndALaneChange) {
  torch::manual_seed(11);
  constexpr int kPlans = 3000;
  const auto plan = torch::zeros({kPlans, kHorizonPoints, 2});
  const auto alt = whatif_plans(plan, 2.0, 3.5);
  ASSERT_EQ(alt.sizes(), plan.sizes());
  // At 5 s every lane change is over (it starts within 2 s and lasts 3 s): the lateral offset is −3.5, 0 or
  // +3.5 m, each in about a third of the plans (3-sigma binomial band).
  const auto d_end = alt.select(2, 1).select(1, kHorizonPoints - 1);
  int counts[3] = {0, 0, 0};
  for (int i = 0; i < kPlans; ++i) {
    const float d = d_end[i].item<float>();
    const int k = std::lround(d / 3.5f) + 1;
    ASSERT_TRUE(k >= 0 && k <= 2) << d;
    EXPECT_NEAR(d, 3.5f * static_cast<float>(k - 1), 1e-4f);
    ++counts[k];
  }
  for (int c : counts) EXPECT_NEAR(c / double(kPlans), 1.0 / 3.0, 0.026);
  // Along the road: ½·a·t² with a uniform in ±2 m/s², so at 5 s within ±25 m and spread over it (variance of a
  // uniform on ±25 m: 25²/3).
  const auto s_end = alt.select(2, 0).select(1, kHorizonPoints - 1);
  EXPECT_LE(s_end.abs().max().item<float>(), 25.0f + 1e-4f);
  EXPECT_NEAR(s_end.mean().item<double>(), 0.0, 1.0);
  EXPECT_NEAR(s_end.pow(2).mean().item<double>(), 625.0 / 3.0, 15.0);
  // A speed change is a parabola in t: the offset at 2.5 s is a quarter of the one at 5 s.
  const auto s_mid = alt.select(2, 0).select(1, 11);  // t = 2.4 s
  EXPECT_TRUE(torch::allclose(s_mid, s_end * (2.4 * 2.4 / 25.0), 1e-4, 1e-4));
}

TEST(Training, WhatIfDistillationMakesTheStudentAnswerOtherPlansLikeTheTeacher) {
  // The same distillation with and without the what-if term: with it, the student's answers to plans that are
  // not in the data are closer to the teacher's answers to them.
  const Dataset data = tiny_data(6, 3);
  const fs::path teacher = temp_file("wi_teacher.pt"), plain = temp_file("wi_plain.pt"), whatif = temp_file("wi.pt");
  TrainingRequest t;
  t.model = small_config();
  t.training.epochs = 4;
  t.seed = 1;
  train_model(data, t, teacher);
  TrainingRequest d;
  d.recipe = TrainingRecipe::kDistill;
  d.model = small_config();
  d.teacher_model = teacher;
  d.training.epochs = 8;
  d.training.early_stopping_patience = 1000;
  d.seed = 3;
  train_model(data, d, plain);
  d.training.whatif_weight = 1.0;
  train_model(data, d, whatif);
  EXPECT_EQ(
      nlohmann::json::parse(load_model_file(whatif).metadata.training_json)["run_key"]["training"]["whatif_weight"],
      1.0);
  EXPECT_FALSE(nlohmann::json::parse(load_model_file(plain).metadata.training_json)["run_key"]["training"].contains(
      "whatif_weight"));  // run keys of models from before the option are unchanged
  torch::NoGradGuard no_grad;
  LoadedModel tm = load_model_file(teacher), pm = load_model_file(plain), wm = load_model_file(whatif);
  for (auto* m : {&tm, &pm, &wm}) m->model->eval();
  Batch b = batch_from_records(records_tensor(data));
  torch::manual_seed(99);
  b.plan = whatif_plans(b.plan, 2.0, 3.5);
  const auto answer = tm.model->forward(b);
  const double plain_gap = (pm.model->forward(b) - answer).norm(2, 2).mean().item<double>();
  const double whatif_gap = (wm.model->forward(b) - answer).norm(2, 2).mean().item<double>();
  EXPECT_LT(whatif_gap, 0.8 * plain_gap) << plain_gap << " -> " << whatif_gap;
  for (const auto& p : {teacher, plain, whatif}) remove_run(p);
}

TEST(Training, SceneEncoderReadsTheLeaderThePairwiseModelCannotSee) {
  // The scene encoder's known answer: the synthetic target follows its own leader (neighbour slot 0) with a
  // 1 s reaction time, so its next second follows from what the leader did in the last one, which neither the
  // target's nor the ego's history shows. The same network, data and seed with and without the neighbour
  // slot: the scene model predicts the held-out futures better by a wide margin, and loses that margin when
  // the leader's slot is emptied at test time, so the gain is the leader's and not the extra capacity's.
  // (Measured over training seeds 2, 3, 4: scene / pairwise ADE 0.70-0.77, hidden / scene 1.69-1.87.)
  SyntheticOptions opt;
  opt.episodes = 200;
  opt.window_stride = 8;
  opt.target_leader = true;
  opt.seed = 5;
  const Dataset train = make_synthetic_dataset(opt);
  opt.episodes = 30;
  opt.window_stride = 3;
  opt.seed = 6;
  const Dataset test = make_synthetic_dataset(opt);
  std::int64_t with_leader = 0;
  for (std::int64_t i = 0; i < test.samples(); ++i) with_leader += scene_of(test, i).neighbours[0].present() ? 1 : 0;
  ASSERT_GT(with_leader, test.samples() / 2);

  TrainingRequest req;
  req.model = small_config();
  req.training.epochs = 30;
  req.training.batch_size = 32;
  req.training.learning_rate = 3e-3;
  req.training.early_stopping_patience = 1000;
  req.seed = 2;
  const fs::path pairwise = temp_file("leader_pairwise.pt"), scene = temp_file("leader_scene.pt");
  train_model(train, req, pairwise);
  req.model.neighbours = 1;
  train_model(train, req, scene);
  const TrajectoryMetrics p = evaluate_model(test, pairwise), s = evaluate_model(test, scene);

  Dataset hidden = test;  // the leader's slot emptied, as if it were out of range
  for (std::int64_t i = 0; i < hidden.samples(); ++i) {
    float* r = hidden.records.data() + i * layout::kRecordFloats;
    std::fill(r + layout::kNeighbourHistory, r + layout::kNeighbourHistory + kHistoryPoints * 4, 0.0F);
    std::fill(r + layout::kNeighbourValid, r + layout::kNeighbourValid + kHistoryPoints, 0.0F);
  }
  const TrajectoryMetrics h = evaluate_model(hidden, scene);
  EXPECT_LT(s.ade_m, 0.85 * p.ade_m) << "ADE pairwise " << p.ade_m << " m, scene " << s.ade_m << " m";
  EXPECT_GT(h.ade_m, 1.3 * s.ade_m) << "ADE scene " << s.ade_m << " m, leader hidden " << h.ade_m << " m";
  for (const auto& f : {pairwise, scene}) remove_run(f);
}
