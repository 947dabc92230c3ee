// The shipped configs load through the application's one loader; default.yaml restates the code's defaults
// (one source of the defaults: the tests that run code defaults and the users who run default.yaml run the
// same planner), and the keys that must agree across sections do.
#include "iaplan/experiment/app_config.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/config/reader.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <regex>
#include <sstream>

using namespace iaplan;

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

// Every value of configs/default.yaml equals the code's default, except the ones listed here: what makes it
// the shipped experiment rather than a library default (the scenario and models it names, the pipeline
// policy with the student, the experiment's variant list). A change of a default must change both places.
TEST(ShippedConfigs, DefaultYamlRestatesEveryCodeDefault) {
  auto doc = config::Document::from_file(std::string(IAPLAN_CONFIG_DIR) + "/default.yaml");
  const experiment::AppConfig c = experiment::load_app_config(doc, IAPLAN_CONFIG_DIR);
  const std::vector<std::string> allowed_prefixes = {
      "policy:",                 // the library's default AV policy is the scripted one
      "pipeline.predictor:",     // the shipped student (the library default: teacher)
      "scenario.sumocfg:",       // a path relative to the config
      "experiment.scenarios",    // the two speed classes of the shipped highway
      "predictors.",             // the shipped model and calibration files
      "training.student_init:",  // the shipped student's start (teacher_decoder; the library default: Algorithm 1's
                                 // random)
  };
  std::vector<std::string> unexpected;
  for (const std::string& o : doc.overrides()) {
    const bool allowed = std::any_of(allowed_prefixes.begin(), allowed_prefixes.end(),
                                     [&](const std::string& p) { return o.rfind(p, 0) == 0; });
    if (!allowed) {
      unexpected.push_back(o);
    }
  }
  EXPECT_TRUE(unexpected.empty()) << [&] {
    std::string all;
    for (const auto& u : unexpected) all += "\n  " + u;
    return "configs/default.yaml differs from the code's defaults in:" + all;
  }();
  EXPECT_EQ(c.pipeline.predictor, "student");
}

// Keys that describe one quantity in two sections must agree: the MPC's braking fallback decelerates like
// the planner's, and the AV counts for the HDVs' response profile over the range in which the planner
// predicts them with the interactive model.
TEST(ShippedConfigs, LinkedKeysMustAgree) {
  std::string text = read_text(std::string(IAPLAN_CONFIG_DIR) + "/default.yaml");
  const std::string mpc =
      std::regex_replace(text, std::regex(R"(fallback_decel_mps2: 6\.0)"), "fallback_decel_mps2: 5.0");
  ASSERT_NE(mpc, text);
  auto doc = config::Document::from_string(mpc, "changed.yaml");
  try {
    experiment::load_app_config(doc, IAPLAN_CONFIG_DIR);
    ADD_FAILURE() << "a different mpc.fallback_decel_mps2 was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("mpc.fallback_decel_mps2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("planner.braking_decel_mps2"), std::string::npos) << e.what();
  }
  const std::string range =
      std::regex_replace(text, std::regex(R"(interaction_range_m: 60\.0)"), "interaction_range_m: 80.0");
  ASSERT_NE(range, text);
  auto doc2 = config::Document::from_string(range, "changed.yaml");
  try {
    experiment::load_app_config(doc2, IAPLAN_CONFIG_DIR);
    ADD_FAILURE() << "a different pipeline.interaction_range_m was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pipeline.interaction_range_m"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("av_response.range_m"), std::string::npos) << e.what();
  }
}

