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
  const auto r = qa->predict(scene_of(data, 0), {ego_future_of(data, 0)});
  ASSERT_EQ(r.step_covariance.size(), static_cast<std::size_t>(kHorizonPoints));
  EXPECT_GT(r.step_covariance[0].ss, 0.0);
  EXPECT_GT(r.step_covariance[24].ss, r.step_covariance[0].ss);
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
  EXPECT_EQ(parse_training_stage("teacher"), TrainingStage::kTeacher);
}
