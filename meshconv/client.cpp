#include "meshconv/client.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "meshconv/format.hpp"

namespace chaindyn::meshconv {
namespace fs = std::filesystem;

namespace {

std::mutex path_mutex;
fs::path configured_path;

// The process-wide bound on converters (SetConverterBounds).
struct Bounds {
  std::mutex mutex;
  std::condition_variable freed;
  int max_running = 0;  // 0: the hardware threads
  std::uint64_t max_memory = 2ull << 30;
  int running = 0;
  std::uint64_t memory = 0;  // the running converters' address-space limits
} bounds;

// A place among the running converters, held for one conversion.
class Slot {
 public:
  Slot(std::uint64_t memory, std::chrono::steady_clock::time_point deadline) : memory_(memory) {
    std::unique_lock lock(bounds.mutex);
    auto room = [&] {
      const int cap = bounds.max_running > 0 ? bounds.max_running
                                             : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
      return bounds.running == 0 || (bounds.running < cap && bounds.memory + memory_ <= bounds.max_memory);
    };
    if (!bounds.freed.wait_until(lock, deadline, room)) return;
    ++bounds.running;
    bounds.memory += memory_;
    held_ = true;
  }
  ~Slot() {
    if (!held_) return;
    {
      std::lock_guard lock(bounds.mutex);
      --bounds.running;
      bounds.memory -= memory_;
    }
    bounds.freed.notify_all();
  }
  Slot(const Slot&) = delete;
  Slot& operator=(const Slot&) = delete;
  bool held() const { return held_; }

 private:
  std::uint64_t memory_;
  bool held_ = false;
};

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

// Closes a descriptor when it goes out of scope.
struct Fd {
  int fd = -1;
  ~Fd() { Reset(); }
  void Reset() {
    if (fd >= 0) close(fd);
    fd = -1;
  }
};

// Removes the private folder and the temporary output unless released.
struct Cleanup {
  fs::path dir, tmp;
  ~Cleanup() {
    std::error_code ec;
    if (!dir.empty()) fs::remove_all(dir, ec);
    if (!tmp.empty()) fs::remove(tmp, ec);
  }
};

// The private folder's contents: the source and, for an OBJ, the .mtl files beside it.
void StageInputs(const fs::path& source, const fs::path& dir, const std::string& name, const ConvertLimits& limits) {
  std::error_code ec;
  fs::create_hard_link(source, dir / name, ec);  // no copy of a large file; the child cannot write it
  if (ec) fs::copy_file(source, dir / name);
  if (Lower(source.extension().string()) != ".obj") return;
  std::uintmax_t total = fs::file_size(source);
  int count = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(source.parent_path())) {
    const fs::path& p = e.path();
    if (Lower(p.extension().string()) != ".mtl" || !e.is_regular_file() || e.is_symlink()) continue;
    const std::string n = p.filename().string();
    if (n.empty() || n[0] == '.' || n == name) continue;
    total += e.file_size();
    if (++count > 16 || total > limits.max_input_bytes) break;  // the converter reports what it lacks
    fs::copy_file(p, dir / n);
  }
}

std::string SignalName(int sig) {
  switch (sig) {
    case SIGSEGV: return "SIGSEGV";
    case SIGBUS: return "SIGBUS";
    case SIGABRT: return "SIGABRT";
    case SIGFPE: return "SIGFPE";
    case SIGILL: return "SIGILL";
    case SIGKILL: return "SIGKILL";
    case SIGSYS: return "SIGSYS";
    case SIGXCPU: return "SIGXCPU";
    case SIGXFSZ: return "SIGXFSZ";
    default: return "signal " + std::to_string(sig);
  }
}

// The reason of a failed run from its wait status and its "error:" line.
std::string Reason(int status, bool timed_out, const std::string& error_line, const ConvertLimits& limits) {
  if (timed_out)
    return "conversion timed out after " + std::to_string(static_cast<int>(limits.timeout_seconds)) + " s";
  if (WIFEXITED(status)) {
    if (!error_line.empty()) return error_line;
    return "the converter exited with status " + std::to_string(WEXITSTATUS(status));
  }
  if (!WIFSIGNALED(status)) return "the converter ended abnormally";
  const int sig = WTERMSIG(status);
  if (sig == SIGXCPU || sig == SIGKILL)
    return "conversion exceeded its CPU time limit of " + std::to_string(limits.max_cpu_seconds) +
           " s or was killed (" + SignalName(sig) + ")";
  if (sig == SIGXFSZ)
    return "the converted mesh exceeds " + std::to_string(limits.max_output_bytes >> 20) + " MiB";
  if (sig == SIGSYS) return "the converter made a forbidden system call and was killed (SIGSYS)";
  return "the mesh importer crashed on this file (" + SignalName(sig) + ")";
}

// Reads the child's stderr until EOF or the deadline; returns false at the deadline.
bool ReadMessages(int fd, std::chrono::steady_clock::time_point deadline, std::string& text) {
  char buf[4096];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd, POLLIN, 0};
    const int r = poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1000)));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) continue;
    const ssize_t n = read(fd, buf, sizeof buf);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n <= 0) return true;  // EOF: the child closed stderr (exited)
    if (text.size() < (64u << 10)) text.append(buf, static_cast<std::size_t>(n));
  }
}

