#include "app/app_config.hpp"

#include <filesystem>

namespace iaplan::app {

AppConfig load_app_config(const std::string& path) {
  AppConfig out;
  auto doc = path.empty() ? config::Document::empty() : config::Document::from_file(path);
  const std::string dir = path.empty() ? std::string() : std::filesystem::path(path).parent_path().string();
  auto root = doc.root();
  sim::load(root, out.sim, dir.empty() ? "." : dir);
  doc.finish();
  out.source = doc.name();
  out.config_hash = doc.source_hash();
  return out;
}

}  // namespace iaplan::app
