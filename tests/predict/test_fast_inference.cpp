// The Eigen inference path (predict/fast_inference.hpp) against the libtorch network it mirrors: the same
// predictions to float rounding for several architectures and the shipped models, on synthetic scenes and on
// scenes with missing history and road; the same statuses; bit-identical repeated calls.
#include "predict/fast_inference.hpp"
#include "predict/model.hpp"

#include "iaplan/predict/dataset.hpp"
#include "iaplan/predict/transformer_predictor.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <string>
#include <unistd.h>
#include <vector>

using namespace iaplan;
using namespace iaplan::predict;

namespace {

namespace fs = std::filesystem;

constexpr double kTolerance_m = 1e-4;  // fast vs torch, per predicted coordinate

/// Synthetic scenes with full observations, then the same scenes with the gaps the planner sees: a target
/// observed only for its last few steps, an ego never observed before now, half the road invalid, no valid
/// road point at all.
std::vector<PredictionScene> test_scenes() {
  SyntheticOptions options;
  options.episodes = 6;  // 36 scenes, and 12 more with missing data
  options.window_stride = 9;
  const Dataset data = make_synthetic_dataset(options);
  std::vector<PredictionScene> scenes;
  for (std::int64_t i = 0; i < data.samples(); ++i) scenes.push_back(scene_of(data, i));
  const std::size_t full = scenes.size();
  for (std::size_t i = 0; i < full; i += 3) {
    PredictionScene s = scenes[i];
    switch ((i / 3) % 4) {
      case 0:
        std::fill(s.hdv_history_valid.begin(), s.hdv_history_valid.end() - 3, false);
        break;
      case 1:
        std::fill(s.av_history_valid.begin(), s.av_history_valid.end() - 1, false);
        break;
      case 2:
        for (int r = 0; r < kRoadPoints; r += 2) s.road[r].valid = false;
        break;
      default:
        for (RoadSample& r : s.road) r.valid = false;
        s.hdv_history_valid.fill(false);
        break;
    }
    scenes.push_back(s);
  }
  return scenes;
}

/// K candidate plans around the ego future of `scene`'s record: speed changes and lane changes of both signs.
std::vector<PlanPath> test_plans(const PredictionScene& scene, int k) {
  std::vector<PlanPath> plans;
  const RoadState& now = scene.av_history.back();
  for (int i = 0; i < k; ++i) {
    const double accel = 0.5 * ((i % 5) - 2);                // m/s²
    const double lateral = 3.5 * (((i / 5) % 3) - 1) * 0.8;  // m
    PlanPath p;
    for (int t = 0; t < kHorizonPoints; ++t) {
      const double time = (t + 1) * kPredictorStep_s;
      const double x = std::min(1.0, time / 3.0);
      p[t].s_m = now.s_m + now.vs_mps * time + 0.5 * accel * time * time;
      p[t].d_m = now.d_m + lateral * x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
    }
    plans.push_back(p);
  }
  return plans;
}

/// The largest |fast − torch| over every point of every result; fails the test if statuses or sizes differ.
double max_difference(const std::vector<PredictionResult>& fast, const std::vector<PredictionResult>& torch_path) {
  double worst = 0.0;
  EXPECT_EQ(fast.size(), torch_path.size());
  for (std::size_t m = 0; m < std::min(fast.size(), torch_path.size()); ++m) {
    EXPECT_EQ(fast[m].status, torch_path[m].status) << fast[m].message << " / " << torch_path[m].message;
    EXPECT_EQ(fast[m].hdv.size(), torch_path[m].hdv.size());
    for (std::size_t k = 0; k < std::min(fast[m].hdv.size(), torch_path[m].hdv.size()); ++k) {
      for (int t = 0; t < kHorizonPoints; ++t) {
        worst = std::max(worst, std::abs(fast[m].hdv[k][t].s_m - torch_path[m].hdv[k][t].s_m));
        worst = std::max(worst, std::abs(fast[m].hdv[k][t].d_m - torch_path[m].hdv[k][t].d_m));
      }
    }
  }
  return worst;
}

/// Runs every scene of `scenes` alone and in groups of three against K ∈ {1, 7, 33} plans through both paths;
/// returns the largest difference. Also checks that the predictions depend on the plan when the model
/// takes it (so that agreement is not agreement on a constant).
double compare_paths(const TransformerPredictor& predictor, const std::vector<PredictionScene>& scenes) {
  double worst = 0.0, plan_effect = 0.0;
  for (int k : {1, 7, 33}) {
    for (std::size_t first = 0; first + 3 <= scenes.size(); first += 3) {
      const std::vector<PlanPath> plans = test_plans(scenes[first], k);
      const std::vector<PredictionScene> group(scenes.begin() + first, scenes.begin() + first + 3);
      worst = std::max(
          worst, max_difference(predictor.predict_many(group, plans), predictor.predict_many_torch(group, plans)));
      for (const PredictionScene& scene : group) {
        const auto fast = predictor.predict_many({scene}, plans);
        worst = std::max(worst, max_difference(fast, predictor.predict_many_torch({scene}, plans)));
        for (const PredictedPath& path : fast[0].hdv) {
          plan_effect = std::max(plan_effect, std::abs(path[24].d_m - fast[0].hdv[0][24].d_m));
        }
      }
    }
  }
  if (predictor.config().plan_input) {
    EXPECT_GT(plan_effect, 1e-3) << "predictions do not depend on the plan";
  }
  return worst;
}

PredictorConfig untrained_config() {
  PredictorConfig c;
  c.dropout = 0.1;  // inactive at inference in both paths
  return c;
}

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("iaplan_test_fast_" + std::to_string(::getpid()) + "_" + name);
}

}  // namespace

