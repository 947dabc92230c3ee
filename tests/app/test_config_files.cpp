// The shipped configs load through the application's one loader; default.yaml restates the defaults of the
// planning, control and predictor stages.
#include "app/app_config.hpp"

#include <gtest/gtest.h>

using namespace iaplan;

TEST(ShippedConfigs, DefaultLoadsAndRestatesStageDefaults) {
  const app::AppConfig c = app::load_app_config(std::string(IAPLAN_CONFIG_DIR) + "/default.yaml");
  EXPECT_EQ(c.sim.encounter.mode, "av_hdv");
  EXPECT_NE(c.sim.scenario.sumocfg.find("highway_high.sumocfg"), std::string::npos);
  EXPECT_EQ(c.mpc.weight_y, control::MpcConfig{}.weight_y);
  EXPECT_EQ(c.mpc.horizon_steps, control::MpcConfig{}.horizon_steps);
  EXPECT_EQ(c.planner.lane_change_times_s, plan::PlannerConfig{}.lane_change_times_s);
  EXPECT_EQ(c.planner.safe_distance_m, plan::PlannerConfig{}.safe_distance_m);
  EXPECT_EQ(c.sim.vehicle.max_steer_rad, vehicle::VehicleParams{}.max_steer_rad);
  EXPECT_EQ(c.tune_mpc.max_evaluations, control::WeightSearchConfig{}.max_evaluations);
  EXPECT_EQ(c.predictor, predict::PredictorConfig{});
  EXPECT_EQ(c.training.epochs, predict::TrainingConfig{}.epochs);
  EXPECT_EQ(c.training.early_stopping_patience, predict::TrainingConfig{}.early_stopping_patience);
  EXPECT_DOUBLE_EQ(c.training.lr_decay_per_epoch, predict::TrainingConfig{}.lr_decay_per_epoch);
}

TEST(ShippedConfigs, HdvDatasetLoads) {
  const app::AppConfig c = app::load_app_config(std::string(IAPLAN_CONFIG_DIR) + "/hdv_dataset.yaml");
  EXPECT_EQ(c.sim.encounter.mode, "hdv_hdv");
  EXPECT_GT(c.sim.background.vehicles, 0);
}

TEST(ShippedConfigs, NgsimLikeHdvAndSimToRealLoad) {
  const app::AppConfig like = app::load_app_config(std::string(IAPLAN_CONFIG_DIR) + "/ngsim_like_hdv.yaml");
  EXPECT_EQ(like.sim.encounter.mode, "hdv_hdv");
  EXPECT_NE(like.sim.scenario.sumocfg.find("us101like.sumocfg"), std::string::npos);
  const app::AppConfig s2r = app::load_app_config(std::string(IAPLAN_CONFIG_DIR) + "/sim_to_real.yaml");
  predict::PredictorConfig teacher_like;  // the hint stage needs the teacher's architecture and step reference
  teacher_like.step_offset = "current_velocity";
  EXPECT_EQ(s2r.predictor, teacher_like);
  EXPECT_LT(s2r.training.epochs, predict::TrainingConfig{}.epochs);
}
