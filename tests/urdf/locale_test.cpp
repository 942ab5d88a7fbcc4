// Numbers parse the same whatever the process locale. Under de_DE (decimal comma) strtod and
// std::stod read "1.57" as 1; the loader must still read 1.57. The test runs under
// de_DE.UTF-8: the system's if installed, else one compiled into a temporary LOCPATH by
// localedef (glibc's libc-bin, found by CMake: CHAINDYN_LOCALEDEF) from glibc's de_DE source
// (Debian's `locales` package, which scripts/install-deps.sh --build installs). Without either
// it skips, naming what is missing. It sets both the C locale (setlocale: strtod, scanf) and the
// global C++ locale (default-constructed streams).
#include <gtest/gtest.h>

#include <clocale>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <locale>
#include <unistd.h>

#include "tests/urdf/urdf_test_util.hpp"

namespace chaindyn::test {
namespace {

namespace fs = std::filesystem;

const char* kUrdf = R"(<robot name="loc">
  <link name="base"/>
  <link name="a">
    <inertial><origin xyz="0.125 -0.5 1.75" rpy="0.25 0.5 1.57"/><mass value="1.5"/>
      <inertia ixx="0.0125" ixy="0.00125" ixz="0" iyy="0.025" iyz="0" izz="0.0275"/></inertial>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0.1 0.2 0.3" rpy="1.57 0 0.785"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-1.57" upper="2.5" effort="12.5" velocity="3.25"/><dynamics damping="0.75" friction="0.5"/>
  </joint>
</robot>)";

// Where glibc's locale sources are (Debian: /usr/share/i18n/locales, from `locales`).
const fs::path kLocaleSources = "/usr/share/i18n/locales";

// Switches the process to de_DE.UTF-8. Empty on success; otherwise why no such locale can be
// had: `skip` says whether that is a missing optional tool (skip) or a failure of one present.
std::string UseGermanLocale(fs::path& generated, bool& skip) {
  skip = true;
  for (const char* name : {"de_DE.UTF-8", "de_DE.utf8"})
    if (std::setlocale(LC_ALL, name)) {
      std::locale::global(std::locale(name));
      return "";
    }
  const std::string localedef = CHAINDYN_LOCALEDEF;
  if (localedef.empty()) return "no de_DE locale installed and CMake found no localedef (glibc's libc-bin)";
  if (!fs::exists(kLocaleSources / "de_DE"))
    return "no de_DE locale installed and no " + (kLocaleSources / "de_DE").string() +
           " for localedef (Debian's locales package: scripts/install-deps.sh --build)";
  skip = false;
  generated = fs::temp_directory_path() / ("chaindyn_locale_" + std::to_string(::getpid()));
  fs::create_directories(generated);
  const fs::path log = generated / "localedef.log";
  // localedef exits 1 for warnings it still writes the locale with: the files decide.
  const std::string cmd = "'" + localedef + "' -i de_DE -f UTF-8 '" + (generated / "de_DE.UTF-8").string() +
                          "' >'" + log.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  if (!fs::exists(generated / "de_DE.UTF-8" / "LC_NUMERIC")) {
    std::ifstream in(log);
    const std::string out((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return localedef + " -i de_DE -f UTF-8 wrote no locale (status " + std::to_string(status) + "): " + out;
  }
  ::setenv("LOCPATH", generated.c_str(), 1);
  if (!std::setlocale(LC_ALL, "de_DE.UTF-8")) return "setlocale rejects the de_DE.UTF-8 that localedef wrote";
  std::locale::global(std::locale("de_DE.UTF-8"));
  return "";
}

TEST(UrdfLocale, NumbersParseTheSameUnderAGermanLocale) {
  const urdf::Robot ref = urdf::LoadUrdfString(kUrdf, "");
  fs::path generated;
  bool skip = false;
  if (const std::string why = UseGermanLocale(generated, skip); !why.empty()) {
    if (!generated.empty()) fs::remove_all(generated);
    if (skip) GTEST_SKIP() << why;
    FAIL() << why;
  }
  // The locale really is in effect: the C library now stops at the '.'.
  EXPECT_EQ(std::strtod("1.57", nullptr), 1.0);
  EXPECT_EQ(std::stod("1.57"), 1.0);
  urdf::Robot de;
  try {
    de = urdf::LoadUrdfString(kUrdf, "");
  } catch (...) {
    std::setlocale(LC_ALL, "C");
    std::locale::global(std::locale::classic());
    throw;
  }
  std::setlocale(LC_ALL, "C");
  std::locale::global(std::locale::classic());
  if (!generated.empty()) fs::remove_all(generated);

  const Model& a = ref.model;
  const Model& b = de.model;
  EXPECT_EQ(b.M[0].p, Vector3d(0.1, 0.2, 0.3));
  EXPECT_EQ(b.M[0].R, a.M[0].R);
  EXPECT_EQ(b.joints[0].A, a.joints[0].A);
  EXPECT_DOUBLE_EQ(b.joints[0].A[1], 0.6);
  EXPECT_EQ(b.joints[0].limits.lower, -1.57);
  EXPECT_EQ(b.joints[0].limits.upper, 2.5);
  EXPECT_EQ(b.joints[0].limits.effort, 12.5);
  EXPECT_EQ(b.joints[0].limits.velocity, 3.25);
  EXPECT_EQ(b.joints[0].damping, 0.75);
  EXPECT_EQ(b.joints[0].friction, 0.5);
  EXPECT_EQ(b.inertia[0].mass, 1.5);
  EXPECT_EQ(b.inertia[0].com, Vector3d(0.125, -0.5, 1.75));
  EXPECT_EQ(b.inertia[0].inertia_com, a.inertia[0].inertia_com);
}

}  // namespace
}  // namespace chaindyn::test