TEST(FastInference, UntrainedArchitecturesMatchTorch) {
  std::vector<std::pair<std::string, PredictorConfig>> configs;
  configs.push_back({"default", untrained_config()});
  configs.push_back({"sum", untrained_config()});
  configs.back().second.decoder_input = "sum";
  configs.push_back({"no plan", untrained_config()});
  configs.back().second.plan_input = false;
  configs.push_back({"current velocity", untrained_config()});
  configs.back().second.step_offset = "current_velocity";
  configs.push_back({"small", untrained_config()});
  PredictorConfig& small = configs.back().second;
  small.model_dim = 16;
  small.attention_heads = 4;
  small.feedforward_dim = 24;
  small.decoder_hidden = 20;
  small.head_hidden = 12;
  small.gate_hidden = 8;
  small.step_offset = "current_velocity";
  small.decoder_input = "sum";
  configs.push_back({"wide, one head", untrained_config()});
  configs.back().second.model_dim = 48;
  configs.back().second.attention_heads = 1;
  configs.back().second.decoder_hidden = 96;

  const std::vector<PredictionScene> scenes = test_scenes();
  std::uint64_t seed = 21;
  for (const auto& [name, config] : configs) {
    const auto predictor = TransformerPredictor::create_untrained(config, seed++);
    const double worst = compare_paths(*predictor, scenes);
    std::cout << "untrained " << name << ": max |fast - torch| = " << worst << " m\n";
    EXPECT_LE(worst, kTolerance_m) << name;
  }
}

namespace {

/// `scene` with `count` neighbours around its target (ahead and behind in the own and adjacent lanes), the
/// i-th observed only for its last 16 − i steps.
PredictionScene with_neighbours(PredictionScene scene, int count) {
  const RoadState& target = scene.hdv_history.back();
  for (int n = 0; n < count; ++n) {
    NeighbourHistory& nb = scene.neighbours[n];
    const double ds = (n % 2 == 0 ? 1.0 : -1.0) * (12.0 + 4.0 * n);
    const double dd = 3.5 * ((n / 2) % 3 - 1);
    for (int k = 0; k < kHistoryPoints; ++k) {
      const double back = (kHistoryPoints - 1 - k) * kPredictorStep_s;
      const double speed = target.vs_mps - 1.0 + 0.5 * n;
      nb.history[k] = {target.s_m + ds - speed * back, target.d_m + dd, speed, 0.0};
      nb.valid[k] = k >= n;
    }
  }
  return scene;
}

PredictorConfig scene_config(int neighbours) {
  PredictorConfig c = untrained_config();
  c.neighbours = neighbours;
  return c;
}

}  // namespace

