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
    std::ofstream(golden, std::ios::binary) << EncodePng(img.rgba.data(), kW, kH, false, PngOptions{9, PngFilter::kAdaptive, false});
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

namespace chaindyn::render {
namespace {

#ifdef CHAINDYN_HAVE_URDF
// Kinova Gen3 as Kinova publishes it (package://kortex_description/... STL meshes, CAD
// inertias), every mesh through the converter.
TEST(Golden, KinovaGen3AsPublished) {
  urdf::LoadOptions lo;
  lo.package_paths = {kSource / "tests/data/realworld"};
  const urdf::Robot robot = urdf::LoadUrdfFile(
      kSource / "tests/data/realworld/kortex_description/arms/gen3/7dof/urdf/GEN3-7DOF-NOVISION_FOR_URDF_ARM_V12.urdf", lo);
  MeshCache cache;
  const RobotMeshes meshes = LoadRobotMeshes(robot, cache, /*strict=*/true);
  EXPECT_GE(robot.visuals.size(), 8u);
  EXPECT_TRUE(meshes.warnings.empty());
  CheckGolden("kinova_gen3", robot, meshes);
}
#endif

// One L-shaped part (a long bar up, a short foot along +x, a red and a blue material) written
// twice: as COLLADA Z_UP in metres and as COLLADA Y_UP in millimetres (its coordinates turned
// so that the file's +y is up). With the up axis honoured (MeshLimits::convert) they are the
// same shape drawn side by side: after the up-axis and unit are applied both stand upright along
// the link's +z. By default (rviz's rule) the up axis is ignored and the Y_UP one lies along +y.
std::string LDae(bool y_up) {
  // bar: 0.04 x 0.04 x 0.4 box from z = 0; foot: 0.2 x 0.04 x 0.04 along +x at the bottom
  auto box = [&](double x0, double y0, double z0, double x1, double y1, double z1) {
    std::string pos;
    const double s = y_up ? 1000 : 1;  // millimetres in the Y_UP file
    for (int i = 0; i < 8; ++i) {
      const double x = (i & 1) ? x1 : x0, y = (i & 2) ? y1 : y0, z = (i & 4) ? z1 : z0;
      // link (x, y, z) -> Y_UP file (x, z, -y): the inverse of (x, -z, y)
      const double fx = x, fy = y_up ? z : y, fz = y_up ? -y : z;
      pos += std::to_string(s * fx) + " " + std::to_string(s * fy) + " " + std::to_string(s * fz) + " ";
    }
    return pos;
  };
  const std::string quads = "0 2 3 0 3 1 4 5 7 4 7 6 0 1 5 0 5 4 2 6 7 2 7 3 0 4 6 0 6 2 1 3 7 1 7 5";
  auto geometry = [&](const std::string& id, const std::string& pos) {
    return "<geometry id=\"" + id + "\"><mesh><source id=\"" + id + "-p\"><float_array id=\"" + id + "-a\" count=\"24\">" + pos +
           "</float_array><technique_common><accessor source=\"#" + id + "-a\" count=\"8\" stride=\"3\"><param name=\"X\" "
           "type=\"float\"/><param name=\"Y\" type=\"float\"/><param name=\"Z\" type=\"float\"/></accessor></technique_common>"
           "</source><vertices id=\"" + id + "-v\"><input semantic=\"POSITION\" source=\"#" + id + "-p\"/></vertices>"
           "<triangles material=\"m\" count=\"12\"><input semantic=\"VERTEX\" source=\"#" + id + "-v\" offset=\"0\"/><p>" + quads +
           "</p></triangles></mesh></geometry>";
  };
  auto effect = [](const std::string& id, const std::string& rgb) {
    return "<effect id=\"" + id + "\"><profile_COMMON><technique sid=\"c\"><phong><diffuse><color>" + rgb +
           " 1</color></diffuse></phong></technique></profile_COMMON></effect>";
  };
  auto node = [](const std::string& g, const std::string& m) {
    return "<node id=\"n" + g + "\"><instance_geometry url=\"#" + g + "\"><bind_material><technique_common><instance_material "
           "symbol=\"m\" target=\"#" + m + "\"/></technique_common></bind_material></instance_geometry></node>";
  };
  return "<?xml version=\"1.0\"?>\n<COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" version=\"1.4.1\">"
         "<asset><unit name=\"" + std::string(y_up ? "millimeter" : "meter") + "\" meter=\"" + (y_up ? "0.001" : "1") +
         "\"/><up_axis>" + (y_up ? "Y_UP" : "Z_UP") + "</up_axis></asset><library_effects>" + effect("r", "0.85 0.15 0.1") +
         effect("b", "0.1 0.3 0.85") + "</library_effects><library_materials><material id=\"R\"><instance_effect url=\"#r\"/>"
         "</material><material id=\"B\"><instance_effect url=\"#b\"/></material></library_materials><library_geometries>" +
         geometry("bar", box(-0.02, -0.02, 0, 0.02, 0.02, 0.4)) + geometry("foot", box(0.02, -0.02, 0, 0.2, 0.02, 0.04)) +
         "</library_geometries><library_visual_scenes><visual_scene id=\"s\">" + node("bar", "R") + node("foot", "B") +
         "</visual_scene></library_visual_scenes><scene><instance_visual_scene url=\"#s\"/></scene></COLLADA>\n";
}

TEST(Golden, ColladaYUpAndZUpStandTheSameWay) {
  const fs::path dir = test::TempDir("updown");
  test::WriteText(dir / "l_zup.dae", LDae(false));
  test::WriteText(dir / "l_yup.dae", LDae(true));
  urdf::Robot robot = test::Arm3();
  robot.visuals.clear();
  using G = urdf::GeometryType;
  for (const char* f : {"l_zup.dae", "l_yup.dae"}) {
    urdf::Visual v = test::MakeVisual(robot.model, "base", G::kMesh, Vector3d::Ones(),
                                      SE3(Matrix3d::Identity(), Vector3d(0, f[2] == 'z' ? -0.2 : 0.2, 0)), {}, false);
    v.mesh_path = dir / f;
    v.mesh_uri = f;
    robot.visuals.push_back(v);
  }
  MeshLimits honour;
  honour.convert.collada_honour_up_axis = true;
  MeshCache cache(honour);
  const RobotMeshes meshes = LoadRobotMeshes(robot, cache, /*strict=*/true);
  ASSERT_EQ(meshes.meshes[0]->parts.size(), 2u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(meshes.meshes[0]->bounds.min()[k], meshes.meshes[1]->bounds.min()[k], 1e-5);
    EXPECT_NEAR(meshes.meshes[0]->bounds.max()[k], meshes.meshes[1]->bounds.max()[k], 1e-5);
  }
  EXPECT_NEAR(meshes.meshes[1]->bounds.max().z(), 0.4, 1e-5);  // upright
  CheckGolden("collada_up_axis", robot, meshes);
  // The default: the Y_UP file's coordinates as written, (x, z, -y) of the upright L: its bar
  // along +y.
  MeshCache rviz;
  const RobotMeshes as_written = LoadRobotMeshes(robot, rviz, /*strict=*/true);
  EXPECT_NEAR(as_written.meshes[0]->bounds.max().z(), 0.4, 1e-5);
  EXPECT_NEAR(as_written.meshes[1]->bounds.max().y(), 0.4, 1e-5);
  EXPECT_NEAR(as_written.meshes[1]->bounds.max().z(), 0.02, 1e-5);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace chaindyn::render
