// The repository stands alone: its code, tests, scripts and documents use no word that needs
// something outside it to be understood. There is no tracker in the repository, so no ticket
// numbers; the equations are the book's, cited by section; and there are no instructions from
// outside to refer to. A commit message is where a story of that kind belongs. The banned
// words are spelled in pieces below, so this file does not name them itself.
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace fs = std::filesystem;

namespace {

const fs::path kRoot = CHAINDYN_SOURCE_DIR;

// Folders that hold other people's files or generated data, not the project's words.
bool Skipped(const fs::path& relative) {
  const std::string p = relative.generic_string();
  static const char* kSkip[] = {".git", "build", "tests/data", "robots", "fuzz/corpus", "fuzz/known", "node_modules"};
  for (const char* s : kSkip) {
    const std::string prefix = s;
    if (p == prefix || p.rfind(prefix + "/", 0) == 0 || p.rfind(prefix + "-", 0) == 0) return true;
  }
  return false;
}

bool IsText(const fs::path& path) {
  static const std::set<std::string> kExt = {".cpp", ".hpp", ".h",    ".py",  ".sh",   ".md", ".txt",
                                             ".cmake", ".yml", ".yaml", ".conf", ".lua", ".toml", ".cfg"};
  const std::string name = path.filename().string();
  return kExt.count(path.extension().string()) || name == "Dockerfile" || name == "run" || name == "CMakeLists.txt";
}

TEST(OutsideWords, NoWordNeedsSomethingOutsideTheRepository) {
  const std::string ticket = std::string("iss") + "ue", instructions = std::string("bri") + "ef",
                    start = std::string("se") + "ed";
  const std::regex words("(\\b" + ticket + "s?\\s+#?[0-9])|(\\b" + instructions + "('s)?\\b)|(\\b" + start + "'s\\b)",
                         std::regex::icase);
  std::string found;
  int files = 0;
  for (auto it = fs::recursive_directory_iterator(kRoot); it != fs::recursive_directory_iterator(); ++it) {
    const fs::path relative = fs::relative(it->path(), kRoot);
    if (Skipped(relative)) {
      if (it->is_directory()) it.disable_recursion_pending();
      continue;
    }
    if (!it->is_regular_file() || !IsText(it->path())) continue;
    ++files;
    std::ifstream in(it->path());
    int number = 0;
    for (std::string line; std::getline(in, line);) {
      ++number;
      if (std::regex_search(line, words))
        found += "  " + relative.generic_string() + ":" + std::to_string(number) + ": " + line + "\n";
    }
  }
  EXPECT_GT(files, 100);
  EXPECT_TRUE(found.empty()) << "words that need something outside the repository:\n" << found;
}

}  // namespace
