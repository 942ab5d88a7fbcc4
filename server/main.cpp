// chaindyn-server: flags + environment, the worker pool, listen, graceful stop.
//
//   chaindyn-server [--host ADDR] [--port N] [--robots DIR] [--data DIR] [--threads N] ...
// Every flag also reads CHAINDYN_<FLAG> from the environment (flags win); `--help` lists
// them all with their defaults, `--help-markdown` prints them as the README's table. SIGTERM/SIGINT: stop accepting, close the connections
// waiting for a request, finish the requests in flight (up to --shutdown-grace), exit 0.
#include "api/http/http.hpp"
#include <malloc.h>
#include <sched.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>

#include "api/storage/atomic_file.hpp"
#include "api/http/gate.hpp"
#include "api/limits.hpp"
#include "api/http/service.hpp"
#include "render/render_process.hpp"
#include "render/renderer.hpp"

namespace {

// glibc's malloc serves blocks above its mmap threshold (dynamic, from 128 KB) with fresh
// mmap()s and returns freed memory above its trim threshold to the kernel, so every large
// request (a 6 MB body, its decoded tree, a 2 MB answer) touches new pages: one page fault per
// 4 KB, which costs more than decoding the body on a virtual machine. A fixed mmap threshold of
// 32 MB (the largest glibc takes) and a trim threshold of 256 MB keep freed blocks in the
// arenas for the next request. Left as glibc has it when the environment tunes malloc itself.
void KeepFreedMemoryMapped() {
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if ((tunables && std::strstr(tunables, "glibc.malloc.")) || std::getenv("MALLOC_MMAP_THRESHOLD_") ||
      std::getenv("MALLOC_TRIM_THRESHOLD_"))
    return;
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
}

// The cores this process may use: the hardware threads, at most the CPUs of its affinity mask
// (taskset, a cpuset) and the cgroup v2 CPU quota rounded up (a container's --cpus or a
// Kubernetes CPU limit; /sys/fs/cgroup/cpu.max is "max 100000" without one).
// std::thread::hardware_concurrency() counts the machine's CPUs: a replica limited to 2 of 32
// cores would start 32 renderer processes.
int AvailableCores() {
  int n = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0) n = std::min(n, std::max(1, CPU_COUNT(&set)));
  if (std::FILE* f = std::fopen("/sys/fs/cgroup/cpu.max", "r")) {
    char quota[32] = "";
    long long period = 0;
    if (std::fscanf(f, "%31s %lld", quota, &period) == 2 && std::strcmp(quota, "max") != 0 && period > 0) {
      const long long q = std::atoll(quota);
      if (q > 0) n = std::min<long long>(n, std::max<long long>(1, (q + period - 1) / period));
    }
    std::fclose(f);
  }
  return n;
}

// The robots/ folder of the source tree, found from the binary's location (build/server/..).
std::filesystem::path DefaultRobotsDir(const char* argv0) {
  std::error_code ec;
  std::filesystem::path exe = std::filesystem::canonical("/proc/self/exe", ec);
  if (ec) exe = std::filesystem::absolute(argv0);
  for (std::filesystem::path p = exe.parent_path(); !p.empty() && p != p.root_path(); p = p.parent_path()) {
    if (std::filesystem::is_directory(p / "robots")) return p / "robots";
    if (std::filesystem::is_directory(p / "share/chaindyn/robots")) return p / "share/chaindyn/robots";
  }
  return "robots";
}

