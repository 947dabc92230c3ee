// The training loop: it learns (a tiny set is overfitted), it is deterministic for a seed, and it writes a
// loadable model with its provenance.
#include "predict/model.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/predict/training.hpp"
#include "iaplan/predict/transformer_predictor.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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
  fs::remove(out);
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
  for (const auto& p : {a, b, c}) fs::remove(p);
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
  fs::remove(out);
}

TEST(Training, UnsplittableDataIsAnInputError) {
  const Dataset data = tiny_data(1, 6);
  TrainingRequest req;
  req.model = small_config();
  EXPECT_THROW(train_model(data, req, temp_file("never.pt")), InputError);
  EXPECT_THROW(parse_training_stage("distil"), InputError);
  EXPECT_EQ(parse_training_stage("hint"), TrainingStage::kHint);
  EXPECT_EQ(parse_training_stage("teacher"), TrainingStage::kTeacher);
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
  h.stage = TrainingStage::kHint;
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
  const LoadedModel student = load_model_file(hint), frozen = load_model_file(teacher);
  auto fresh_params = fresh->named_parameters(), student_params = student.model->named_parameters();
  EXPECT_TRUE(torch::equal(fresh_params["gru.weight_hh"], student_params["gru.weight_hh"]));
  EXPECT_TRUE(torch::equal(fresh_params["head.0.weight"], student_params["head.0.weight"]));
  EXPECT_FALSE(torch::equal(fresh_params["v2r1.ff1.weight"], student_params["v2r1.ff1.weight"]));
  EXPECT_TRUE(torch::equal(student.model->named_buffers()["pos_scale"], frozen.model->named_buffers()["pos_scale"]));
  EXPECT_EQ(nlohmann::json::parse(student.metadata.training_json)["stage"], "hint");

  // (c) Distillation of the whole student from the hint-stage weights.
  TrainingRequest d;
  d.stage = TrainingStage::kDistill;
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
  for (const auto& p : {teacher, hint, distill}) fs::remove(p);
}

TEST(Training, StudentStagesNeedAUsableTeacher) {
  const Dataset data = tiny_data(4, 6);
  TrainingRequest h;
  h.stage = TrainingStage::kHint;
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
  fs::remove(teacher);
}
