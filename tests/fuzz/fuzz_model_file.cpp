// Fuzzes the model file loader: the bytes of a model file → check_model_container (zip structure, CRC-32
// of stored entries) → libtorch's archive reader → architecture entry → network → weights and shapes.
// Random mutations of a model rarely keep every CRC-32 right, so most inputs end in the container check;
// with IAPLAN_FUZZ_RESTAMP_CRC set (an environment variable), the harness first rewrites the CRC fields of
// the central directory to match the mutated entries, so that mutations reach libtorch and our checks after
// it.
#include "predict/model_archive.hpp"

#include "iaplan/common/error.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

namespace {

std::uint64_t le(const std::string& b, std::size_t at, int width) {
  std::uint64_t v = 0;
  for (int i = width - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b[at + static_cast<std::size_t>(i)]);
  return v;
}

/// Sets each stored central-directory entry's CRC-32 to that of its data, where the structure allows it.
void restamp_crc(std::string& b) {
  if (b.size() < 22) return;
  const std::size_t eocd = b.size() - 22;
  if (le(b, eocd, 4) != 0x06054b50) return;
  std::size_t pos = le(b, eocd + 16, 4);
  const std::size_t entries = le(b, eocd + 10, 2);
  for (std::size_t i = 0; i < entries && pos + 46 <= eocd && le(b, pos, 4) == 0x02014b50; ++i) {
    const std::size_t size = le(b, pos + 20, 4);
    const std::size_t local = le(b, pos + 42, 4);
    if (le(b, pos + 10, 2) == 0 && local + 30 <= b.size()) {
      const std::size_t data = local + 30 + le(b, local + 26, 2) + le(b, local + 28, 2);
      if (data <= b.size() && size <= b.size() - data) {
        const std::uint32_t crc = iaplan::predict::crc32(reinterpret_cast<const unsigned char*>(b.data()) + data, size);
        for (int k = 0; k < 4; ++k) b[pos + 16 + static_cast<std::size_t>(k)] = static_cast<char>(crc >> (8 * k));
      }
    }
    pos += 46 + le(b, pos + 28, 2) + le(b, pos + 30, 2) + le(b, pos + 32, 2);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool restamp = std::getenv("IAPLAN_FUZZ_RESTAMP_CRC") != nullptr;
  std::string bytes(reinterpret_cast<const char*>(data), size);
  if (restamp) restamp_crc(bytes);
  try {
    iaplan::predict::check_model_bytes(bytes, "fuzz.pt");
  } catch (const iaplan::InputError&) {
  }
  return 0;
}
