#pragma once
// The zip container of a model file, checked before libtorch reads it. Private to predict/; needs no torch,
// so the fuzzer runs it without libtorch (tests/fuzz/fuzz_model_file.cpp).

#include <cstddef>
#include <cstdint>
#include <string>

namespace iaplan::predict {

/// CRC-32 (the zip polynomial 0xEDB88320, reflected) of `size` bytes.
std::uint32_t crc32(const unsigned char* data, std::size_t size);

/// Checks the zip container of a model file: the end-of-central-directory record (and its zip64 form), every
/// central-directory entry and local header lies inside the file, and every stored (uncompressed) entry —
/// the weights, the metadata pickle — matches its CRC-32. libtorch 1.13 reads its archives with CRC checks
/// compiled out, so without this a flipped byte in the weights loads silently. Deflated entries (TorchScript
/// code) are range-checked only; libtorch inflates and parses them. Throws InputError naming `name`:
/// "model file 'NAME' is not a readable model archive (truncated or not a model file): ..." or
/// "model file 'NAME' is damaged: entry 'archive/data/3' fails its CRC-32 check ...".
void check_model_container(const std::string& bytes, const std::string& name);

}  // namespace iaplan::predict
