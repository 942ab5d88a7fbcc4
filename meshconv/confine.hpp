// chaindyn/meshconv/confine.hpp — the confinement chaindyn-meshconv puts itself in before it
// touches a byte of its input, and the system-call filter it enters once its inputs are read.
//
// Stage 1 (ConfineProcess, at start): RLIMIT_AS (memory), RLIMIT_CPU (soft limit: SIGXCPU,
// which kills), RLIMIT_FSIZE (output size; SIGXFSZ past it), RLIMIT_NOFILE, RLIMIT_CORE = 0;
// every file descriptor above 2 closed; no new privileges; killed with its parent
// (PR_SET_PDEATHSIG).
//
// Stage 2 (EnterSyscallFilter, after the inputs are in memory): a seccomp filter (libseccomp)
// that kills the process on any system call outside a short list: read(2) of stdin, write(2)
// to stdout and stderr, memory management (brk, mmap/mprotect without PROT_EXEC, munmap,
// mremap, madvise), futex, the clock, and what exit and abort need. No open, socket, exec,
// fork or ptrace: assimp, whatever its bugs, cannot read or write any file after stage 2.
#pragma once

#include <cstdint>

namespace chaindyn::meshconv {

struct Confinement {
  std::uint64_t max_memory_bytes = 1ull << 30;  // RLIMIT_AS
  std::uint64_t max_cpu_seconds = 10;           // RLIMIT_CPU
  std::uint64_t max_output_bytes = 256ull << 20;  // RLIMIT_FSIZE
  std::uint64_t max_open_files = 64;            // RLIMIT_NOFILE (stage 1 reads the folder)
};

// Stage 1. Returns false (errno set) if a limit cannot be set.
bool ConfineProcess(const Confinement& c);
// Stage 2. Returns false if the filter cannot be loaded.
bool EnterSyscallFilter();

}  // namespace chaindyn::meshconv
