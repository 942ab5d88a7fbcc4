// docs/architecture.md is a map of the source tree: every source file of api/, core/ and
// render/ is named in one of its tables, so a new file cannot land without its row.
//
// A table row names files as backticked paths in its first column: an exact path
// (`core/se3.hpp`), or a stem with `.*` for its header and source (`core/joint.*`).
// Generic patterns such as `api/endpoints/<family>.cpp` name no file.
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace fs = std::filesystem;

namespace {

const fs::path kRoot = CHAINDYN_SOURCE_DIR;

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The backticked paths of the first column of every table row ("| `a`, `b` | ... |").
std::set<std::string> MappedNames(const std::string& doc) {
  std::set<std::string> names;
  std::istringstream lines(doc);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("| `", 0) != 0) continue;
    const std::size_t end = line.find(" |", 2);
    const std::string cell = line.substr(2, end == std::string::npos ? std::string::npos : end - 2);
    for (std::size_t a = cell.find('`'); a != std::string::npos; a = cell.find('`', a)) {
      const std::size_t b = cell.find('`', a + 1);
      if (b == std::string::npos) break;
      names.insert(cell.substr(a + 1, b - a - 1));
      a = b + 1;
    }
  }
  return names;
}

bool IsMapped(const std::set<std::string>& names, const std::string& relative) {
  if (names.count(relative)) return true;
  const std::string stem = relative.substr(0, relative.rfind('.'));
  return names.count(stem + ".*") > 0;
}

TEST(ArchitectureMap, EverySourceFileOfApiCoreAndRenderHasARow) {
  const std::string doc = ReadFile(kRoot / "docs" / "architecture.md");
  ASSERT_FALSE(doc.empty()) << "docs/architecture.md not found under " << kRoot;
  const std::set<std::string> names = MappedNames(doc);
  std::string missing;
  int files = 0;
  for (const char* part : {"api", "core", "render"}) {
    for (const auto& entry : fs::recursive_directory_iterator(kRoot / part)) {
      const std::string ext = entry.path().extension().string();
      if (!entry.is_regular_file() || (ext != ".cpp" && ext != ".hpp")) continue;
      ++files;
      const std::string relative = fs::relative(entry.path(), kRoot).generic_string();
      if (!IsMapped(names, relative)) missing += "  " + relative + "\n";
    }
  }
  EXPECT_GT(files, 50);
  EXPECT_TRUE(missing.empty()) << "source files without a row in docs/architecture.md:\n" << missing;
}

TEST(ArchitectureMap, EveryRowNamesAFileThatExists) {
  const std::set<std::string> names = MappedNames(ReadFile(kRoot / "docs" / "architecture.md"));
  std::string stale;
  for (const std::string& name : names) {
    if (name.find('<') != std::string::npos || name.find('/') == std::string::npos) continue;
    if (name.size() > 2 && name.compare(name.size() - 2, 2, ".*") == 0) {
      const std::string stem = name.substr(0, name.size() - 2);
      if (!fs::exists(kRoot / (stem + ".hpp")) && !fs::exists(kRoot / (stem + ".cpp"))) stale += "  " + name + "\n";
    } else if (!fs::exists(kRoot / name)) {
      stale += "  " + name + "\n";
    }
  }
  EXPECT_TRUE(stale.empty()) << "rows of docs/architecture.md naming no file:\n" << stale;
}

}  // namespace
