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
/// central-directory entry and local header lies inside the file, and every entry matches its CRC-32 — the
/// stored ones (weights, metadata pickles) as they are, the deflated ones (TorchScript code, at most 16 MB
/// inflated) after inflating them with zlib. libtorch 1.13 reads its archives with CRC checks compiled out,
/// so without this a flipped byte in the weights loads silently. The stored pickles (data.pkl,
/// constants.pkl, *.debug_pkl) are walked opcode by opcode: every length they declare must fit in the entry,
/// because libtorch 1.13 allocates a declared length before reading it (gigabytes for a crafted file).
/// Throws InputError naming `name`:
/// "model file 'NAME' is not a readable model archive (truncated or not a model file): ..." or
/// "model file 'NAME' is damaged: entry 'archive/data/3' fails its CRC-32 check ...".
void check_model_container(const std::string& bytes, const std::string& name);

/// Runs every check of load_model_bytes (model.hpp) on a model file's bytes and discards the network: for
/// code that must not include torch (tests/fuzz/fuzz_model_file.cpp). Defined in model.cpp.
void check_model_bytes(const std::string& bytes, const std::string& name);

}  // namespace iaplan::predict
