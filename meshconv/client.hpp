// chaindyn/meshconv/client.hpp — the server's side of chaindyn-meshconv: convert one mesh file
// in a confined child process and get {ok, warnings, error}.
//
// ConvertMesh(source, out, limits):
//   1. makes a private folder beside `out` holding a copy of `source` and, for an OBJ, copies of
//      the .mtl files beside the source (nothing else: the converter can read nothing else);
//   2. starts the converter (posix_spawn: no fork of the server's memory) with its working
//      directory that folder, stdin /dev/null, stdout a new temporary file beside `out`, stderr
//      a pipe, every other descriptor closed, and the limits as flags (meshconv/confine.hpp);
//   3. waits up to limits.timeout_seconds of wall-clock time (then kills it);
//   4. reads the messages, validates the output with ReadTriMesh and renames it to `out`.
// A crash, an out-of-memory, a CPU or wall-clock timeout, a forbidden system call and an invalid
// output are each a failure whose error names the file and the cause; nothing of the child's
// failure reaches the caller's process. Thread-safe; conversions may run concurrently.
//
// The converter executable: SetConverterPath(path) if called, else $CHAINDYN_MESHCONV, else
// `chaindyn-meshconv` beside the running executable (/proc/self/exe), else the build tree's.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace chaindyn::meshconv {

struct ConvertLimits {
  std::uint64_t max_memory_bytes = 1ull << 30;   // address space of the converter
  std::uint64_t max_cpu_seconds = 10;            // CPU time of the converter
  double timeout_seconds = 20;                   // wall clock, from start to exit
  std::uint64_t max_output_bytes = 256ull << 20; // the converted file
  std::uint64_t max_input_bytes = 128ull << 20;  // the mesh plus its .mtl files
  std::size_t max_triangles = 2'000'000;         // per mesh file
  // COLLADA <up_axis>: false ignores it (rviz's rule, the default), true honours it
  // (meshconv/import.hpp); the converter's --collada-up-axis ignore|honour.
  bool collada_honour_up_axis = false;
};

struct ConvertResult {
  bool ok = false;
  std::vector<std::string> warnings;  // the converter's, e.g. "material 'x' has opacity 0, ..."
  std::string error;                  // !ok: "<file name>: <reason>"
  std::string reason;                 // !ok: the reason alone
};

ConvertResult ConvertMesh(const std::filesystem::path& source, const std::filesystem::path& out,
                          const ConvertLimits& limits = {});

// The converters of the whole process: at most `max_running` at once (0: the hardware threads),
// and together at most `max_memory_bytes` of address space, each counted at its
// limits.max_memory_bytes (one always runs, whatever its limit). A conversion past either bound
// waits for a running one to end, up to its limits.timeout_seconds; then it fails ("busy").
void SetConverterBounds(int max_running, std::uint64_t max_memory_bytes);
// Converters running now (for tests and metrics).
int RunningConverters();

void SetConverterPath(const std::filesystem::path& path);
// The executable ConvertMesh starts (see above); empty if none is found.
std::filesystem::path ConverterPath();

// How the server finds a helper executable of its own (this converter, render/'s
// chaindyn-renderer): `configured` if not empty, else the environment variable `env` if set,
// else `name` beside the running executable (/proc/self/exe), else `build_path` (may be null:
// the build tree's); empty if none of them is an executable.
std::filesystem::path FindHelperExecutable(const std::filesystem::path& configured, const char* env, const char* name,
                                           const char* build_path);

}  // namespace chaindyn::meshconv
