#include "iaplan/experiment/app_config.hpp"

#include "iaplan/common/error.hpp"

#include <cstdio>
#include <filesystem>

namespace iaplan::experiment {
namespace {

std::string format_g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

AppConfig load_app_config(const std::string& path) {
  auto doc = path.empty() ? config::Document::empty() : config::Document::from_file(path);
  const std::string dir = path.empty() ? std::string() : std::filesystem::path(path).parent_path().string();
  return load_app_config(doc, dir.empty() ? "." : dir);
}

AppConfig load_app_config(config::Document& doc, const std::string& config_dir) {
  AppConfig out;
  auto root = doc.root();
  sim::load(root, out.sim, config_dir);
  root.read("policy", out.policy, {"scripted", "pipeline", "sumo_driver"});
  pipeline::load(root.section("pipeline"), out.pipeline);
  out.predictors = pipeline::load_predictor_files(root.section("predictors"), config_dir);
  plan::load(root.section("planner"), out.planner);
  control::load(root.section("mpc"), out.mpc);
  control::load(root.section("tune_mpc"), out.tune_mpc);
  predict::read_predictor_config(root.section("predictor"), out.predictor);
  predict::read_training_config(root.section("training"), out.training);
  load_experiment(root, out.experiment, config_dir);
  if (out.policy == "pipeline" && out.predictors.count(out.pipeline.predictor) == 0) {
    root.section("pipeline").error("predictor", "the name of an entry of predictors: (or cv)");
  }
  // Keys that describe one quantity in two sections: they must agree (a default lives in one place).
  if (out.mpc.fallback_decel_mps2 != out.planner.braking_decel_mps2) {
    root.section("mpc").error("fallback_decel_mps2", "the same deceleration as planner.braking_decel_mps2 (" +
                                                         format_g(out.planner.braking_decel_mps2) +
                                                         "): both are the AV's braking fallback");
  }
  if (out.pipeline.interaction_range_m != out.sim.av_response.range_m) {
    root.section("pipeline")
        .error("interaction_range_m", "the same range as av_response.range_m (" +
                                          format_g(out.sim.av_response.range_m) +
                                          "): the HDVs that respond to the AV are the ones predicted as responding");
  }
  doc.finish();
  out.source = doc.name();
  out.config_hash = doc.source_hash();
  out.sim.metrics.safe_distance_m = out.planner.safe_distance_m;  // one S_saf for the planner and the metrics
  set_policy(out, out.policy, out.source + ": policy");
  return out;
}

void set_policy(AppConfig& config, const std::string& policy, const std::string& what) {
  if (policy != "scripted" && policy != "pipeline" && policy != "sumo_driver") {
    throw InputError(what + ": '" + policy + "' is not a policy (scripted, pipeline, sumo_driver)");
  }
  if (policy == "pipeline" && config.predictors.count(config.pipeline.predictor) == 0) {
    throw InputError(what + ": pipeline needs pipeline.predictor ('" + config.pipeline.predictor +
                     "') to name an entry of predictors: in " + config.source);
  }
  config.policy = policy;
  config.sim.encounter.av_driver = policy == "sumo_driver" ? "sumo" : "plant";
}

}  // namespace iaplan::experiment
