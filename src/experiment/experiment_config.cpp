#include "iaplan/experiment/experiment_config.hpp"

#include "iaplan/config/reader.hpp"

#include <filesystem>

namespace iaplan::experiment {
namespace {

namespace fs = std::filesystem;

std::map<std::string, VariantSpec> built_in_variants() {
  return {
      {"with_uncertainty", {"pipeline", "", true}},
      {"without_uncertainty", {"pipeline", "", false}},
      {"cv_predictor", {"pipeline", "cv", true}},
      {"no_plan_input", {"pipeline", "no_plan", true}},
      {"teacher", {"pipeline", "teacher", true}},
      {"student", {"pipeline", "student", true}},
      {"finetune", {"pipeline", "finetune", true}},
      {"sumo_driver", {"sumo_driver", "", false}},
      {"scripted", {"scripted", "", false}},
      {"scene", {"pipeline", "scene", true}},  // the scene encoder (issue 20): predictors.scene
  };
}

}  // namespace

std::vector<ScenarioSpec> load_road_set(const std::string& path) {
  config::Document doc = config::Document::from_file(path);
  config::Section root = doc.root();
  std::string description;
  root.read("description", description);
  config::Section roads = root.section("roads");
  std::vector<ScenarioSpec> out;
  for (const std::string& name : roads.keys()) {
    ScenarioSpec s;
    s.speed_class = name;
    roads.read(name, s.sumocfg);
    if (fs::path(s.sumocfg).is_relative()) {
      s.sumocfg = (fs::path(path).parent_path() / s.sumocfg).lexically_normal().string();
    }
    if (!fs::exists(s.sumocfg)) {
      roads.error(name, "the path of an existing .sumocfg ('" + s.sumocfg + "' does not exist)");
    }
    out.push_back(s);
  }
  if (out.empty()) {
    root.error("roads", "a mapping of road names to .sumocfg files with at least one road");
  }
  doc.finish();
  return out;
}

void load_experiment(config::Section root, ExperimentConfig& c, const std::string& config_dir) {
  using config::Range;
  c.definitions = built_in_variants();
  auto ex = root.section("experiment");
  ex.read("variants", c.variants);
  ex.read("reference_variant", c.reference_variant);
  ex.read("bootstrap_resamples", c.bootstrap_resamples, Range::closed(10, 1000000));
  ex.read("bootstrap_seed", c.bootstrap_seed);
  auto scenarios = ex.section("scenarios");
  for (const std::string& name : scenarios.keys()) {
    ScenarioSpec s;
    s.speed_class = name;
    scenarios.read(name, s.sumocfg);
    if (!s.sumocfg.empty() && fs::path(s.sumocfg).is_relative()) {
      s.sumocfg = (fs::path(config_dir) / s.sumocfg).lexically_normal().string();
    }
    c.scenarios.push_back(s);
  }
  auto defs = root.section("variants");
  for (const std::string& name : defs.keys()) {
    auto d = defs.section(name);
    VariantSpec v = c.definitions.count(name) ? c.definitions[name] : VariantSpec{};
    d.read("policy", v.policy, {"pipeline", "scripted", "sumo_driver"});
    d.read("predictor", v.predictor);
    d.read("use_uncertainty", v.use_uncertainty);
    c.definitions[name] = v;
  }
  for (std::size_t i = 0; i < c.variants.size(); ++i) {
    if (c.definitions.count(c.variants[i]) == 0) {
      ex.error("variants",
               "names of built-in variants or of entries of variants: ('" + c.variants[i] + "' is neither)");
    }
  }
}

}  // namespace iaplan::experiment
