#include "meshconv/confine.hpp"

#include <fcntl.h>
#include <seccomp.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <initializer_list>

namespace chaindyn::meshconv {
namespace {

bool Limit(int resource, rlim_t soft, rlim_t hard) {
  const rlimit r{soft, hard};
  return setrlimit(resource, &r) == 0;
}

void CloseFrom(int first) {
#ifdef SYS_close_range
  if (syscall(SYS_close_range, first, ~0u, 0) == 0) return;
#endif
  for (int fd = first; fd < 65536; ++fd) close(fd);
}

}  // namespace

bool ConfineProcess(const Confinement& c) {
  CloseFrom(3);
  if (prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0) return false;
  prctl(PR_SET_PDEATHSIG, SIGKILL);
#ifdef CHAINDYN_SANITIZE
  // AddressSanitizer reserves terabytes of shadow address space at start-up, so any address-space
  // cap makes its next mmap fail: sanitizer builds (a test configuration) run without one.
  const bool as_ok = true;
#else
  const bool as_ok = Limit(RLIMIT_AS, c.max_memory_bytes, c.max_memory_bytes);
#endif
  // CPU: SIGXCPU at the soft limit (its default action ends the process), SIGKILL a second later.
  return as_ok &&
         Limit(RLIMIT_CPU, c.max_cpu_seconds, c.max_cpu_seconds + 1) &&
         Limit(RLIMIT_FSIZE, c.max_output_bytes, c.max_output_bytes) &&
         Limit(RLIMIT_NOFILE, c.max_open_files, c.max_open_files) && Limit(RLIMIT_CORE, 0, 0);
}

bool EnterSyscallFilter() {
  scmp_filter_ctx ctx = seccomp_init(SCMP_ACT_KILL_PROCESS);
  if (!ctx) return false;
  int rc = 0;
  auto allow = [&](int nr) { rc |= seccomp_rule_add(ctx, SCMP_ACT_ALLOW, nr, 0); };
  // I/O: stdin (the parent's /dev/null), stdout (the converted file), stderr (messages)
  rc |= seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(read), 1, SCMP_A0(SCMP_CMP_EQ, 0));
  rc |= seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(write), 1, SCMP_A0(SCMP_CMP_EQ, 1));
  rc |= seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(write), 1, SCMP_A0(SCMP_CMP_EQ, 2));
  rc |= seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(fstat), 1, SCMP_A0(SCMP_CMP_LE, 2));
  rc |= seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(newfstatat), 1, SCMP_A0(SCMP_CMP_LE, 2));
  // memory: no executable mappings
  rc |= seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(mmap), 1, SCMP_A2(SCMP_CMP_MASKED_EQ, PROT_EXEC, 0));
  rc |= seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(mprotect), 1, SCMP_A2(SCMP_CMP_MASKED_EQ, PROT_EXEC, 0));
  for (int nr : {SCMP_SYS(brk), SCMP_SYS(munmap), SCMP_SYS(mremap), SCMP_SYS(madvise), SCMP_SYS(futex),
                 SCMP_SYS(clock_gettime), SCMP_SYS(gettimeofday), SCMP_SYS(getrandom),
                 // exit, and abort(3) raising SIGABRT on itself
                 SCMP_SYS(exit), SCMP_SYS(exit_group), SCMP_SYS(rt_sigreturn), SCMP_SYS(rt_sigprocmask),
                 SCMP_SYS(rt_sigaction), SCMP_SYS(getpid), SCMP_SYS(gettid), SCMP_SYS(tgkill)})
    allow(nr);
#ifdef CHAINDYN_SANITIZE
  // The sanitizer runtimes probe memory by writing it into a pipe and report through any fd:
  // sanitizer builds (a test configuration) also allow pipes, close and reads/writes on any fd.
  for (int nr : {SCMP_SYS(pipe), SCMP_SYS(pipe2), SCMP_SYS(close), SCMP_SYS(read), SCMP_SYS(write),
                 SCMP_SYS(sched_yield), SCMP_SYS(sigaltstack)})
    allow(nr);
#endif
  if (rc == 0) rc = seccomp_load(ctx);
  seccomp_release(ctx);
  return rc == 0;
}

}  // namespace chaindyn::meshconv
