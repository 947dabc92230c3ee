// Old (pairwise) model files predict exactly as before the scene encoder existed: every shipped model's
// predictions on fixed synthetic scenes against tests/golden/pairwise_predictions.json, recorded with the
// build before the scene encoder (commit 8074ec9). Both inference paths (Eigen, libtorch) are checked, and
// the pairwise model must not read the neighbour fields of a scene. Re-record (only for an intended change of
// the shipped models): IAPLAN_RECORD_GOLDEN=1 test_predict_model --gtest_filter=PairwiseGolden.*
#include "iaplan/common/files.hpp"
#include "iaplan/predict/dataset.hpp"
#include "iaplan/predict/transformer_predictor.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

using namespace iaplan;
using namespace iaplan::predict;

namespace {

namespace fs = std::filesystem;

const fs::path kGolden = fs::path(IAPLAN_SOURCE_DIR) / "tests" / "golden" / "pairwise_predictions.json";
const char* const kModels[] = {"teacher.pt",  "student.pt",       "no_plan.pt",
                               "finetune.pt", "student_merge.pt", "no_plan_merge.pt"};

std::vector<PredictionScene> golden_scenes() {
  SyntheticOptions options;
  options.episodes = 3;
  options.window_stride = 13;
  options.seed = 4242;
  const Dataset data = make_synthetic_dataset(options);
  std::vector<PredictionScene> scenes;
  for (std::int64_t i = 0; i < data.samples() && scenes.size() < 6; ++i) scenes.push_back(scene_of(data, i));
  return scenes;
}

std::vector<PlanPath> golden_plans(const PredictionScene& scene) {
  std::vector<PlanPath> plans;
  const RoadState& now = scene.av_history.back();
  for (int i = 0; i < 4; ++i) {
    const double accel = 1.0 * (i % 2 == 0 ? -1.0 : 1.0);
    const double lateral = i < 2 ? 0.0 : 3.5;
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

/// Every prediction of `results` flattened: scene, plan, step, (s, d).
std::vector<double> flatten(const std::vector<PredictionResult>& results) {
  std::vector<double> out;
  for (const auto& r : results) {
    EXPECT_TRUE(r.ok());
    for (const auto& path : r.hdv) {
      for (const auto& p : path) {
        out.push_back(p.s_m);
        out.push_back(p.d_m);
      }
    }
  }
  return out;
}

}  // namespace

TEST(PairwiseGolden, ShippedModelsPredictAsRecorded) {
  const std::vector<PredictionScene> scenes = golden_scenes();
  ASSERT_EQ(scenes.size(), 6u);
  const std::vector<PlanPath> plans = golden_plans(scenes[0]);
  nlohmann::json record = nlohmann::json::object();
  const bool recording = std::getenv("IAPLAN_RECORD_GOLDEN") != nullptr;
  const nlohmann::json golden = recording ? nlohmann::json() : nlohmann::json::parse(read_file(kGolden));
  for (const char* model : kModels) {
    const auto predictor = TransformerPredictor::load(fs::path(IAPLAN_SOURCE_DIR) / "models" / model);
    const std::vector<double> fast = flatten(predictor->predict_many(scenes, plans));
    const std::vector<double> torch_path = flatten(predictor->predict_many_torch(scenes, plans));
    ASSERT_EQ(fast.size(), torch_path.size());
    if (recording) {
      record[model] = fast;
      continue;
    }
    const std::vector<double> expected = golden.at(model).get<std::vector<double>>();
    ASSERT_EQ(fast.size(), expected.size()) << model;
    double worst_fast = 0.0, worst_torch = 0.0;
    for (std::size_t i = 0; i < fast.size(); ++i) {
      worst_fast = std::max(worst_fast, std::abs(fast[i] - expected[i]));
      worst_torch = std::max(worst_torch, std::abs(torch_path[i] - expected[i]));
    }
    EXPECT_LE(worst_fast, 1e-5) << model << ": the Eigen path moved from the recorded predictions";
    EXPECT_LE(worst_torch, 1e-4) << model << ": the libtorch path moved from the recorded predictions";
  }
  if (recording) write_file_atomic(kGolden, record.dump() + "\n");
}
