// chaindyn/api/storage/archive.hpp — a description package uploaded whole: a .tar.gz or a .zip read from
// memory with libarchive, every entry checked before anything is written.
//
// Refused, each a 4xx problem naming the entry: a symbolic or hard link, a device, FIFO or
// socket; an absolute path, a '..' component, a backslash, a hidden component or any character
// outside [A-Za-z0-9_.+-] and '/'; more entries than max_files (413); an entry larger than
// max_entry_bytes, a total larger than max_total_bytes, or a total larger than max_ratio times
// the bytes sent (a zip bomb, or gzip around one), all counted while decompressing, so a bomb is stopped at
// the limit and never held whole (413); a corrupt archive (400). Folders are implied by paths.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace chaindyn::api {

struct ArchiveLimits {
  std::uint64_t max_total_bytes = 256ull << 20;  // all entries, decompressed
  std::uint64_t max_entry_bytes = 128ull << 20;  // one entry, decompressed
  std::size_t max_files = 4096;                  // regular-file entries
  double max_ratio = 200;                        // decompressed total / bytes on the wire
  // The bytes the client sent for the archive, when that is less than the archive itself (a
  // body sent with Content-Encoding: gzip is inflated before it is read as an archive: the
  // ratio counts against what was sent, or gzip around a zip of a stored padding file would
  // multiply it). 0: the archive's own size.
  std::uint64_t wire_bytes = 0;
};

struct ArchiveFile {
  std::string path;  // inside the archive, without a leading "./"
  std::string content;
};

// The regular files of the archive `bytes` (tar, optionally gzip/bzip2/xz-compressed, or zip).
// Throws ApiError (see above).
std::vector<ArchiveFile> ReadArchive(std::string_view bytes, const ArchiveLimits& limits);

}  // namespace chaindyn::api
