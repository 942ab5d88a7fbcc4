// chaindyn/bench/alloc_counter.hpp — counts the heap allocations of the benchmark program.
//
// alloc_counter.cpp replaces the global operator new (every form) and wraps malloc, calloc and
// realloc at link time (-Wl,--wrap=malloc,... in bench/CMakeLists.txt): Eigen's dynamic
// matrices allocate with malloc, not new, so both are needed. The wrap applies to the objects
// linked statically into chaindyn_bench (chaindyn_core, the bench files, Eigen's inline code
// in them), not to shared libraries: DART's own mallocs inside libdart.so are not slowed down
// or counted (its operator new calls are), which keeps the DART timings unbiased.
// A benchmark reads AllocationCount() before and after its timed loop and reports
//   allocs_per_iter = (allocations during the loop) / iterations,
// which must be 0 for chaindyn's algorithms (Data is preallocated).
#pragma once

#include <cstdint>

namespace chaindyn::bench {

// Allocations (operator new + wrapped malloc/calloc/realloc) made by the calling thread so far.
std::uint64_t AllocationCount();

}  // namespace chaindyn::bench
