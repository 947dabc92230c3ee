// Fuzzes the application's config loader: YAML text → config::Document → every stage's section reader →
// finish(). Bad text must end in iaplan::InputError; anything else escaping is a crash.
#include "iaplan/experiment/app_config.hpp"
#include "iaplan/common/error.hpp"
#include "iaplan/config/reader.hpp"

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    auto doc = iaplan::config::Document::from_string(text, "fuzz.yaml");
    iaplan::experiment::load_app_config(doc, "configs");
  } catch (const iaplan::InputError&) {
  }
  return 0;
}
