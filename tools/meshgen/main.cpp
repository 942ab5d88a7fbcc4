// chaindyn_meshgen — writes (or checks) the bundled robots' meshes.
//
//   chaindyn_meshgen --out   <robots dir>   write robots/<name>/meshes/* (creates folders)
//   chaindyn_meshgen --check <robots dir>   exit 1 if any committed mesh differs from the output
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "meshgen/robots.hpp"

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  if (argc != 3 || (std::string(argv[1]) != "--out" && std::string(argv[1]) != "--check")) {
    std::cerr << "usage: chaindyn_meshgen --out|--check <robots dir>\n";
    return 2;
  }
  const bool check = std::string(argv[1]) == "--check";
  const fs::path root = argv[2];
  int bad = 0, total_tris = 0;
  for (const auto& file : meshgen::AllRobotMeshes()) {
    const std::string bytes = meshgen::Encode(file);
    const fs::path path = root / file.path;
    total_tris += file.mesh.triangles();
    if (check) {
      std::ifstream in(path, std::ios::binary);
      std::ostringstream ss;
      ss << in.rdbuf();
      if (!in || ss.str() != bytes) {
        std::cerr << "differs from the generator: " << path.string() << "\n";
        ++bad;
      }
    } else {
      fs::create_directories(path.parent_path());
      std::ofstream(path, std::ios::binary) << bytes;
      std::cout << file.path << ": " << file.mesh.triangles() << " triangles, " << bytes.size() << " bytes\n";
    }
  }
  if (check) {
    if (bad) std::cerr << bad << " mesh file(s) differ: run chaindyn_meshgen --out " << root.string() << "\n";
    else std::cout << "all meshes reproduce (" << total_tris << " triangles)\n";
  }
  return bad ? 1 : 0;
}
