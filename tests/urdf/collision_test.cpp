// <collision> elements (core/urdf/robot.cpp: AddCollisions): geometry, placement on merged
// bodies, missing meshes, and the bundled robots' shapes.
#include <gtest/gtest.h>

#include <set>

#include "core/rigid_body_motions.hpp"
#include "tests/urdf/urdf_test_util.hpp"

namespace chaindyn::test {
namespace {

using urdf::GeometryType;
using urdf::LoadUrdfString;

const char* kUrdf = R"(<robot name="c">
  <link name="base"><collision><geometry><box size="1 2 0.1"/></geometry></collision></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0 0 0.5"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    <collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.05" length="0.4"/></geometry></collision>
    <collision><geometry><sphere radius="0.07"/></geometry></collision></link>
  <joint name="f" type="fixed"><parent link="a"/><child link="tool"/><origin xyz="0.3 0 0" rpy="0 0 1.5707963267948966"/></joint>
  <link name="tool"><collision><origin xyz="0.1 0 0"/><geometry><sphere radius="0.02"/></geometry></collision></link>
  <joint name="g" type="fixed"><parent link="tool"/><child link="bare"/></joint>
  <link name="bare"/>
</robot>)";

TEST(UrdfCollision, ReadsEveryShapeOnItsLinkFrame) {
  const auto r = LoadUrdfString(kUrdf, "");
  ASSERT_EQ(r.collisions.size(), 4u);
  EXPECT_EQ(r.collisions[0].link, "base");
  EXPECT_EQ(r.collisions[0].type, GeometryType::kBox);
  EXPECT_EQ(r.collisions[0].size, Vector3d(1, 2, 0.1));
  EXPECT_EQ(r.collisions[1].type, GeometryType::kCylinder);
  EXPECT_EQ(r.collisions[1].size, Vector3d(0.05, 0.4, 0));
  EXPECT_LT((r.collisions[1].origin.p - Vector3d(0, 0, 0.2)).norm(), 1e-15);
  EXPECT_EQ(r.collisions[2].type, GeometryType::kSphere);
  EXPECT_EQ(r.collisions[2].size[0], 0.07);
  EXPECT_TRUE(r.load_warnings.empty());  // links without shapes warn in contact simulations only
}

TEST(UrdfCollision, MergedLinkKeepsItsShapeAtItsPlacement) {
  const auto r = LoadUrdfString(kUrdf, "");
  const urdf::Collision& c = r.collisions[3];
  EXPECT_EQ(c.link, "tool");
  const Frame& f = r.model.frames[c.frame];
  EXPECT_EQ(f.body, 0);  // merged into body "a"
  // shape centre in {a}: the fixed joint's origin, then 0.1 along the tool's x (= a's y)
  const Vector3d centre = (f.placement * c.origin).p;
  EXPECT_LT((centre - Vector3d(0.3, 0.1, 0)).norm(), 1e-12);
}

TEST(UrdfCollision, MissingCollisionMeshTouchesNothingAndWarns) {
  const std::string xml = R"(<robot name="m"><link name="base"/>
    <joint name="j" type="prismatic"><parent link="base"/><child link="a"/><axis xyz="1 0 0"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
      <collision><geometry><mesh filename="nowhere.stl"/></geometry></collision></link></robot>)";
  const auto r = LoadUrdfString(xml, std::filesystem::temp_directory_path());
  EXPECT_TRUE(r.collisions.empty());
  ASSERT_EQ(r.load_warnings.size(), 1u);
  EXPECT_EQ(r.load_warnings[0].kind, "mesh_missing");
  urdf::LoadOptions strict;
  strict.require_meshes = true;
  EXPECT_THROW(LoadUrdfString(xml, std::filesystem::temp_directory_path(), strict), urdf::UrdfError);
}

// Every moving body of every bundled robot carries at least one collision shape, and every
// collision mesh resolves to a file.
TEST(UrdfCollision, BundledRobotsCoverEveryMovingBody) {
  for (const char* name : {"panda", "ur5", "iiwa14", "planar_2r", "scara", "mr_example", "gen3_robotiq_2f_85"}) {
    const auto r = LoadBundled(name);
    std::set<int> bodies;
    for (const auto& c : r.collisions) {
      bodies.insert(r.model.frames[c.frame].body);
      if (c.type == GeometryType::kMesh) {
        EXPECT_TRUE(std::filesystem::exists(c.mesh_path)) << name << " " << c.mesh_uri;
      }
    }
    for (int i = 0; i < r.model.dof(); ++i)
      EXPECT_TRUE(bodies.count(i)) << name << ": body " << r.model.body_names[i] << " has no collision shape";
  }
}

}  // namespace
}  // namespace chaindyn::test
