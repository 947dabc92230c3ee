#include "app/app_config.hpp"

#include <filesystem>

namespace iaplan::app {

AppConfig load_app_config(const std::string& path) {
  auto doc = path.empty() ? config::Document::empty() : config::Document::from_file(path);
  const std::string dir = path.empty() ? std::string() : std::filesystem::path(path).parent_path().string();
  return load_app_config(doc, dir.empty() ? "." : dir);
}

AppConfig load_app_config(config::Document& doc, const std::string& config_dir) {
  AppConfig out;
  auto root = doc.root();
  sim::load(root, out.sim, config_dir);
  plan::load(root.section("planner"), out.planner);
  control::load(root.section("mpc"), out.mpc);
  control::load(root.section("tune_mpc"), out.tune_mpc);
  predict::read_predictor_config(root.section("predictor"), out.predictor);
  predict::read_training_config(root.section("training"), out.training);
  doc.finish();
  out.source = doc.name();
  out.config_hash = doc.source_hash();
  return out;
}

}  // namespace iaplan::app
