#include "iaplan/common/error.hpp"
#include "iaplan/predict/evaluation.hpp"
#include "iaplan/predict/metrics.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>

using namespace iaplan;
using namespace iaplan::predict;

namespace {

/// Two samples. Sample 0: the target accelerates at 1 m/s² from 10 m/s (its last two history velocities are
/// 9.8 and 10 m/s). Sample 1: constant velocity 20 m/s with lateral 0.5 m/s.
Dataset hand_dataset() {
  Dataset data;
  data.episodes.push_back({"hand", 0, 2, "hdv_hdv"});
  data.records.assign(2 * layout::kRecordFloats, 0.0f);
  for (int i = 0; i < 2; ++i) {
    PredictionScene scene;
    PredictedPath truth;
    for (int h = 0; h < kHistoryPoints; ++h) {
      const double t = (h - (kHistoryPoints - 1)) * kPredictorStep_s;
      scene.hdv_history_valid[h] = scene.av_history_valid[h] = true;
      if (i == 0) {
        scene.hdv_history[h] = {10.0 * t + 0.5 * t * t, 1.75, 10.0 + t, 0.0};
      } else {
        scene.hdv_history[h] = {20.0 * t, 2.0 + 0.5 * t, 20.0, 0.5};
      }
    }
    for (int k = 0; k < kHorizonPoints; ++k) {
      const double t = (k + 1) * kPredictorStep_s;
      truth[k] = i == 0 ? RoadPoint2{10.0 * t + 0.5 * t * t, 1.75} : RoadPoint2{20.0 * t, 2.0 + 0.5 * t};
    }
    write_record(scene, PlanPath{}, truth, {0, 0, 0, 0}, data.records.data() + i * layout::kRecordFloats);
  }
  return data;
}

}  // namespace

TEST(Metrics, ConstantVelocityMatchesHandComputation) {
  const Dataset data = hand_dataset();
  const auto table = evaluate_baselines(data);
  ASSERT_EQ(table.rows.size(), 2u);
  EXPECT_EQ(table.rows[0].first, "constant_velocity");
  const TrajectoryMetrics& cv = table.rows[0].second;
  // Sample 0 error at step k is a t²/2 = 0.02 k² m; sample 1 error is 0.
  // ADE = (0.02 · Σk² / 25) / 2 = (0.02 · 5525 / 25) / 2 = 2.21 m; FDE = 12.5 / 2 = 6.25 m.
  EXPECT_EQ(cv.samples, 2);
  EXPECT_NEAR(cv.ade_m, 2.21, 1e-4);
  EXPECT_NEAR(cv.fde_m, 6.25, 1e-4);
  // At 1 s (k = 5): FDE = 0.5/2; RMSE = sqrt(0.5²/2); ADE over k = 1..5: 0.02·55/5/2 = 0.11.
  EXPECT_NEAR(cv.fde_at_s[0], 0.25, 1e-5);
  EXPECT_NEAR(cv.rmse_at_s[0], std::sqrt(0.125), 1e-5);
  EXPECT_NEAR(cv.ade_at_s[0], 0.11, 1e-5);
  EXPECT_NEAR(cv.rmse_at_s[4], std::sqrt(12.5 * 12.5 / 2), 1e-4);
  EXPECT_NEAR(cv.ade_at_s[4], cv.ade_m, 1e-12);
}

TEST(Metrics, ConstantAccelerationIsExactForConstantAcceleration) {
  const auto table = evaluate_baselines(hand_dataset());
  const TrajectoryMetrics& ca = table.rows[1].second;
  EXPECT_EQ(table.rows[1].first, "constant_acceleration");
  EXPECT_NEAR(ca.ade_m, 0.0, 1e-4);
  EXPECT_NEAR(ca.fde_m, 0.0, 1e-4);
}

TEST(Metrics, EmptyAccumulatorIsZero) {
  MetricsAccumulator acc;
  const auto m = acc.result();
  EXPECT_EQ(m.samples, 0);
  EXPECT_EQ(m.ade_m, 0.0);
}

TEST(Metrics, JsonHasTheDocumentedKeys) {
  const auto json = nlohmann::json::parse(to_json(evaluate_baselines(hand_dataset())));
  for (const char* model : {"constant_velocity", "constant_acceleration"}) {
    const auto& m = json.at("models").at(model);
    for (const char* key : {"ade_m", "fde_m", "samples"}) EXPECT_TRUE(m.contains(key)) << model << " " << key;
    for (const char* key : {"ade_at_s", "fde_at_s", "rmse_at_s"}) {
      for (const char* s : {"1", "2", "3", "4", "5"}) EXPECT_TRUE(m.at(key).contains(s)) << key << s;
    }
  }
  EXPECT_NEAR(json["models"]["constant_velocity"]["fde_m"].get<double>(), 6.25, 1e-4);
  const std::string md = to_markdown(evaluate_baselines(hand_dataset()));
  EXPECT_NE(md.find("| constant_velocity | 2 | 2.210 | 6.250 |"), std::string::npos) << md;
}

TEST(Metrics, ModelSpecParsing) {
  EXPECT_EQ(parse_model_spec("teacher=a/b.pt").name, "teacher");
  EXPECT_EQ(parse_model_spec("teacher=a/b.pt").file, "a/b.pt");
  EXPECT_THROW(parse_model_spec("teacher"), InputError);
  EXPECT_THROW(parse_model_spec("=x"), InputError);
  EXPECT_THROW(parse_model_spec("constant_velocity=x"), InputError);
}
