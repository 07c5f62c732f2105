#pragma once
// Whole files: atomic writes, and reads with one handling of a missing file.
#include <filesystem>
#include <string>
#include <span>
#include <string_view>

namespace twinrig::perception {

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so a reader
/// (or a killed run) never sees a half-written file. Creates missing parent folders.
/// @throws std::runtime_error naming the path when the write or the rename fails.
void atomic_write_file(const std::filesystem::path& path, std::span<const unsigned char> bytes);
void atomic_write_file(const std::filesystem::path& path, std::string_view text);

/// The whole file's bytes. @throws std::runtime_error "<path>: cannot open" when it is missing or unreadable.
std::string read_file(const std::filesystem::path& path);

/// The whole file's bytes, or "" when there is no such file (a file not written yet).
/// @throws std::runtime_error "<path>: cannot open" when it exists but cannot be read.
std::string read_file_or_empty(const std::filesystem::path& path);

}  // namespace twinrig::perception
