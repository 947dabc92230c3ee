// Module-level tests of the network: shapes, masking, the gate, determinism, interaction wiring.
#include "predict/model.hpp"

#include "iaplan/predict/metrics.hpp"
#include "iaplan/predict/transformer_predictor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace iaplan;
using namespace iaplan::predict;

namespace {

PredictorConfig small_config() {
  PredictorConfig c;
  c.model_dim = 16;
  c.attention_heads = 2;
  c.feedforward_dim = 32;
  c.decoder_hidden = 24;
  c.head_hidden = 20;
  c.gate_hidden = 8;
  c.dropout = 0.0;
  return c;
}

Dataset small_data() {
  SyntheticOptions opt;
  opt.episodes = 2;
  opt.window_stride = 5;
  return make_synthetic_dataset(opt);
}

bool all_finite(const torch::Tensor& t) { return torch::isfinite(t).all().item<bool>(); }

}  // namespace

TEST(PredictorModel, ShapesThroughEveryModule) {
  torch::manual_seed(1);
  const PredictorConfig c = small_config();
  InteractionPredictor model(c);
  const Dataset data = small_data();
  const Batch b = batch_from_records(records_tensor(data).narrow(0, 0, 5));
  EXPECT_EQ(b.ego_history.sizes(), (std::vector<int64_t>{5, 16, 4}));
  EXPECT_EQ(b.road.sizes(), (std::vector<int64_t>{5, 24, 6}));
  EXPECT_EQ(b.plan.sizes(), (std::vector<int64_t>{5, 25, 2}));

  auto features = torch::randn({5, 16, 5});
  auto valid = torch::ones({5, 16});
  EXPECT_EQ(model->ego_encoder(features, valid).sizes(), (std::vector<int64_t>{5, 16}));
  auto road = model->road_encoder->forward(torch::randn({5, 24, 7}));
  EXPECT_EQ(road.sizes(), (std::vector<int64_t>{5, 24, 16}));
  auto query = torch::randn({2, 5, 16});
  auto mask = torch::zeros({5, 24}, torch::kBool);
  EXPECT_EQ(model->v2r1(query, road.transpose(0, 1), mask).sizes(), (std::vector<int64_t>{2, 5, 16}));
  const Encoding enc = model->encode(b);
  EXPECT_EQ(enc.h0.sizes(), (std::vector<int64_t>{5, 6 * 16}));
  EXPECT_EQ(enc.eps.sizes(), (std::vector<int64_t>{5, 1}));
  auto out = model->forward(b);
  EXPECT_EQ(out.sizes(), (std::vector<int64_t>{5, 25, 2}));
  EXPECT_TRUE(all_finite(out));
}

TEST(PredictorModel, MissingNeighbourAndMaskedRoadGiveNoNaN) {
  torch::manual_seed(2);
  InteractionPredictor model(small_config());
  const Dataset data = small_data();
  Batch b = batch_from_records(records_tensor(data).narrow(0, 0, 4));
  b.ego_valid = torch::zeros_like(b.ego_valid);                             // neighbour never observed
  b.road_valid.narrow(0, 0, 2).zero_();                                     // no road at all for two rows
  b.road_valid.narrow(0, 2, 1).narrow(1, 0, 12).zero_();                    // half the road for one row
  b.target_valid.narrow(0, 3, 1).narrow(1, 0, kHistoryPoints - 1).zero_();  // target seen only now
  model->train();
  auto out = model->forward(b);
  EXPECT_TRUE(all_finite(out));
  auto loss = torch::smooth_l1_loss(out, b.target_future);
  loss.backward();
  for (const auto& p : model->parameters()) {
    if (p.grad().defined()) EXPECT_TRUE(all_finite(p.grad()));
  }
  model->eval();
  EXPECT_TRUE(all_finite(model->forward(b)));
}

TEST(PredictorModel, MaskedRoadPointsDoNotInfluenceTheOutput) {
  torch::manual_seed(3);
  InteractionPredictor model(small_config());
  model->eval();
  const Dataset data = small_data();
  Batch b = batch_from_records(records_tensor(data).narrow(0, 0, 1));
  b.road_valid.narrow(1, 12, 12).zero_();
  auto before = model->forward(b);
  b.road.narrow(1, 12, 12).add_(37.0);  // garbage in masked points
  auto after = model->forward(b);
  EXPECT_TRUE(torch::allclose(before, after, 1e-5, 1e-5));
}

