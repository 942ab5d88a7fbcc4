// Golden images: a small picture per robot (the in-code Arm3 and every bundled robot in
// robots/<name>/<name>.urdf) compared with tests/render/golden/<name>.png within a tolerance.
// After a deliberate change of the picture, regenerate them: scripts/regen-goldens.sh
// (runs this test with CHAINDYN_REGEN_GOLDENS=1), then LOOK at them before committing.
// CHAINDYN_RENDER_PREVIEW_DIR=<dir> also writes 640 x 480 previews there.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <fstream>
#include <sstream>

#include "render/png.hpp"
#include "render/renderer.hpp"
#include "render_test_robots.hpp"

namespace chaindyn::render {
namespace {
namespace fs = std::filesystem;

const fs::path kSource = CHAINDYN_SOURCE_DIR;
const fs::path kGoldenDir = kSource / "tests" / "render" / "golden";
constexpr int kW = 160, kH = 120;
// A pixel differs when a channel is off by more than kPixelTol; at most kFraction may differ
// (rasterisation rounding of another llvmpipe/Mesa build moves edge pixels, not shapes).
constexpr int kPixelTol = 24;
constexpr double kFraction = 0.01;

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A fixed, non-trivial pose inside the limits: q_i = 0.5 sin(1.7 i + 0.6), clamped; prismatic
// joints at 40% of their travel.
VectorXd ShowcasePose(const Model& m) {
  VectorXd q(m.dof());
  for (int i = 0; i < m.dof(); ++i) {
    const JointLimits& l = m.joints[i].limits;
    const bool bounded = std::isfinite(l.lower) && std::isfinite(l.upper);
    if (m.joints[i].type == JointType::kPrismatic) q[i] = bounded ? l.lower + 0.4 * (l.upper - l.lower) : 0.0;
    else q[i] = bounded ? std::clamp(0.5 * std::sin(1.7 * i + 0.6), l.lower, l.upper) : 0.5 * std::sin(1.7 * i + 0.6);
  }
  return q;
}

void CheckGolden(const std::string& name, const urdf::Robot& robot, const RobotMeshes& meshes) {
  const Scene scene = BuildScene(robot, ShowcasePose(robot.model), &meshes.local_bounds);
  RenderOptions o;
  o.width = kW;
  o.height = kH;
  Renderer r;
  const Image img = r.Render(scene, meshes, o);
  if (const char* dir = std::getenv("CHAINDYN_RENDER_PREVIEW_DIR")) {
    RenderOptions big;
    big.triads = true;
    fs::create_directories(dir);
    std::ofstream(fs::path(dir) / (name + ".png"), std::ios::binary) << r.RenderPng(scene, meshes, big);
  }
  // it looks like something: a robot covers between 3% and 70% of the picture
  long fg = 0;
  const std::uint8_t bg[3] = {static_cast<std::uint8_t>(o.background.r * 255 + 0.5f),
                              static_cast<std::uint8_t>(o.background.g * 255 + 0.5f),
                              static_cast<std::uint8_t>(o.background.b * 255 + 0.5f)};
  for (size_t i = 0; i < img.rgba.size(); i += 4)
    fg += std::abs(img.rgba[i] - bg[0]) + std::abs(img.rgba[i + 1] - bg[1]) + std::abs(img.rgba[i + 2] - bg[2]) > 30;
  EXPECT_GT(fg, 0.03 * kW * kH) << name;
  EXPECT_LT(fg, 0.70 * kW * kH) << name;

  const fs::path golden = kGoldenDir / (name + ".png");
  if (std::getenv("CHAINDYN_REGEN_GOLDENS")) {
    fs::create_directories(kGoldenDir);
    std::ofstream(golden, std::ios::binary) << EncodePng(img.rgba.data(), kW, kH, false, PngOptions{9, false, false});
    std::cout << "wrote " << golden << "\n";
    return;
  }
  ASSERT_TRUE(fs::exists(golden)) << golden << " is missing: run scripts/regen-goldens.sh and look at the result";
  int w = 0, h = 0;
  const auto ref = DecodePng(ReadFile(golden), w, h);
  ASSERT_EQ(w, kW);
  ASSERT_EQ(h, kH);
  long differ = 0;
  int worst = 0;
  for (size_t i = 0; i < ref.size(); i += 4) {
    int d = 0;
    for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(ref[i + c] - img.rgba[i + c]));
    differ += d > kPixelTol;
    worst = std::max(worst, d);
  }
  EXPECT_LE(differ, kFraction * kW * kH) << name << ": " << differ << " pixels differ by more than " << kPixelTol
                                          << " (worst " << worst << "); if the change is deliberate, run "
                                          << "scripts/regen-goldens.sh and look at the images";
}

TEST(Golden, Arm3) {
  const urdf::Robot robot = test::Arm3();
  RobotMeshes none;
  none.meshes.resize(robot.visuals.size());
  none.local_bounds.resize(robot.visuals.size());
  CheckGolden("arm3", robot, none);
}

#ifdef CHAINDYN_HAVE_URDF
std::vector<std::string> BundledRobots() {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(kSource / "robots"))
    if (e.is_directory() && fs::exists(e.path() / (e.path().filename().string() + ".urdf")))
      names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(Golden, EveryBundledRobot) {
  const auto names = BundledRobots();
  ASSERT_FALSE(names.empty());
  MeshCache cache;
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    urdf::LoadOptions lo;
    lo.package_paths = {kSource / "robots"};
    const urdf::Robot robot = urdf::LoadUrdfFile(kSource / "robots" / name / (name + ".urdf"), lo);
    const RobotMeshes meshes = LoadRobotMeshes(robot, cache, /*strict=*/true);
    EXPECT_GT(robot.visuals.size(), 0u);
    CheckGolden(name, robot, meshes);
  }
}
#endif

}  // namespace
}  // namespace chaindyn::render
