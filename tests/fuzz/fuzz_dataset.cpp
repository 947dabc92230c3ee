// Fuzzes the predictor dataset reader from memory. Input: a 4-byte little-endian length L, then L bytes of
// meta.json, then the bytes of samples.f32 (tests/fuzz/make_seeds.py writes seeds in this form).
#include "iaplan/common/error.hpp"
#include "iaplan/predict/dataset.hpp"

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) {
    return 0;
  }
  const std::size_t meta_size = static_cast<std::size_t>(data[0]) | static_cast<std::size_t>(data[1]) << 8 |
                                static_cast<std::size_t>(data[2]) << 16 | static_cast<std::size_t>(data[3]) << 24;
  if (meta_size > size - 4) {
    return 0;
  }
  const std::string meta(reinterpret_cast<const char*>(data) + 4, meta_size);
  const std::string samples(reinterpret_cast<const char*>(data) + 4 + meta_size, size - 4 - meta_size);
  try {
    const iaplan::predict::Dataset d = iaplan::predict::parse_dataset(meta, samples, "meta.json", "samples.f32");
    for (std::int64_t i = 0; i < d.samples(); ++i) {  // what training and evaluation read of each record
      iaplan::predict::scene_of(d, i);
      iaplan::predict::target_future_of(d, i);
    }
    if (!d.episodes.empty()) {
      iaplan::predict::select_episodes(d, {static_cast<int>(d.episodes.size()) - 1});
    }
  } catch (const iaplan::InputError&) {
  }
  return 0;
}
