// chaindyn/fuzz/fuzz_meshformat.cpp — libFuzzer target fuzz_meshformat: meshconv::ReadTriMesh
// (the server's reader of the converter's output) on arbitrary bytes. Contract: FormatError or a
// mesh that WriteTriMesh writes back byte for byte; never a crash, an allocation the file length
// does not justify, or a hang.
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz/fuzz_util.hpp"
#include "meshconv/format.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace mc = chaindyn::meshconv;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    const mc::TriMesh mesh = mc::ReadTriMesh(bytes);
    if (mc::WriteTriMesh(mesh) != bytes) chaindyn::fuzz::Fail("a valid file does not write back byte for byte");
  } catch (const mc::FormatError&) {
  }
  return 0;
}