TEST(PredictorModel, SameSeedSameWeightsDifferentSeedDifferentWeights) {
  torch::manual_seed(11);
  InteractionPredictor a(small_config());
  torch::manual_seed(11);
  InteractionPredictor b(small_config());
  torch::manual_seed(12);
  InteractionPredictor c(small_config());
  const auto pa = a->parameters(), pb = b->parameters(), pc = c->parameters();
  ASSERT_EQ(pa.size(), pb.size());
  bool any_different = false;
  for (std::size_t i = 0; i < pa.size(); ++i) {
    EXPECT_TRUE(torch::equal(pa[i], pb[i])) << "parameter " << i;
    any_different |= !torch::equal(pa[i], pc[i]);
  }
  EXPECT_TRUE(any_different);
}

TEST(PredictorApi, PlanInputChangesPredictionUnlessAblated) {
  const Dataset data = small_data();
  const PredictionScene scene = scene_of(data, 3);
  PlanPath plan = ego_future_of(data, 3);
  PlanPath other = plan;
  for (int k = 0; k < kHorizonPoints; ++k) other[k].d_m += 3.5 * (k + 1) / kHorizonPoints;  // a lane change

  PredictorConfig config = small_config();
  auto interactive = TransformerPredictor::create_untrained(config, 5);
  const auto r = interactive->predict(scene, {plan, other});
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(r.hdv.size(), 2u);
  double diff = 0.0;
  for (int k = 0; k < kHorizonPoints; ++k) diff += std::abs(r.hdv[0][k].d_m - r.hdv[1][k].d_m);
  EXPECT_GT(diff, 1e-4);

  PredictorConfig printed = config;  // Eq. (2) exactly: the sum of the two terms
  printed.decoder_input = "sum";
  auto summed = TransformerPredictor::create_untrained(printed, 5);
  const auto rs = summed->predict(scene, {plan, other});
  ASSERT_TRUE(rs.ok()) << rs.message;
  double diff_sum = 0.0;
  for (int k = 0; k < kHorizonPoints; ++k) diff_sum += std::abs(rs.hdv[0][k].d_m - rs.hdv[1][k].d_m);
  EXPECT_GT(diff_sum, 1e-4);

  config.plan_input = false;
  auto ablated = TransformerPredictor::create_untrained(config, 5);
  const auto q = ablated->predict(scene, {plan, other});
  ASSERT_TRUE(q.ok());
  for (int k = 0; k < kHorizonPoints; ++k) {
    EXPECT_EQ(q.hdv[0][k].s_m, q.hdv[1][k].s_m);
    EXPECT_EQ(q.hdv[0][k].d_m, q.hdv[1][k].d_m);
  }
}

TEST(PredictorApi, BatchedPlansEqualOneAtATime) {
  const Dataset data = small_data();
  const PredictionScene scene = scene_of(data, 4);
  std::vector<PlanPath> plans;
  for (int i = 0; i < 5; ++i) {
    PlanPath p = ego_future_of(data, 4);
    for (auto& x : p) x.s_m *= 0.8 + 0.1 * i;
    plans.push_back(p);
  }
  auto predictor = TransformerPredictor::create_untrained(small_config(), 6);
  const auto all = predictor->predict(scene, plans);
  ASSERT_TRUE(all.ok());
  for (int i = 0; i < 5; ++i) {
    const auto one = predictor->predict(scene, {plans[i]});
    ASSERT_TRUE(one.ok());
    for (int k = 0; k < kHorizonPoints; ++k) {
      EXPECT_NEAR(one.hdv[0][k].s_m, all.hdv[i][k].s_m, 1e-4);
      EXPECT_NEAR(one.hdv[0][k].d_m, all.hdv[i][k].d_m, 1e-4);
    }
  }
  // predict_records uses each record's own ego future: same answer as predict() with that plan.
  const auto rec = predictor->predict_records(data, 4, 1);
  ASSERT_TRUE(rec.ok());
  const auto single = predictor->predict(scene, {ego_future_of(data, 4)});
  EXPECT_NEAR(rec.hdv[0][24].s_m, single.hdv[0][24].s_m, 1e-4);
}

TEST(PredictorApi, BadRequestsGiveStatusNotExceptions) {
  const Dataset data = small_data();
  auto predictor = TransformerPredictor::create_untrained(small_config(), 7);
  PredictionScene scene = scene_of(data, 0);
  EXPECT_EQ(predictor->predict(scene, {}).status, PredictionStatus::kInvalidInput);
  PlanPath plan = ego_future_of(data, 0);
  plan[3].s_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(predictor->predict(scene, {plan}).status, PredictionStatus::kInvalidInput);
  scene.hdv_history[2].vs_mps = std::numeric_limits<double>::infinity();
  EXPECT_EQ(predictor->predict(scene, {ego_future_of(data, 0)}).status, PredictionStatus::kInvalidInput);
  EXPECT_EQ(predictor->predict_records(data, data.samples(), 1).status, PredictionStatus::kInvalidInput);
}