// Waits for the child until the deadline, then kills it. Returns the wait status.
int Reap(pid_t pid, std::chrono::steady_clock::time_point deadline, bool& timed_out) {
  int status = 0;
  for (;;) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return status;
    if (r < 0 && errno != EINTR) return status;
    if (std::chrono::steady_clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  timed_out = true;
  kill(pid, SIGKILL);
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return status;
}

std::vector<std::string> Argv(const fs::path& exe, const std::string& name, const ConvertLimits& l) {
  std::vector<std::string> a{exe.string()};
  const auto flag = [&a](const char* f, std::string value) {
    a.emplace_back(f);
    a.push_back(std::move(value));
  };
  flag("--max-triangles", std::to_string(std::max<std::size_t>(1, l.max_triangles)));
  flag("--max-memory-mb", std::to_string(std::max<std::uint64_t>(1, l.max_memory_bytes >> 20)));
  flag("--max-cpu-s", std::to_string(std::max<std::uint64_t>(1, l.max_cpu_seconds)));
  flag("--max-output-mb", std::to_string(std::max<std::uint64_t>(1, l.max_output_bytes >> 20)));
  flag("--max-input-mb", std::to_string(std::max<std::uint64_t>(1, l.max_input_bytes >> 20)));
  flag("--collada-up-axis", l.collada_honour_up_axis ? "honour" : "ignore");
  a.push_back(name);
  return a;
}

// Starts the converter (see the header, step 2). Returns the pid or -1 with errno set.
pid_t Spawn(const fs::path& exe, const fs::path& dir, const std::vector<std::string>& args, int out_fd, int err_fd) {
  posix_spawn_file_actions_t fa;
  posix_spawnattr_t attr;
  posix_spawn_file_actions_init(&fa);
  posix_spawnattr_init(&attr);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, out_fd, 1);
  posix_spawn_file_actions_adddup2(&fa, err_fd, 2);
  posix_spawn_file_actions_addchdir_np(&fa, dir.c_str());
  posix_spawn_file_actions_addclosefrom_np(&fa, 3);
  sigset_t none, all;
  sigemptyset(&none);
  sigfillset(&all);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &all);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  char env0[] = "PATH=/usr/bin:/bin", env1[] = "LC_ALL=C";
  char* envp[] = {env0, env1, nullptr};  // nothing of the server's environment (keys, tokens)
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, exe.c_str(), &fa, &attr, argv.data(), envp);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) {
    errno = rc;
    return -1;
  }
  return pid;
}

// Splits the child's stderr into warnings and the error line.
void ParseMessages(const std::string& text, ConvertResult& r, std::string& error_line) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("warning: ", 0) == 0 && r.warnings.size() < 100) r.warnings.push_back(line.substr(9));
    else if (line.rfind("error: ", 0) == 0 && error_line.empty()) error_line = line.substr(7);
  }
}

// Validates the converted file as the renderer will read it.
std::string CheckOutput(const fs::path& tmp, const ConvertLimits& limits) {
  std::ifstream in(tmp, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  try {
    FormatLimits fl;
    fl.max_triangles = limits.max_triangles;
    ReadTriMesh(bytes, fl);
  } catch (const FormatError& e) {
    return std::string("the converter wrote an invalid mesh: ") + e.what();
  }
  return "";
}

ConvertResult Failed(ConvertResult r, const std::string& file, const std::string& reason) {
  r.ok = false;
  r.reason = reason;
  r.error = file + ": " + reason;
  return r;
}

}  // namespace

void SetConverterBounds(int max_running, std::uint64_t max_memory_bytes) {
  std::lock_guard lock(bounds.mutex);
  bounds.max_running = max_running;
  bounds.max_memory = max_memory_bytes;
}

int RunningConverters() {
  std::lock_guard lock(bounds.mutex);
  return bounds.running;
}

void SetConverterPath(const fs::path& path) {
  std::lock_guard lock(path_mutex);
  configured_path = path;
}

