// chaindyn-meshconv: converts one mesh file to the chaindyn triangle format (meshconv/format.hpp).
//
//   chaindyn-meshconv [--max-triangles N] [--max-memory-mb N] [--max-cpu-s N]
//                     [--max-output-mb N] [--max-input-mb N] [--collada-up-axis ignore|honour] INPUT
//
// Run with its working directory a private folder holding INPUT and the files beside it it may
// read (an OBJ's .mtl files). It confines itself (meshconv/confine.hpp), reads the folder's
// regular files into memory, enters its system-call filter, converts, and writes the converted
// bytes to stdout (a file: RLIMIT_FSIZE caps it). stderr carries one line per message:
// "warning: TEXT" and, on failure, "error: TEXT". Exit status 0: converted; 2: refused (the
// error line says why); 64: bad usage; 70: the confinement could not be set up.
//
// `--check-confinement` (for tests): confines itself as usual, prints its limits and open
// descriptors to stdout, enters the filter and then tries to open "." (which must kill it with
// SIGSYS).
#include <dirent.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include "meshconv/confine.hpp"
#include "meshconv/format.hpp"
#include "meshconv/import.hpp"

#ifdef CHAINDYN_SANITIZE
// LeakSanitizer's exit-time scan stops the process's threads with clone and ptrace, which the
// system-call filter forbids: the converter's own leak check is off (the fuzz targets and the
// in-process importer tests check the importer for leaks).
extern "C" const char* __asan_default_options() { return "detect_leaks=0"; }
#endif

namespace {
using namespace chaindyn::meshconv;

void WriteAll(int fd, const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) _exit(2);
    p += w, n -= static_cast<std::size_t>(w);
  }
}

void Message(const char* kind, const std::string& text) {
  std::string line = std::string(kind) + ": ";
  for (char c : text) line += (c == '\n' || c == '\r') ? ' ' : c;  // one message, one line
  line += '\n';
  WriteAll(2, line.data(), line.size());
}

[[noreturn]] void Fail(const std::string& text, int status = 2) {
  Message("error", text);
  _exit(status);
}

struct Args {
  bool check_confinement = false;
  std::string input;
  ImportLimits import;
  Confinement confine;
  std::uint64_t max_input_bytes = 128ull << 20;
};

std::uint64_t Number(const char* flag, const char* s) {
  std::uint64_t v = 0;
  const char* end = s + std::strlen(s);
  auto [p, ec] = std::from_chars(s, end, v);
  if (ec != std::errc() || p != end || v == 0) Fail(std::string(flag) + " needs a positive integer", 64);
  return v;
}

ColladaUpAxis UpAxis(const std::string& v) {
  if (v != "honour" && v != "ignore") Fail("--collada-up-axis is honour or ignore", 64);
  return v == "honour" ? ColladaUpAxis::kHonour : ColladaUpAxis::kIgnore;
}

Args Parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    if (f == "--check-confinement") {
      a.check_confinement = true;
      continue;
    }
    if (f.rfind("--", 0) == 0 && i + 1 >= argc) Fail(f + " needs a value", 64);
    if (f == "--max-triangles") a.import.max_triangles = Number(argv[i], argv[i + 1]), ++i;
    else if (f == "--max-memory-mb") a.confine.max_memory_bytes = Number(argv[i], argv[i + 1]) << 20, ++i;
    else if (f == "--max-cpu-s") a.confine.max_cpu_seconds = Number(argv[i], argv[i + 1]), ++i;
    else if (f == "--max-output-mb") a.confine.max_output_bytes = Number(argv[i], argv[i + 1]) << 20, ++i;
    else if (f == "--max-input-mb") a.max_input_bytes = Number(argv[i], argv[i + 1]) << 20, ++i;
    else if (f == "--collada-up-axis") a.import.collada_up_axis = UpAxis(argv[i + 1]), ++i;
    else if (f.rfind("--", 0) == 0) Fail("unknown flag " + f, 64);
    else if (a.input.empty()) a.input = f;
    else Fail("one input file only", 64);
  }
  if (a.check_confinement) return a;
  if (a.input.empty() || a.input.find('/') != std::string::npos || a.input[0] == '.')
    Fail("usage: chaindyn-meshconv [flags] INPUT (a file name in the working directory)", 64);
  return a;
}

