// Model files: round trip, and a named InputError for every kind of bad file.
#include "predict/model.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/predict/transformer_predictor.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <limits>
#include <sstream>

namespace fs = std::filesystem;
using namespace iaplan;
using namespace iaplan::predict;

namespace {

PredictorConfig tiny_config() {
  PredictorConfig c;
  c.model_dim = 8;
  c.attention_heads = 2;
  c.feedforward_dim = 16;
  c.decoder_hidden = 16;
  c.head_hidden = 8;
  c.gate_hidden = 4;
  c.dropout = 0.0;
  return c;
}

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("iaplan_test_model_" + std::to_string(::getpid()) + "_" + name);
}

std::string load_error(const fs::path& path, const PredictorConfig* expected = nullptr) {
  try {
    TransformerPredictor::load(path, expected);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ModelFile, SaveLoadGivesIdenticalPredictions) {
  SyntheticOptions opt;
  opt.episodes = 1;
  const Dataset data = make_synthetic_dataset(opt);
  auto original = TransformerPredictor::create_untrained(tiny_config(), 21);
  const fs::path path = temp_file("roundtrip.pt");
  original->save(path);
  EXPECT_FALSE(fs::exists(path.string() + ".tmp." + std::to_string(::getpid())));
  auto loaded = TransformerPredictor::load(path);
  EXPECT_EQ(loaded->config(), tiny_config());
  const auto a = original->predict(scene_of(data, 2), {ego_future_of(data, 2), ego_future_of(data, 5)});
  const auto b = loaded->predict(scene_of(data, 2), {ego_future_of(data, 2), ego_future_of(data, 5)});
  ASSERT_TRUE(a.ok() && b.ok());
  for (int i = 0; i < 2; ++i) {
    for (int k = 0; k < kHorizonPoints; ++k) {
      EXPECT_EQ(a.hdv[i][k].s_m, b.hdv[i][k].s_m);
      EXPECT_EQ(a.hdv[i][k].d_m, b.hdv[i][k].d_m);
    }
  }
  fs::remove(path);
}

TEST(ModelFile, NormalisationAndCovarianceAreStored) {
  torch::manual_seed(3);
  InteractionPredictor model(tiny_config());
  model->set_normalisation(torch::tensor({1.0f, 2.0f}), torch::tensor({30.0f, 3.0f}), torch::tensor({20.0f, 0.0f}),
                           torch::tensor({5.0f, 0.5f}), torch::tensor({4.0f, 0.0f}), torch::tensor({1.0f, 0.1f}));
  ModelMetadata meta;
  meta.config = tiny_config();
  meta.step_covariance.assign(kHorizonPoints, Covariance2{0.5, 0.1, 0.2});
  const fs::path path = temp_file("norm.pt");
  save_model_file(path, model, meta);
  const LoadedModel loaded = load_model_file(path);
  const auto buffers = loaded.model->named_buffers();
  EXPECT_FLOAT_EQ(buffers["pos_scale"][0].item<float>(), 30.0f);
  EXPECT_FLOAT_EQ(buffers["delta_offset"][0].item<float>(), 4.0f);
  ASSERT_EQ(loaded.metadata.step_covariance.size(), static_cast<std::size_t>(kHorizonPoints));
  EXPECT_DOUBLE_EQ(loaded.metadata.step_covariance[7].sd, 0.1);
  fs::remove(path);
}

TEST(ModelFile, BadFilesGiveNamedErrors) {
  auto predictor = TransformerPredictor::create_untrained(tiny_config(), 22);
  const fs::path good = temp_file("good.pt");
  predictor->save(good);
  const std::string bytes = read_file(good);

  const fs::path missing = temp_file("missing.pt");
  std::string msg = load_error(missing);
  EXPECT_NE(msg.find(missing.string()), std::string::npos) << msg;

  const fs::path truncated = temp_file("truncated.pt");
  write_file_atomic(truncated, bytes.substr(0, bytes.size() / 2));
  msg = load_error(truncated);
  EXPECT_NE(msg.find(truncated.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("not a readable model archive"), std::string::npos) << msg;

  const fs::path text = temp_file("text.pt");
  write_file_atomic(text, "time_s,vehicle_id\n0,1\n");
  msg = load_error(text);
  EXPECT_NE(msg.find(text.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("not a readable model archive"), std::string::npos) << msg;

  const fs::path foreign = temp_file("foreign.pt");
  {
    torch::serialize::OutputArchive archive;
    archive.write("weights", torch::ones({3}));
    archive.save_to(foreign.string());
  }
  msg = load_error(foreign);
  EXPECT_NE(msg.find(foreign.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("not an iaplan predictor model"), std::string::npos) << msg;

  PredictorConfig other = tiny_config();
  other.model_dim = 12;
  other.plan_input = false;
  msg = load_error(good, &other);
  EXPECT_NE(msg.find(good.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("model_dim: 8 vs 12"), std::string::npos) << msg;
  EXPECT_NE(msg.find("plan_input: true vs false"), std::string::npos) << msg;
  const PredictorConfig same = tiny_config();
  EXPECT_EQ(load_error(good, &same), "");

  // Weights of one configuration under the architecture entry of another.
  const fs::path mixed = temp_file("mixed.pt");
  {
    torch::manual_seed(1);
    InteractionPredictor model(tiny_config());
    torch::serialize::OutputArchive archive, weights;
    archive.write("iaplan_format", c10::IValue(std::string("iaplan-predictor")));
    archive.write("format_version", c10::IValue(static_cast<std::int64_t>(1)));
    PredictorConfig wider = tiny_config();
    wider.decoder_hidden = 32;
    archive.write("config_json", c10::IValue(to_json(wider)));
    model->save(weights);
    archive.write("model", weights);
    archive.save_to(mixed.string());
  }
  msg = load_error(mixed);
  EXPECT_NE(msg.find(mixed.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("parameter 'h0_projection.weight' has shape"), std::string::npos) << msg;
  for (const auto& p : {good, truncated, text, foreign, mixed}) fs::remove(p);
}

TEST(ModelFile, NonFiniteWeightsGiveNonFiniteStatus) {
  torch::manual_seed(4);
  InteractionPredictor model(tiny_config());
  {
    torch::NoGradGuard no_grad;
    model->head->parameters().back().fill_(std::numeric_limits<float>::quiet_NaN());
  }
  ModelMetadata meta;
  meta.config = tiny_config();
  const fs::path path = temp_file("nan.pt");
  save_model_file(path, model, meta);
  auto predictor = TransformerPredictor::load(path);
  SyntheticOptions opt;
  opt.episodes = 1;
  const Dataset data = make_synthetic_dataset(opt);
  const auto r = predictor->predict(scene_of(data, 0), {ego_future_of(data, 0)});
  EXPECT_EQ(r.status, PredictionStatus::kNonFinite);
  EXPECT_TRUE(r.hdv.empty());
  fs::remove(path);
}

TEST(ModelFile, ArchitectureJsonRoundTripsAndOldFilesKeepTheirMeaning) {
  PredictorConfig c;
  c.step_offset = "current_velocity";
  EXPECT_EQ(predictor_config_from_json(to_json(c), "test"), c);
  // Written before decoder_input and step_offset existed: Eq. (2) as printed, steps from the data's mean.
  const PredictorConfig old = predictor_config_from_json(
      R"({"model_dim":32,"attention_heads":2,"feedforward_dim":64,"decoder_hidden":64,"head_hidden":64,)"
      R"("gate_hidden":32,"dropout":0.1,"plan_input":true})",
      "old");
  EXPECT_EQ(old.decoder_input, "sum");
  EXPECT_EQ(old.step_offset, "mean");
  EXPECT_THROW(predictor_config_from_json(R"({"model_dim":32,"attention_heads":2,"feedforward_dim":64,)"
                                          R"("decoder_hidden":64,"head_hidden":64,"gate_hidden":32,"dropout":0.1,)"
                                          R"("plan_input":true,"step_offset":"velocity"})",
                                          "bad"),
               InputError);
}
