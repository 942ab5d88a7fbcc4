// chaindyn/api/storage/atomic_file.hpp — durable writes: temp file + fsync + rename + fsync(dir).
// A crash at any point leaves either the old state or the complete new file, never a part.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace chaindyn::api {

// A failed file operation: what(), the path and strerror text; error(), the errno value
// (ENOSPC / EDQUOT: the disk is full, answered 507 by the callers).
class FileError : public std::runtime_error {
 public:
  FileError(const std::string& what, int error) : std::runtime_error(what), error_(error) {}
  int error() const noexcept { return error_; }

 private:
  int error_;
};
// True for the errno values of a full disk or an exhausted quota (ENOSPC, EDQUOT).
bool IsDiskFull(int error) noexcept;

// Writes `content` to `path` atomically (a temp file in the same folder, fsync, rename,
// fsync of the folder). Throws FileError (a std::runtime_error) with errno text on failure.
void WriteFileAtomic(const std::filesystem::path& path, std::string_view content);
// Replaces `path` with `content` atomically for concurrent readers (a temp file in the same
// folder, renamed over it) but not durably: nothing is fsynced, so after a crash the file may be
// missing, short or empty. For caches whose readers check what they read (the frame cache: a
// whole PNG ends with its IEND chunk) and can make the content again.
void WriteFileReplace(const std::filesystem::path& path, std::string_view content);
// Writes a file and fsyncs it (for files inside a temp folder that is renamed afterwards).
void WriteFileSynced(const std::filesystem::path& path, std::string_view content);
// fsync of a folder (makes renames and creations inside it durable).
void SyncDir(const std::filesystem::path& dir);
// Whole file, or false if it cannot be read.
bool ReadFile(const std::filesystem::path& path, std::string& out);
// The bytes of every regular file under `dir` (0 if it cannot be read; unreadable entries skipped).
std::uint64_t FolderBytes(const std::filesystem::path& dir);
// A random 128-bit hex token (ids, temp names).
std::string RandomHex(int bytes = 16);

// Removes the leftovers of writes cut by a crash: entries called ".tmp-*" or ".trash-*" in
// `root` and its sub-folders down to `max_depth` levels (0 = `root` itself only) whose newest
// modification time (over everything inside) is older than `min_age`. Younger ones may be
// another replica's write in progress and stay. Returns how many entries were removed; never
// throws (an unreadable folder is skipped).
std::size_t SweepStaleTemps(const std::filesystem::path& root, std::chrono::seconds min_age, int max_depth = 2);

}  // namespace chaindyn::api
