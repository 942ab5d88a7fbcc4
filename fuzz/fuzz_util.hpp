// chaindyn/fuzz/fuzz_util.hpp — helpers shared by the libFuzzer targets (fuzz/*.cpp).
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

namespace chaindyn::fuzz {

// A private temporary folder for one fuzzer process, removed at exit. Prefers /dev/shm (tmpfs:
// the per-input file writes of the mesh fuzzers then never touch a disk).
class TempDir {
 public:
  TempDir() {
    std::error_code ec;
    const char* env = std::getenv("TMPDIR");
    std::filesystem::path root = std::filesystem::is_directory("/dev/shm", ec) ? "/dev/shm" : (env ? env : "/tmp");
    std::string tmpl = (root / "chaindyn-fuzz-XXXXXX").string();
    if (!mkdtemp(tmpl.data())) {
      std::perror("mkdtemp");
      std::abort();
    }
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline void WriteFile(const std::filesystem::path& file, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) {
    std::perror("write");
    std::abort();
  }
}

// A violated invariant of a result the loader accepted: a bug even though nothing crashed.
[[noreturn]] inline void Fail(const char* what) {
  std::fprintf(stderr, "fuzz invariant violated: %s\n", what);
  std::abort();
}

}  // namespace chaindyn::fuzz