fs::path FindHelperExecutable(const fs::path& configured, const char* env, const char* name, const char* build_path) {
  if (!configured.empty()) return configured;
  if (const char* v = std::getenv(env); v && *v) return v;
  std::error_code ec;
  const fs::path beside = fs::read_symlink("/proc/self/exe", ec).parent_path() / name;
  if (!ec && access(beside.c_str(), X_OK) == 0) return beside;
  if (build_path && access(build_path, X_OK) == 0) return build_path;
  return {};
}

fs::path ConverterPath() {
  fs::path configured;
  {
    std::lock_guard lock(path_mutex);
    configured = configured_path;
  }
#ifdef CHAINDYN_MESHCONV_BUILD_PATH
  const char* build_path = CHAINDYN_MESHCONV_BUILD_PATH;
#else
  const char* build_path = nullptr;
#endif
  return FindHelperExecutable(configured, "CHAINDYN_MESHCONV", "chaindyn-meshconv", build_path);
}

ConvertResult ConvertMesh(const fs::path& source, const fs::path& out, const ConvertLimits& limits) {
  ConvertResult result;
  const std::string file = source.filename().string();
  std::error_code ec;
  if (!IsSupportedMeshExtension(source.extension().string()))
    return Failed(result, file, "unsupported mesh format '" + source.extension().string() +
                                    "' (STL, OBJ, DAE and PLY are supported)");
  if (!fs::is_regular_file(source, ec)) return Failed(result, file, "file does not exist or is not a regular file");
  const std::uintmax_t size = fs::file_size(source, ec);
  if (ec) return Failed(result, file, "cannot read: " + ec.message());
  if (size == 0) return Failed(result, file, "empty file");
  if (size > limits.max_input_bytes)
    return Failed(result, file, "file has " + std::to_string(size) + " bytes, the limit is " + std::to_string(limits.max_input_bytes));
  const fs::path exe = ConverterPath();
  if (exe.empty()) return Failed(result, file, "the mesh converter chaindyn-meshconv was not found");

  Cleanup cleanup;
  std::string tmpl = (out.parent_path() / ".meshconv-XXXXXX").string();
  if (!mkdtemp(tmpl.data())) return Failed(result, file, std::string("cannot make a private folder: ") + std::strerror(errno));
  cleanup.dir = tmpl;
  const std::string name = file[0] == '.' ? "mesh" + file : file;
  try {
    StageInputs(source, cleanup.dir, name, limits);
  } catch (const fs::filesystem_error& e) {
    return Failed(result, file, std::string("cannot copy the input: ") + e.code().message());
  }
  cleanup.tmp = cleanup.dir.string() + ".out";
  Fd out_fd, err_r, err_w;
  out_fd.fd = open(cleanup.tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  int pipe_fds[2];
  if (out_fd.fd < 0 || pipe2(pipe_fds, O_CLOEXEC) != 0)
    return Failed(result, file, std::string("cannot create the output: ") + std::strerror(errno));
  err_r.fd = pipe_fds[0], err_w.fd = pipe_fds[1];

  // The wall clock counts from here: the wait for a place among the converters and the run.
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long long>(1000 * limits.timeout_seconds));
  const Slot slot(limits.max_memory_bytes, deadline);
  if (!slot.held()) {
    char text[160];
    std::snprintf(text, sizeof text,
                  "the mesh converters were busy for the whole %g s timeout (--max-converters, --max-converter-memory)",
                  limits.timeout_seconds);
    return Failed(result, file, text);
  }
  const pid_t pid = Spawn(exe, cleanup.dir, Argv(exe, name, limits), out_fd.fd, err_w.fd);
  if (pid < 0) return Failed(result, file, "cannot start " + exe.string() + ": " + std::strerror(errno));
  err_w.Reset();
  out_fd.Reset();
  std::string messages, error_line;
  bool timed_out = !ReadMessages(err_r.fd, deadline, messages);
  const int status = Reap(pid, timed_out ? std::chrono::steady_clock::now() : deadline, timed_out);
  ParseMessages(messages, result, error_line);
  if (timed_out || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    return Failed(result, file, Reason(status, timed_out, error_line, limits));
  if (const std::string bad = CheckOutput(cleanup.tmp, limits); !bad.empty()) return Failed(result, file, bad);
  fs::rename(cleanup.tmp, out, ec);
  if (ec) return Failed(result, file, "cannot store the converted mesh: " + ec.message());
  cleanup.tmp.clear();
  result.ok = true;
  return result;
}

}  // namespace chaindyn::meshconv
