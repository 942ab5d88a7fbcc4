// chaindyn/bench/alloc_counter.cpp — the counting global operator new and the link-time
// malloc/calloc/realloc wrappers of chaindyn_bench (see alloc_counter.hpp).
#include "bench/alloc_counter.hpp"

#include <cstddef>
#include <cstdlib>
#include <new>

// glibc's allocator itself: the real malloc (ld --wrap) and the aligned allocation entry point.
extern "C" {
void* __real_malloc(std::size_t size);
void* __real_calloc(std::size_t count, std::size_t size);
void* __real_realloc(void* ptr, std::size_t size);
}

namespace {
// Per thread and not atomic: a locked increment per allocation would cost more than it
// measures. Benchmarks run on one thread and read their own thread's count.
constinit thread_local std::uint64_t t_allocations = 0;
inline void Count() { ++t_allocations; }

void* NewAligned(std::size_t size, std::align_val_t alignment) {
  Count();
  const std::size_t al = static_cast<std::size_t>(alignment);
  void* p = std::aligned_alloc(al, (size + al - 1) / al * al);  // size: a multiple of al
  if (!p) throw std::bad_alloc();
  return p;
}
void* New(std::size_t size) {
  Count();
  void* p = __real_malloc(size ? size : 1);
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace

std::uint64_t chaindyn::bench::AllocationCount() { return t_allocations; }

// ---- malloc family (ld --wrap=malloc,--wrap=calloc,--wrap=realloc) -----------------------------
extern "C" {
void* __wrap_malloc(std::size_t size) {
  Count();
  return __real_malloc(size);
}
void* __wrap_calloc(std::size_t count, std::size_t size) {
  Count();
  return __real_calloc(count, size);
}
void* __wrap_realloc(void* ptr, std::size_t size) {
  Count();
  return __real_realloc(ptr, size);
}
}

// ---- the replaceable global operator new / delete ----------------------------------------------
void* operator new(std::size_t size) { return New(size); }
void* operator new[](std::size_t size) { return New(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  Count();
  return __real_malloc(size ? size : 1);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  Count();
  return __real_malloc(size ? size : 1);
}
void* operator new(std::size_t size, std::align_val_t al) { return NewAligned(size, al); }
void* operator new[](std::size_t size, std::align_val_t al) { return NewAligned(size, al); }
void* operator new(std::size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  try {
    return NewAligned(size, al);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  try {
    return NewAligned(size, al);
  } catch (...) {
    return nullptr;
  }
}

void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
