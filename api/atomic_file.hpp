// chaindyn/api/atomic_file.hpp — durable writes: temp file + fsync + rename + fsync(dir).
// A crash at any point leaves either the old state or the complete new file, never a part.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace chaindyn::api {

// Writes `content` to `path` atomically (a temp file in the same folder, fsync, rename,
// fsync of the folder). Throws std::runtime_error with errno text on failure.
void WriteFileAtomic(const std::filesystem::path& path, std::string_view content);
// Writes a file and fsyncs it (for files inside a temp folder that is renamed afterwards).
void WriteFileSynced(const std::filesystem::path& path, std::string_view content);
// fsync of a folder (makes renames and creations inside it durable).
void SyncDir(const std::filesystem::path& dir);
// Whole file, or false if it cannot be read.
bool ReadFile(const std::filesystem::path& path, std::string& out);
// A random 128-bit hex token (ids, temp names).
std::string RandomHex(int bytes = 16);

}  // namespace chaindyn::api
