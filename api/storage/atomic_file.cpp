// chaindyn/api/storage/atomic_file.cpp
#include "api/storage/atomic_file.hpp"

#include "api/wire/problem.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>
#include <stdexcept>
#include <vector>

namespace chaindyn::api {

namespace {
[[noreturn]] void Fail(const std::string& what, const std::filesystem::path& p) {
  const int e = errno;
  throw FileError(what + " " + p.string() + ": " + std::strerror(e), e);
}

bool IsTempName(const std::string& name) { return name.rfind(".tmp-", 0) == 0 || name.rfind(".trash-", 0) == 0; }

// The newest modification time of `p` and everything inside it.
std::filesystem::file_time_type Newest(const std::filesystem::path& p) {
  std::error_code ec;
  auto newest = std::filesystem::last_write_time(p, ec);
  if (std::filesystem::is_directory(std::filesystem::symlink_status(p, ec)))
    for (auto it = std::filesystem::recursive_directory_iterator(p, ec); !ec && it != std::filesystem::end(it);
         it.increment(ec)) {
      std::error_code e2;
      const auto t = std::filesystem::last_write_time(it->path(), e2);
      if (!e2 && t > newest) newest = t;
    }
  return newest;
}

void Sweep(const std::filesystem::path& dir, std::filesystem::file_time_type cutoff, int depth_left, std::size_t& n) {
  std::error_code ec;
  std::vector<std::filesystem::path> subdirs;
  for (auto it = std::filesystem::directory_iterator(dir, ec); !ec && it != std::filesystem::end(it); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code e2;
    if (IsTempName(name)) {
      if (Newest(it->path()) < cutoff && std::filesystem::remove_all(it->path(), e2) > 0 && !e2) ++n;
    } else if (depth_left > 0 && it->is_directory(e2) && !it->is_symlink(e2)) {
      subdirs.push_back(it->path());
    }
  }
  for (const auto& d : subdirs) Sweep(d, cutoff, depth_left - 1, n);
}
}  // namespace

bool IsDiskFull(int error) noexcept { return error == ENOSPC || error == EDQUOT; }

std::size_t SweepStaleTemps(const std::filesystem::path& root, std::chrono::seconds min_age, int max_depth) {
  std::size_t n = 0;
  // file_time_type's clock is not system_clock in C++17 terms; "now" on its own clock.
  const auto cutoff = std::filesystem::file_time_type::clock::now() - min_age;
  try {
    Sweep(root, cutoff, max_depth, n);
  } catch (const std::exception&) {
    // best effort: a leftover that cannot be removed is harmless (never listed)
  }
  return n;
}

namespace {
void WriteFd(const std::filesystem::path& path, std::string_view content, bool sync) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) Fail("cannot create", path);
  const char* p = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t w = ::write(fd, p, left);
    if (w < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      errno = e;
      Fail("cannot write", path);
    }
    p += w;
    left -= static_cast<std::size_t>(w);
  }
  if (sync && ::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    errno = e;
    Fail("cannot fsync", path);
  }
  if (::close(fd) != 0) Fail("cannot close", path);
}
}  // namespace

void WriteFileSynced(const std::filesystem::path& path, std::string_view content) { WriteFd(path, content, true); }

void WriteFileReplace(const std::filesystem::path& path, std::string_view content) {
  const std::filesystem::path tmp = path.parent_path() / (".tmp-" + RandomHex(8) + "-" + path.filename().string());
  try {
    WriteFd(tmp, content, false);
    std::filesystem::rename(tmp, path);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

void SyncDir(const std::filesystem::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) Fail("cannot open folder", dir);
  ::fsync(fd);  // some file systems refuse fsync on folders; the rename is still atomic
  ::close(fd);
}

void WriteFileAtomic(const std::filesystem::path& path, std::string_view content) {
  const std::filesystem::path tmp = path.parent_path() / (".tmp-" + RandomHex(8) + "-" + path.filename().string());
  try {
    WriteFileSynced(tmp, content);
    std::filesystem::rename(tmp, path);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
  SyncDir(path.parent_path());
}

bool ReadFile(const std::filesystem::path& path, std::string& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  in.seekg(0, std::ios::end);
  const auto size = in.tellg();
  if (size < 0) return false;
  out.resize(static_cast<std::size_t>(size));
  in.seekg(0);
  in.read(out.data(), size);
  return static_cast<bool>(in) || in.eof();
}

std::uint64_t FolderBytes(const std::filesystem::path& dir) {
  std::uint64_t sum = 0;
  std::error_code ec;
  for (std::filesystem::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code e2;
    if (it->is_regular_file(e2)) sum += it->file_size(e2);
  }
  return sum;
}

std::string RandomHex(int bytes) {
  static thread_local std::mt19937_64 rng([] {
    std::random_device rd;
    return (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
  }());
  static const char* hex = "0123456789abcdef";
  std::string s;
  for (int i = 0; i < bytes; ++i) {
    const auto b = static_cast<unsigned>(rng() & 0xff);
    s += hex[b >> 4];
    s += hex[b & 15];
  }
  return s;
}

ApiError StorageError(int error, const std::string& what) {
  const std::string why = std::strerror(error);
  if (IsDiskFull(error))
    return ApiError(507, "storage", "insufficient storage", what + " could not be stored: the data dir is full (" + why + ")");
  return ApiError(503, "storage", "storage unavailable", what + " could not be stored (" + why + ")");
}

}  // namespace chaindyn::api
