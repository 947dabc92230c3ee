// The AV policy of a config, with its models loaded (links the predictor; app_config.cpp does not, so the
// config loader's fuzz harness needs no libtorch).
#include "iaplan/experiment/app_config.hpp"
#include "iaplan/common/error.hpp"

namespace iaplan::experiment {

std::unique_ptr<sim::AvPolicy> make_policy(const AppConfig& config) {
  if (config.policy != "pipeline" || config.sim.encounter.mode != "av_hdv") {
    return nullptr;
  }
  const std::string& name = config.pipeline.predictor;
  const auto interactive = config.predictors.find(name);
  if (interactive == config.predictors.end()) {
    throw InputError(config.source + ": pipeline.predictor '" + name + "' is not an entry of predictors:");
  }
  auto learned = pipeline::load_predictor(name, interactive->second, config.training.threads);
  auto fallback = pipeline::load_predictor("cv", config.predictors.at("cv"));
  try {
    return std::make_unique<pipeline::PipelinePolicy>(config.pipeline, config.planner, config.mpc, config.sim.vehicle,
                                                      learned, fallback);
  } catch (const InputError& e) {
    throw InputError(config.source + ": " + e.what());
  }
}

}  // namespace iaplan::experiment