TEST(ShippedConfigs, DefaultLoadsAndRestatesStageDefaults) {
  const experiment::AppConfig c = experiment::load_app_config(std::string(IAPLAN_CONFIG_DIR) + "/default.yaml");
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

// configs/merge.yaml (issue 18): the forced merge, the planners that can and cannot read the HDVs' response,
// and one TOPSIS ranking that weighs going now against waiting.
TEST(ShippedConfigs, MergeLoadsWithTheInteractionVariants) {
  const experiment::AppConfig c = experiment::load_app_config(std::string(IAPLAN_CONFIG_DIR) + "/merge.yaml");
  EXPECT_EQ(c.sim.encounter.kind, "lane_end");
  EXPECT_NE(c.sim.scenario.sumocfg.find("merge_high.sumocfg"), std::string::npos);
  EXPECT_TRUE(c.planner.lane_change_priority);  // justified by the measured comparison in docs/results.md
  for (const char* v : {"with_uncertainty", "no_plan_input", "cv_predictor", "teacher", "sumo_driver"}) {
    EXPECT_NE(std::find(c.experiment.variants.begin(), c.experiment.variants.end(), v), c.experiment.variants.end())
        << v;
  }
  ASSERT_EQ(c.experiment.scenarios.size(), 2u);
}

TEST(ShippedConfigs, HdvDatasetLoads) {
  const experiment::AppConfig c = experiment::load_app_config(std::string(IAPLAN_CONFIG_DIR) + "/hdv_dataset.yaml");
  EXPECT_EQ(c.sim.encounter.mode, "hdv_hdv");
  EXPECT_GT(c.sim.background.vehicles, 0);
}

TEST(ShippedConfigs, NgsimLikeHdvAndSimToRealLoad) {
  const experiment::AppConfig like =
      experiment::load_app_config(std::string(IAPLAN_CONFIG_DIR) + "/ngsim_like_hdv.yaml");
  EXPECT_EQ(like.sim.encounter.mode, "hdv_hdv");
  EXPECT_NE(like.sim.scenario.sumocfg.find("us101like.sumocfg"), std::string::npos);
  const experiment::AppConfig s2r = experiment::load_app_config(std::string(IAPLAN_CONFIG_DIR) + "/sim_to_real.yaml");
  predict::PredictorConfig teacher_like;  // the hint stage needs the teacher's architecture and step reference
  teacher_like.step_offset = "current_velocity";
  EXPECT_EQ(s2r.predictor, teacher_like);
  EXPECT_LT(s2r.training.epochs, predict::TrainingConfig{}.epochs);
}

// The scene chain's configs (issue 20): the teacher population differs from hdv_dataset.yaml in its background
// traffic only, and the training config asks for the scene encoder with the teacher's step reference.
TEST(ShippedConfigs, SceneTeacherPopulationAndTrainingLoad) {
  const std::string dir = IAPLAN_CONFIG_DIR;
  const experiment::AppConfig base = experiment::load_app_config(dir + "/hdv_dataset.yaml");
  const experiment::AppConfig dense = experiment::load_app_config(dir + "/hdv_dataset_dense.yaml");
  EXPECT_EQ(dense.sim.encounter.mode, "hdv_hdv");
  EXPECT_GT(dense.sim.background.vehicles, base.sim.background.vehicles);
  EXPECT_LT(dense.sim.background.min_spacing_m, base.sim.background.min_spacing_m);
  EXPECT_EQ(dense.sim.encounter.kind, base.sim.encounter.kind);
  EXPECT_DOUBLE_EQ(dense.sim.encounter.follow_probability, base.sim.encounter.follow_probability);
  EXPECT_DOUBLE_EQ(dense.sim.encounter.cut_in_probability, base.sim.encounter.cut_in_probability);
  EXPECT_EQ(dense.sim.seed, base.sim.seed);
  const experiment::AppConfig scene = experiment::load_app_config(dir + "/teacher_training_scene.yaml");
  EXPECT_EQ(scene.predictor.neighbours, 8);
  EXPECT_EQ(scene.predictor.step_offset, "current_velocity");
  EXPECT_EQ(scene.training.student_init, "teacher_decoder");
  const experiment::AppConfig merge = experiment::load_app_config(dir + "/merge.yaml");
  const auto& v = merge.experiment.variants;
  EXPECT_NE(std::find(v.begin(), v.end(), "scene"), v.end());
}

// The merge encounter's HDV-HDV populations (issue 20): configs/merge.yaml's encounter, drivers and road with a
// SUMO-driven ego, once with Krauss drivers and once with EIDM drivers that have reaction times; the two differ
// in the drivers' model only.
TEST(ShippedConfigs, MergeHdvPopulationsAreTheMergeEncounterWithAnHdvEgo) {
  const std::string dir = IAPLAN_CONFIG_DIR;
  const experiment::AppConfig merge = experiment::load_app_config(dir + "/merge.yaml");
  const experiment::AppConfig krauss = experiment::load_app_config(dir + "/hdv_dataset_merge.yaml");
  const experiment::AppConfig eidm = experiment::load_app_config(dir + "/hdv_dataset_merge_eidm.yaml");
  EXPECT_EQ(merge.sim.encounter.mode, "av_hdv");
  for (const experiment::AppConfig* c : {&krauss, &eidm}) {
    EXPECT_EQ(c->sim.encounter.mode, "hdv_hdv");
    EXPECT_EQ(c->sim.encounter.kind, "lane_end");
    EXPECT_EQ(c->sim.scenario.sumocfg, merge.sim.scenario.sumocfg);
    EXPECT_DOUBLE_EQ(c->sim.encounter.lane_end.platoon_vehicles.min, merge.sim.encounter.lane_end.platoon_vehicles.min);
    EXPECT_DOUBLE_EQ(c->sim.encounter.lane_end.platoon_vehicles.max, merge.sim.encounter.lane_end.platoon_vehicles.max);
    EXPECT_DOUBLE_EQ(c->sim.encounter.lane_end.time_gap_s.max, merge.sim.encounter.lane_end.time_gap_s.max);
    EXPECT_DOUBLE_EQ(c->sim.encounter.gap_m.min, merge.sim.encounter.gap_m.min);
    EXPECT_DOUBLE_EQ(c->sim.driver.sigma.max, merge.sim.driver.sigma.max);
    EXPECT_DOUBLE_EQ(c->sim.driver.tau_s.min, merge.sim.driver.tau_s.min);
    EXPECT_DOUBLE_EQ(c->sim.encounter.target_response.contest_probability,
                     merge.sim.encounter.target_response.contest_probability);
    EXPECT_EQ(c->sim.seed, krauss.sim.seed);
  }
  EXPECT_EQ(krauss.sim.driver.car_following_model, "Krauss");
  EXPECT_EQ(eidm.sim.driver.car_following_model, "EIDM");
  EXPECT_DOUBLE_EQ(eidm.sim.driver.reaction_s.min, 0.7);
  EXPECT_DOUBLE_EQ(eidm.sim.driver.reaction_s.max, 1.5);
  EXPECT_EQ(krauss.sim.background.speed_changes.rate_per_s, 0.0);
  EXPECT_EQ(eidm.sim.background.speed_changes.rate_per_s, 0.0);
}

// The stop-and-go merge population is the EIDM one with a denser platoon, background traffic, and HDVs that brake
// and accelerate at random: every other key is hdv_dataset_merge_eidm.yaml's.
TEST(ShippedConfigs, MergeStopAndGoPopulationIsTheEidmMergeInDenseTrafficWithSpeedChanges) {
  const std::string dir = IAPLAN_CONFIG_DIR;
  const experiment::AppConfig eidm = experiment::load_app_config(dir + "/hdv_dataset_merge_eidm.yaml");
  const experiment::AppConfig stopgo = experiment::load_app_config(dir + "/hdv_dataset_merge_stopgo.yaml");
  const sim::SimConfig& e = eidm.sim;
  const sim::SimConfig& s = stopgo.sim;
  EXPECT_EQ(s.encounter.mode, "hdv_hdv");
  EXPECT_EQ(s.encounter.kind, "lane_end");
  EXPECT_EQ(s.scenario.sumocfg, e.scenario.sumocfg);
  EXPECT_EQ(s.driver.car_following_model, "EIDM");
  EXPECT_DOUBLE_EQ(s.driver.reaction_s.min, e.driver.reaction_s.min);
  EXPECT_DOUBLE_EQ(s.driver.reaction_s.max, e.driver.reaction_s.max);
  EXPECT_DOUBLE_EQ(s.driver.tau_s.min, e.driver.tau_s.min);
  EXPECT_DOUBLE_EQ(s.encounter.gap_m.min, e.encounter.gap_m.min);
  EXPECT_DOUBLE_EQ(s.encounter.lane_end.distance_m.max, e.encounter.lane_end.distance_m.max);
  EXPECT_DOUBLE_EQ(s.encounter.target_response.yield_probability, e.encounter.target_response.yield_probability);
  EXPECT_EQ(s.seed, e.seed);
  EXPECT_GT(s.encounter.lane_end.platoon_vehicles.min, e.encounter.lane_end.platoon_vehicles.max - 1e-9);
  EXPECT_LT(s.encounter.lane_end.time_gap_s.max, e.encounter.lane_end.time_gap_s.max);
  EXPECT_EQ(e.background.vehicles, 0);
  EXPECT_EQ(s.background.vehicles, 16);
  EXPECT_DOUBLE_EQ(s.background.span_m, e.background.span_m);
  EXPECT_DOUBLE_EQ(s.background.speed_changes.rate_per_s, 0.15);
  EXPECT_DOUBLE_EQ(s.background.speed_changes.brake_probability, 0.6);
}
