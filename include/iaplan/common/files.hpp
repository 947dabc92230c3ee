#pragma once
// File output that never leaves a half-written file under its final name.

#include <filesystem>
#include <string>

namespace iaplan {

/// Writes `contents` to `path` through a temporary file in the same directory and an atomic rename.
/// Creates parent directories. Throws std::runtime_error naming the path on failure.
void write_file_atomic(const std::filesystem::path& path, const std::string& contents);

/// Reads a whole file. Throws iaplan::InputError naming the path if it cannot be read.
std::string read_file(const std::filesystem::path& path);

/// FNV-1a 64-bit hash as 16 hex digits (checksums in manifests; not cryptographic).
std::string fnv1a_hex(const std::string& bytes);

}  // namespace iaplan
