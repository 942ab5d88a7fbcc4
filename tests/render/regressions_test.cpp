// Published-robot cases reproduced by the small packages of tests/data/regressions, loaded as a
// user's package (package:// through its package.xml) and drawn: a URDF that says black over a
// coloured mesh draws the mesh's colour (rviz's rule), a COLLADA that declares Y_UP but is
// authored for rviz stands upright, a COLLADA whose cameras share a name is drawn, not a
// placeholder.
#include <gtest/gtest.h>

#include <array>

#include "render/renderer.hpp"
#include "render/scene.hpp"

namespace chaindyn::render {
namespace {
namespace fs = std::filesystem;

#ifdef CHAINDYN_HAVE_URDF
const fs::path kRegressions = fs::path(CHAINDYN_SOURCE_DIR) / "tests" / "data" / "regressions";

urdf::Robot LoadPackage(const std::string& package) {
  urdf::LoadOptions lo;
  lo.package_paths = {kRegressions};
  lo.require_meshes = true;
  return urdf::LoadUrdfFile(kRegressions / package / "urdf" / "arm.urdf", lo);
}

// The colour at the middle of the upper arm's mesh in a picture without grid.
std::array<int, 3> ArmColour(const urdf::Robot& robot, const RobotMeshes& meshes) {
  const Scene scene = BuildScene(robot, VectorXd::Zero(robot.model.dof()), &meshes.local_bounds);
  RenderOptions o;
  o.grid = false;
  Renderer r;
  const Image img = r.Render(scene, meshes, o);
  const auto& d = scene.drawables.at(0);
  const auto c = ProjectToPixel(r.last_camera(), img.width, img.height, d.pose.transformPoint(d.local_bounds.center()));
  const std::uint8_t* p = img.at(static_cast<int>(c.x()), static_cast<int>(c.y()));
  return {p[0], p[1], p[2]};
}

TEST(Regressions, BlackUrdfMaterialOverAColouredMeshDrawsTheMeshColour) {
  const urdf::Robot robot = LoadPackage("black_over_colour");
  ASSERT_EQ(robot.visuals.size(), 1u);
  ASSERT_TRUE(robot.visuals[0].has_color);  // the URDF says black
  EXPECT_EQ(robot.visuals[0].color.r, 0.0f);
  MeshCache cache;
  const RobotMeshes meshes = LoadRobotMeshes(robot, cache, /*strict=*/true);
  const auto c = ArmColour(robot, meshes);  // the mesh's orange (0.9, 0.5, 0.1), lit
  EXPECT_GT(c[0], 120) << c[0] << " " << c[1] << " " << c[2];
  EXPECT_GT(c[0], c[1] + 30);
  EXPECT_GT(c[1], c[2] + 30);
}

TEST(Regressions, YUpColladaAuthoredForRvizStandsUpright) {
  const urdf::Robot robot = LoadPackage("collada_y_up");
  MeshCache cache;
  const RobotMeshes meshes = LoadRobotMeshes(robot, cache, /*strict=*/true);
  ASSERT_TRUE(meshes.meshes[0]);
  EXPECT_NEAR(meshes.local_bounds[0].max().z(), 0.3, 1e-6);   // the bar along the link's +z
  EXPECT_NEAR(meshes.local_bounds[0].max().x(), 0.12, 1e-6);  // the foot along +x
  EXPECT_NEAR(meshes.local_bounds[0].min().y(), -0.02, 1e-6);
}

TEST(Regressions, ColladaWithCamerasSharingANameIsDrawn) {
  const urdf::Robot robot = LoadPackage("dae_duplicate_cameras");
  MeshCache cache;
  const RobotMeshes meshes = LoadRobotMeshes(robot, cache, /*strict=*/true);  // strict: a failure throws
  ASSERT_TRUE(meshes.meshes[0]);
  EXPECT_EQ(meshes.meshes[0]->triangles, 12u);
  EXPECT_TRUE(meshes.warnings.empty());
  const auto c = ArmColour(robot, meshes);  // its own blue (0.2, 0.4, 0.8), not the magenta placeholder
  EXPECT_GT(c[2], c[0] + 40) << c[0] << " " << c[1] << " " << c[2];
}
#endif

}  // namespace
}  // namespace chaindyn::render
