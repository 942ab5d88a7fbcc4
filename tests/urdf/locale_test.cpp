// Numbers parse the same whatever the process locale. Under de_DE (decimal comma) strtod and
// std::stod read "1.57" as 1; the loader must still read 1.57. The test runs under
// de_DE.UTF-8: the system's if installed, else one compiled with localedef into a temporary
// LOCPATH (glibc's de_DE source comes with Debian's `locales` package). It sets both the C
// locale (setlocale: strtod, scanf) and the global C++ locale (default-constructed streams).
#include <gtest/gtest.h>

#include <clocale>
#include <cstdlib>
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

// Switches the process to de_DE.UTF-8; false if no such locale can be had.
bool UseGermanLocale(fs::path& generated) {
  for (const char* name : {"de_DE.UTF-8", "de_DE.utf8"})
    if (std::setlocale(LC_ALL, name)) {
      std::locale::global(std::locale(name));
      return true;
    }
  generated = fs::temp_directory_path() / ("chaindyn_locale_" + std::to_string(::getpid()));
  fs::create_directories(generated);
  const std::string cmd = "localedef -i de_DE -f UTF-8 '" + (generated / "de_DE.UTF-8").string() + "' >/dev/null 2>&1";
  if (std::system(cmd.c_str()) == -1 || !fs::exists(generated / "de_DE.UTF-8" / "LC_NUMERIC")) return false;
  ::setenv("LOCPATH", generated.c_str(), 1);
  if (!std::setlocale(LC_ALL, "de_DE.UTF-8")) return false;
  std::locale::global(std::locale("de_DE.UTF-8"));
  return true;
}

TEST(UrdfLocale, NumbersParseTheSameUnderAGermanLocale) {
  const urdf::Robot ref = urdf::LoadUrdfString(kUrdf, "");
  fs::path generated;
  if (!UseGermanLocale(generated)) GTEST_SKIP() << "no de_DE locale and localedef could not build one";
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