// The input and, for an OBJ, the .mtl files of the working directory: regular files only
// (symbolic links are not followed), within the input byte budget.
std::vector<InputFile> ReadInputs(const Args& a) {
  const bool obj = a.input.size() > 4 && strcasecmp(a.input.c_str() + a.input.size() - 4, ".obj") == 0;
  std::vector<std::string> names{a.input};
  if (obj) {
    DIR* dir = opendir(".");
    if (!dir) Fail(std::string("cannot list the working directory: ") + std::strerror(errno));
    for (dirent* e; (e = readdir(dir)) != nullptr;) {
      const std::size_t n = std::strlen(e->d_name);
      if (n > 4 && strcasecmp(e->d_name + n - 4, ".mtl") == 0 && e->d_name != a.input) names.emplace_back(e->d_name);
    }
    closedir(dir);
  }
  std::vector<InputFile> files;
  std::uint64_t total = 0;
  for (const std::string& name : names) {
    const int fd = open(name.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
    if (fd < 0) Fail("cannot open '" + name + "': " + std::strerror(errno));
    struct stat st {};
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) Fail("'" + name + "' is not a regular file");
    if (name == a.input && a.input.size() > 4 && strcasecmp(a.input.c_str() + a.input.size() - 4, ".stl") == 0) {
      char head[84];
      const ssize_t got = pread(fd, head, sizeof head, 0);
      CheckStlHeader(std::string_view(head, got > 0 ? static_cast<std::size_t>(got) : 0),
                     static_cast<std::uint64_t>(st.st_size), a.import);
    }
    total += static_cast<std::uint64_t>(st.st_size);
    if (total > a.max_input_bytes)
      Fail("file has " + std::to_string(total) + " bytes, the limit is " + std::to_string(a.max_input_bytes));
    InputFile f{name, std::string(static_cast<std::size_t>(st.st_size), '\0')};
    for (std::size_t got = 0; got < f.bytes.size();) {
      const ssize_t r = read(fd, f.bytes.data() + got, f.bytes.size() - got);
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) Fail("cannot read '" + name + "'");
      got += static_cast<std::size_t>(r);
    }
    close(fd);
    files.push_back(std::move(f));
  }
  return files;
}

// Prints "as=B cpu=S fsize=B nofile=N fds=LIST", enters the filter and opens "." (SIGSYS).
[[noreturn]] void CheckConfinement() {
  auto limit = [](int r) {
    rlimit l{};
    getrlimit(r, &l);
    return std::to_string(l.rlim_cur);
  };
  std::string line = "as=" + limit(RLIMIT_AS) + " cpu=" + limit(RLIMIT_CPU) + " fsize=" + limit(RLIMIT_FSIZE) +
                     " nofile=" + limit(RLIMIT_NOFILE) + " fds=";
  for (int fd = 0; fd < 1024; ++fd)
    if (fcntl(fd, F_GETFD) != -1) line += std::to_string(fd) + ",";
  line += "\n";
  WriteAll(1, line.data(), line.size());
  if (!EnterSyscallFilter()) Fail("cannot load the seccomp filter", 70);
  const int fd = open(".", O_RDONLY);  // the filter kills the process here
  Fail("open succeeded under the filter (fd " + std::to_string(fd) + ")", 71);
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = Parse(argc, argv);
  if (!ConfineProcess(args.confine)) Fail(std::string("cannot set the resource limits: ") + std::strerror(errno), 70);
  if (args.check_confinement) CheckConfinement();
  try {
    const std::vector<InputFile> files = ReadInputs(args);
    if (!EnterSyscallFilter()) Fail("cannot load the seccomp filter", 70);
    const ImportResult result = ImportMesh(files, args.input, args.import);
    const std::string bytes = WriteTriMesh(result.mesh);
    for (const std::string& w : result.warnings) Message("warning", w);
    WriteAll(1, bytes.data(), bytes.size());
  } catch (const std::bad_alloc&) {
    Fail("out of memory (the limit is " + std::to_string(args.confine.max_memory_bytes >> 20) + " MiB)");
  } catch (const std::exception& e) {
    Fail(e.what());
  }
  _exit(0);
}