// The scene encoder on both paths: every number of present neighbours (none, some partly observed, every slot),
// and a model with fewer slots than the scene holds. Its predictions move with a neighbour; the pairwise
// model's do not.
TEST(FastInference, SceneEncoderMatchesTorch) {
  const std::vector<PredictionScene> base = test_scenes();
  std::vector<PredictionScene> scenes;
  for (std::size_t i = 0; i < base.size(); i += 2) scenes.push_back(with_neighbours(base[i], static_cast<int>(i % 9)));
  std::uint64_t seed = 31;
  for (int k : {8, 3}) {
    const auto predictor = TransformerPredictor::create_untrained(scene_config(k), seed++);
    const double worst = compare_paths(*predictor, scenes);
    std::cout << "scene encoder, " << k << " slots: max |fast - torch| = " << worst << " m\n";
    EXPECT_LE(worst, kTolerance_m) << k;
  }
  const auto scene_model = TransformerPredictor::create_untrained(scene_config(8), 5);
  const auto pairwise = TransformerPredictor::create_untrained(untrained_config(), 5);
  const std::vector<PlanPath> plans = test_plans(base[0], 4);
  const PredictionScene alone = base[0];
  const PredictionScene crowded = with_neighbours(base[0], 4);
  const auto moved = [&](const TransformerPredictor& p) {
    const auto a = p.predict_many({alone}, plans), b = p.predict_many({crowded}, plans);
    return std::abs(a[0].hdv[0][24].s_m - b[0].hdv[0][24].s_m) + std::abs(a[0].hdv[0][24].d_m - b[0].hdv[0][24].d_m);
  };
  EXPECT_GT(moved(*scene_model), 1e-3) << "the scene encoder ignores the neighbours";
  EXPECT_EQ(moved(*pairwise), 0.0) << "the pairwise model reads the neighbours";
  // Absent slots are masked: filling an absent slot's (unobserved) numbers changes nothing.
  PredictionScene noise = crowded;
  noise.neighbours[6].history.fill({1e3, -1e3, 50.0, 9.0});
  const auto a = scene_model->predict_many({crowded}, plans), b = scene_model->predict_many({noise}, plans);
  EXPECT_EQ(a[0].hdv[0][24].s_m, b[0].hdv[0][24].s_m);
}

// A scene model survives its file: same architecture, same predictions after save and load.
TEST(FastInference, SceneModelFileRoundTrip) {
  const auto predictor = TransformerPredictor::create_untrained(scene_config(8), 77);
  const fs::path file = temp_file("scene.pt");
  predictor->save(file);
  const auto back = TransformerPredictor::load(file);
  fs::remove(file);
  EXPECT_EQ(back->config().neighbours, 8);
  const PredictionScene scene = with_neighbours(test_scenes()[4], 5);
  const std::vector<PlanPath> plans = test_plans(scene, 3);
  const auto a = predictor->predict_many({scene}, plans), b = back->predict_many({scene}, plans);
  for (int t = 0; t < kHorizonPoints; ++t) EXPECT_EQ(a[0].hdv[2][t].s_m, b[0].hdv[2][t].s_m);
}

TEST(FastInference, ShippedModelsMatchTorch) {
  const std::vector<PredictionScene> scenes = test_scenes();
  for (const char* model : {"teacher.pt", "student.pt", "no_plan.pt"}) {
    const auto predictor = TransformerPredictor::load(fs::path(IAPLAN_SOURCE_DIR) / "models" / model);
    const double worst = compare_paths(*predictor, scenes);
    std::cout << model << ": max |fast - torch| = " << worst << " m\n";
    EXPECT_LE(worst, kTolerance_m) << model;
  }
}