// The settings: the environment first, then the flags (which win). Returns -1 to go on, or the
// exit code: 0 after --help / --help-markdown, 2 for a bad flag or value (named on stderr).
int ReadSettings(int argc, char** argv, chaindyn::api::Options& options) {
  using namespace chaindyn::api;
  const Options defaults = options;
  try {
    // Environment first, flags override.
    for (const Setting& s : SettingsTable())
      if (const char* v = std::getenv(EnvName(s.flag).c_str())) SetOption(options, s.flag, v);
    for (int i = 1; i < argc; ++i) {
      std::string a = argv[i];
      if (a == "--help" || a == "-h") {
        std::fputs(HelpText(defaults).c_str(), stdout);
        return 0;
      }
      if (a == "--help-markdown") {  // the README's settings table, from ServerDefaults()
        std::fputs(SettingsMarkdown(ServerDefaults()).c_str(), stdout);
        return 0;
      }
      if (a.rfind("--", 0) != 0) throw std::invalid_argument("unexpected argument " + a);
      a = a.substr(2);
      std::string value;
      const auto eq = a.find('=');
      if (eq != std::string::npos) {
        value = a.substr(eq + 1);
        a = a.substr(0, eq);
      } else {
        if (i + 1 >= argc) throw std::invalid_argument("--" + a + " needs a value");
        value = argv[++i];
      }
      SetOption(options, a, value);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "chaindyn-server: %s (--help lists the flags)\n", e.what());
    return 2;
  }
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace chaindyn::api;
  Options options = ServerDefaults();
  options.robots_dir = DefaultRobotsDir(argv[0]);
  if (const int code = ReadSettings(argc, argv, options); code >= 0) return code;

  KeepFreedMemoryMapped();
  // Before any OSMesa context and any thread: llvmpipe reads its thread count once.
  if (options.render_threads > 0 || !std::getenv("LP_NUM_THREADS"))
    chaindyn::render::SetRasterizerThreads(std::max(1, options.render_threads));

  // Block the stop signals in every thread; one thread waits for them and stops the server.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  try {
    Service service(options);
    for (const auto& problem : service.Start())
      std::fprintf(stderr, "chaindyn-server: robot file: %s\n", problem.c_str());
    // Leftovers of writes a crash cut short (.tmp-* / .trash-* in robots/, simulations/ and
    // simulations/<id>/frames/): never listed, but they hold disk space. Only those older than
    // an hour go: a younger one may be another replica's write in progress on the shared dir.
    if (!options.data_dir.empty()) {
      const std::size_t swept = SweepStaleTemps(options.data_dir, std::chrono::hours(1), 3);
      if (swept > 0) std::fprintf(stderr, "chaindyn-server: removed %zu stale temp entries from %s\n", swept, options.data_dir.c_str());
    }
    // Pictures drawn in renderer processes, one per core unless told otherwise: one process
    // rasterizes its pictures one at a time (docs/render.md, "Renderer processes").
    const int cores = AvailableCores();
    int processes = options.render_processes;
    if (processes < 0) processes = chaindyn::render::RendererPath().empty() ? 0 : cores;
    if (processes > 0) chaindyn::render::SetRendererProcesses(processes);
    else if (options.render_processes < 0)
      std::fprintf(stderr, "chaindyn-server: chaindyn-renderer not found: pictures are drawn in this process\n");
    // The first pictures pay a new context's set-up and code generation: paid here, before the
    // health check answers, on as many renderers as there are cores. Renderer processes that
    // cannot draw (a broken or foreign chaindyn-renderer) leave the pictures to this process.
    try {
      chaindyn::render::WarmSharedRenderers(processes > 0 ? processes : cores);
    } catch (const std::exception& e) {
      if (processes == 0) throw;
      std::fprintf(stderr, "chaindyn-server: renderer processes failed (%s): pictures are drawn in this process\n",
                   e.what());
      chaindyn::render::SetRendererProcesses(0);
      chaindyn::render::SetSharedRendererCount(options.renderers > 0 ? options.renderers : 2 * cores);
      chaindyn::render::WarmSharedRenderers(cores);
    }
    GatedServer server(options);
    service.Attach(server);

    const int port = server.Bind(options.host, options.port);  // the listen backlog widened to 4096
    if (port < 0) throw std::runtime_error("cannot listen on " + options.host + ":" + std::to_string(options.port));
    std::fprintf(stderr, "chaindyn-server: listening on http://%s:%d (robots %s, data %s, %d threads)\n",
                 options.host.c_str(), port, options.robots_dir.c_str(), options.data_dir.c_str(), options.threads);

    std::thread waiter([&] {
      int sig = 0;
      sigwait(&stop_signals, &sig);
      std::fprintf(stderr, "chaindyn-server: %s, stopping\n", sig == SIGTERM ? "SIGTERM" : "SIGINT");
      server.stop();
    });
    const bool ok = server.listen_after_bind();  // returns after stop(); the pool drains first
    if (!ok && server.is_running()) std::fprintf(stderr, "chaindyn-server: listen failed\n");
    // If listen ended without a signal (it failed), wake the waiter so it can be joined.
    if (waiter.joinable()) {
      pthread_kill(waiter.native_handle(), SIGTERM);
      waiter.join();
    }
    if (!server.drained()) {
      // Requests still running after --shutdown-grace: exit without them (their threads would
      // otherwise keep the process alive past the orchestrator's kill deadline).
      std::fprintf(stderr, "chaindyn-server: requests still running after --shutdown-grace %g s, exiting\n",
                   options.shutdown_grace_s);
      std::fflush(stderr);
      std::_Exit(0);
    }
    std::fprintf(stderr, "chaindyn-server: stopped\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "chaindyn-server: %s\n", e.what());
    return 1;
  }
  return 0;
}
