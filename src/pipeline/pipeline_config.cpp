// The pipeline's configuration readers: no predictor, planner or controller code, so the config loader's
// fuzz harness (tests/fuzz/fuzz_config.cpp) links them without libtorch.
#include "iaplan/config/reader.hpp"
#include "iaplan/pipeline/pipeline_policy.hpp"
#include "iaplan/pipeline/predictors.hpp"

#include <filesystem>

namespace iaplan::pipeline {
namespace {

constexpr const char* kConstantVelocity = "constant_velocity";

std::string resolve(const std::string& path, const std::string& dir) {
  if (path.empty() || path == kConstantVelocity || std::filesystem::path(path).is_absolute() || dir.empty()) {
    return path;
  }
  return (std::filesystem::path(dir) / path).lexically_normal().string();
}

}  // namespace

void load(config::Section section, PipelineConfig& c) {
  using config::Range;
  section.read("predictor", c.predictor);
  section.read("replan_period_s", c.replan_period_s, Range::closed(0.01, 5.0));
  section.read("interaction_range_m", c.interaction_range_m, Range::non_negative());
  section.read("perception_range_m", c.perception_range_m, Range::non_negative());
  section.read("desired_speed_factor", c.desired_speed_factor, Range::closed(0.1, 2.0));
  section.read("min_manoeuvre_time_s", c.min_manoeuvre_time_s, Range::closed(0.2, 10.0));
  section.read("plan_latency_steps", c.plan_latency_steps, Range::closed(0, 50));
  section.read("log_predictions", c.log_predictions, std::vector<std::string>{"nearest", "interactive"});
  if (c.perception_range_m < c.interaction_range_m) {
    section.error("perception_range_m", "at least interaction_range_m");
  }
}

std::map<std::string, PredictorFiles> load_predictor_files(config::Section section, const std::string& config_dir) {
  std::map<std::string, PredictorFiles> out;
  out["cv"] = PredictorFiles{};
  for (const std::string& name : section.keys()) {
    auto entry = section.section(name);
    PredictorFiles files = out[name];
    entry.read("model", files.model);
    entry.read("calibration", files.calibration);
    files.model = resolve(files.model, config_dir);
    files.calibration = resolve(files.calibration, config_dir);
    out[name] = files;
  }
  return out;
}

}  // namespace iaplan::pipeline