TEST(FastInference, EncoderMatchesTorchEncoder) {
  const std::vector<PredictionScene> scenes = test_scenes();
  LoadedModel loaded = load_model_file(fs::path(IAPLAN_SOURCE_DIR) / "models" / "teacher.pt");
  loaded.model->eval();
  const FastNetwork fast(loaded.model);
  std::vector<float> records(scenes.size() * layout::kRecordFloats);
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    write_record(scenes[i], PlanPath{}, PredictedPath{}, {0, 0, 0, 0}, records.data() + i * layout::kRecordFloats);
  }
  const auto n = static_cast<std::int64_t>(scenes.size());
  const FastEncoding mine = fast.encode(records.data(), static_cast<int>(n));
  c10::InferenceMode guard;
  const Encoding reference =
      loaded.model->encode(batch_from_records(torch::from_blob(records.data(), {n, layout::kRecordFloats})));
  const auto h0 = reference.h0.contiguous();
  const auto eps = reference.eps.contiguous();
  ASSERT_EQ(mine.h0.rows(), h0.size(0));
  ASSERT_EQ(mine.h0.cols(), h0.size(1));
  double worst_h0 = 0.0, worst_eps = 0.0;
  for (std::int64_t i = 0; i < n; ++i) {
    for (std::int64_t j = 0; j < h0.size(1); ++j) {
      worst_h0 = std::max(worst_h0, std::abs(double{mine.h0(i, j)} - h0[i][j].item<double>()));
    }
    worst_eps = std::max(worst_eps, std::abs(double{mine.eps(i, 0)} - eps[i][0].item<double>()));
  }
  EXPECT_LE(worst_h0, 1e-5);
  EXPECT_LE(worst_eps, 1e-6);
}

TEST(FastInference, RepeatedCallsAreBitIdentical) {
  const std::vector<PredictionScene> scenes = test_scenes();
  const auto predictor = TransformerPredictor::load(fs::path(IAPLAN_SOURCE_DIR) / "models" / "teacher.pt");
  const std::vector<PredictionScene> group(scenes.begin(), scenes.begin() + 3);
  const std::vector<PlanPath> plans = test_plans(scenes[0], 33);
  const auto first = predictor->predict_many(group, plans);
  for (int repeat = 0; repeat < 3; ++repeat) {
    const auto again = predictor->predict_many(group, plans);
    ASSERT_EQ(again.size(), first.size());
    for (std::size_t m = 0; m < first.size(); ++m) {
      ASSERT_TRUE(again[m].ok());
      for (std::size_t k = 0; k < plans.size(); ++k) {
        for (int t = 0; t < kHorizonPoints; ++t) {
          EXPECT_EQ(again[m].hdv[k][t].s_m, first[m].hdv[k][t].s_m);
          EXPECT_EQ(again[m].hdv[k][t].d_m, first[m].hdv[k][t].d_m);
        }
      }
    }
  }
}

TEST(FastInference, FailuresAreTheSameAsTorchs) {
  const std::vector<PredictionScene> scenes = test_scenes();
  const auto predictor = TransformerPredictor::create_untrained(untrained_config(), 3);
  std::vector<PredictionScene> group(scenes.begin(), scenes.begin() + 3);
  group[1].road[4].curvature_1pm = std::numeric_limits<double>::quiet_NaN();
  const std::vector<PlanPath> plans = test_plans(scenes[0], 4);
  const auto fast = predictor->predict_many(group, plans);
  EXPECT_EQ(fast[1].status, PredictionStatus::kInvalidInput);
  EXPECT_TRUE(fast[0].ok() && fast[2].ok());
  EXPECT_LE(max_difference(fast, predictor->predict_many_torch(group, plans)), kTolerance_m);
  EXPECT_EQ(predictor->predict_many(group, {}).front().status, PredictionStatus::kInvalidInput);
  EXPECT_EQ(predictor->predict_many(group, {}).front().message,
            predictor->predict_many_torch(group, {}).front().message);

  // A network whose weights overflow: both paths report a non-finite output (NaN/Inf propagate as in torch).
  torch::manual_seed(4);
  InteractionPredictor model(untrained_config());
  {
    torch::NoGradGuard no_grad;
    model->head->ptr<torch::nn::LinearImpl>(2)->bias.fill_(std::numeric_limits<float>::max());
  }
  const fs::path path = temp_file("overflow.pt");
  save_model_file(path, model, ModelMetadata{untrained_config(), "{}", {}});
  const auto overflowing = TransformerPredictor::load(path);
  fs::remove(path);
  const auto fast_overflow = overflowing->predict_many(group, plans);
  const auto torch_overflow = overflowing->predict_many_torch(group, plans);
  for (std::size_t m : {0, 2}) {
    EXPECT_EQ(fast_overflow[m].status, PredictionStatus::kNonFinite);
    EXPECT_EQ(torch_overflow[m].status, PredictionStatus::kNonFinite);
    EXPECT_EQ(fast_overflow[m].message, torch_overflow[m].message);
  }
}
