// chaindyn/api/storage/archive.cpp
#include "api/storage/archive.hpp"

#include <archive.h>
#include <archive_entry.h>

#include <algorithm>
#include <memory>
#include <set>

#include "api/wire/problem.hpp"

namespace chaindyn::api {

namespace {

// A path of safe components: relative, no "..", no hidden names, portable characters.
bool SafeEntryPath(const std::string& p) {
  if (p.empty() || p.size() > 1024 || p[0] == '/') return false;
  std::size_t start = 0;
  while (start < p.size()) {
    std::size_t end = p.find('/', start);
    if (end == std::string::npos) end = p.size();
    const std::string part = p.substr(start, end - start);
    if (part.empty() || part[0] == '.') return false;
    for (char c : part)
      if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
            c == '.' || c == '+'))
        return false;
    start = end + 1;
  }
  return true;
}

std::string Normalised(std::string p) {
  while (p.rfind("./", 0) == 0) p.erase(0, 2);
  while (!p.empty() && p.back() == '/') p.pop_back();
  return p;
}

[[noreturn]] void Refuse(const std::string& entry, const std::string& why) {
  throw Invalid("", "archive entry \"" + entry + "\": " + why);
}

[[noreturn]] void TooBig(const std::string& entry, const std::string& why, const char* limit, double value) {
  throw LimitExceeded("", "archive entry \"" + entry + "\": " + why, limit, value);
}

// Reads one entry's data, counting against the limits as it decompresses.
std::string ReadEntry(archive* a, const std::string& name, std::uint64_t& total, const ArchiveLimits& limits,
                      double ratio_cap) {
  std::string content;
  char buf[64 * 1024];
  for (;;) {
    const la_ssize_t got = archive_read_data(a, buf, sizeof buf);
    if (got == 0) break;
    if (got < 0) Refuse(name, std::string("cannot be read: ") + archive_error_string(a));
    content.append(buf, static_cast<std::size_t>(got));
    total += static_cast<std::uint64_t>(got);
    if (content.size() > limits.max_entry_bytes)
      TooBig(name, "larger than the limit of " + std::to_string(limits.max_entry_bytes) + " bytes", "max-archive-entry-bytes",
             static_cast<double>(limits.max_entry_bytes));
    if (total > limits.max_total_bytes)
      TooBig(name, "the archive unpacks to more than the limit of " + std::to_string(limits.max_total_bytes) + " bytes",
             "max-archive-bytes", static_cast<double>(limits.max_total_bytes));
    if (static_cast<double>(total) > ratio_cap)
      TooBig(name, "the archive unpacks to more than " + std::to_string(static_cast<int>(limits.max_ratio)) +
                       " times its size (a compression bomb?)",
             "max-archive-ratio", limits.max_ratio);
  }
  return content;
}

}  // namespace

std::vector<ArchiveFile> ReadArchive(std::string_view bytes, const ArchiveLimits& limits) {
  std::unique_ptr<archive, decltype(&archive_read_free)> a(archive_read_new(), archive_read_free);
  archive_read_support_filter_gzip(a.get());
  archive_read_support_filter_bzip2(a.get());
  archive_read_support_filter_xz(a.get());
  archive_read_support_format_tar(a.get());
  archive_read_support_format_zip(a.get());
  if (archive_read_open_memory(a.get(), bytes.data(), bytes.size()) != ARCHIVE_OK)
    throw Invalid("", std::string("the body is not a .tar.gz or .zip archive: ") + archive_error_string(a.get()));
  // Against the bytes sent: the smaller of the archive and what came on the wire, with a floor
  // of 4 KiB (an archive smaller than that may still unpack to max_ratio x 4 KiB).
  const std::uint64_t sent =
      limits.wire_bytes > 0 ? std::min<std::uint64_t>(limits.wire_bytes, bytes.size()) : bytes.size();
  const double ratio_cap = limits.max_ratio * static_cast<double>(std::max<std::uint64_t>(sent, 4096));
  std::vector<ArchiveFile> files;
  std::vector<std::string> folder_entries;
  std::uint64_t total = 0;
  archive_entry* e = nullptr;
  for (;;) {
    const int rc = archive_read_next_header(a.get(), &e);
    if (rc == ARCHIVE_EOF) break;
    if (rc < ARCHIVE_WARN)
      throw Invalid("", std::string("the archive is corrupt: ") + archive_error_string(a.get()));
    const char* raw = archive_entry_pathname(e);
    const std::string name = raw ? raw : "";
    const std::string path = Normalised(name);
    if (archive_entry_hardlink(e)) Refuse(name, "hard links are not accepted");
    const auto type = archive_entry_filetype(e);
    if (type == AE_IFLNK) Refuse(name, "symbolic links are not accepted");
    if (type == AE_IFDIR) {
      if (!path.empty() && !SafeEntryPath(path)) Refuse(name, "not a safe relative path (absolute, '..' or hidden)");
      if (!path.empty()) folder_entries.push_back(path);
      continue;
    }
    if (type != AE_IFREG) Refuse(name, "only regular files and folders are accepted");
    if (!SafeEntryPath(path)) Refuse(name, "not a safe relative path (absolute, '..' or hidden)");
    if (files.size() >= limits.max_files)
      TooBig(name, "the archive has more than the limit of " + std::to_string(limits.max_files) + " files",
             "max-archive-files", static_cast<double>(limits.max_files));
    files.push_back({path, ReadEntry(a.get(), name, total, limits, ratio_cap)});
  }
  // A path cannot be a file and a folder at once ("pkg/a" beside "pkg/a/b", in either order, or
  // beside a folder entry "pkg/a/"): writing the second would fail on the first.
  std::set<std::string> folders(folder_entries.begin(), folder_entries.end());
  for (const ArchiveFile& f : files)
    for (std::size_t slash = f.path.find('/'); slash != std::string::npos; slash = f.path.find('/', slash + 1))
      folders.insert(f.path.substr(0, slash));
  for (const ArchiveFile& f : files)
    if (folders.count(f.path))
      Refuse(f.path,
             "is a file, and a folder of other entries too (\"" + f.path + "/...\"): a path is one or the other");
  return files;
}

}  // namespace chaindyn::api