TEST(PredictorModel, StepOffsetCurrentVelocityStartsFromConstantVelocity) {
  // With the head's output layer zeroed every step is the reference step alone: the current-velocity step
  // (identity normalisation, zero mean offset) gives exactly constant velocity; the "mean" reference (zero
  // here) leaves the target where it is.
  const Dataset data = small_data();
  const Batch b = batch_from_records(records_tensor(data).narrow(0, 0, 4));
  for (const char* mode : {"current_velocity", "mean"}) {
    PredictorConfig c = small_config();
    c.step_offset = mode;
    torch::manual_seed(2);
    InteractionPredictor model(c);
    {
      torch::NoGradGuard no_grad;
      auto last = model->head->ptr<torch::nn::LinearImpl>(2);
      last->weight.zero_();
      last->bias.zero_();
    }
    model->eval();
    const auto out = model->forward(b);
    for (int i = 0; i < 4; ++i) {
      const PredictedPath cv = constant_velocity_prediction(scene_of(data, i));
      const auto now = b.target_history[i][kHistoryPoints - 1];
      for (int k : {0, 12, 24}) {
        const double s = out[i][k][0].item<double>(), d = out[i][k][1].item<double>();
        if (std::string(mode) == "current_velocity") {
          EXPECT_NEAR(s, cv[k].s_m, 1e-3) << i << " " << k;
          EXPECT_NEAR(d, cv[k].d_m, 1e-3) << i << " " << k;
        } else {
          EXPECT_NEAR(s, now[0].item<double>(), 1e-4);
          EXPECT_NEAR(d, now[1].item<double>(), 1e-4);
        }
      }
    }
  }
}

// Neighbour dropout (training only): with every present slot hidden, a training-mode forward equals the one
// of the same scenes without neighbours; at inference it changes nothing; with a share of the slots hidden the
// output lies strictly between (some rows change, the seed fixes which).
TEST(PredictorModel, NeighbourDropoutHidesSlotsInTrainingOnly) {
  PredictorConfig c = small_config();
  c.neighbours = 8;
  const Dataset data = small_data();
  Batch with = batch_from_records(records_tensor(data).narrow(0, 0, 6));
  for (int64_t slot = 0; slot < 3; ++slot) {  // three neighbours beside the target, observed throughout
    auto h = with.neighbour_history.select(1, slot);
    h.copy_(with.target_history + torch::tensor({8.0F * static_cast<float>(slot + 1) - 12.0F, 3.5F, 1.0F, 0.0F}));
    with.neighbour_valid.select(1, slot).fill_(1.0);
  }
  Batch without = with;
  without.neighbour_valid = torch::zeros_like(with.neighbour_valid);

  torch::manual_seed(4);
  InteractionPredictor keep(c);  // neighbour_dropout 0
  c.neighbour_dropout = 0.999999;
  torch::manual_seed(4);
  InteractionPredictor hide(c);  // the same weights
  hide->train();
  keep->train();
  const auto hidden = hide->forward(with);
  EXPECT_TRUE(torch::allclose(hidden, keep->forward(without), 1e-5, 1e-5));
  EXPECT_FALSE(torch::allclose(keep->forward(with), keep->forward(without), 1e-3, 1e-3));
  hide->eval();
  keep->eval();
  EXPECT_TRUE(torch::allclose(hide->forward(with), keep->forward(with), 1e-6, 1e-6));

  c.neighbour_dropout = 0.5;
  torch::manual_seed(4);
  InteractionPredictor half(c);
  half->train();
  torch::manual_seed(9);
  const auto a = half->forward(with);
  torch::manual_seed(9);
  EXPECT_TRUE(torch::equal(a, half->forward(with)));  // the seed fixes the hidden slots
  const auto per_row = [](const torch::Tensor& x, const torch::Tensor& y) { return (x - y).abs().amax({1, 2}); };
  keep->train();
  EXPECT_GT(per_row(a, keep->forward(with)).max().item<double>(), 1e-4);     // some slots were hidden
  EXPECT_GT(per_row(a, keep->forward(without)).max().item<double>(), 1e-4);  // and some kept
}
