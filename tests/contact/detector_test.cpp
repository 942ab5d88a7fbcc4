// The narrow phase (contact/detector.cpp) and the shapes (contact/geometry.cpp): contacts of
// primitives with the plane and with each other against their closed forms.
#include "contact/detector.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "contact/geometry.hpp"
#include "core/rigid_body_motions.hpp"

namespace chaindyn::contact {
namespace {

Shape Make(ShapeType t, const Vector3d& size, int body = 0) {
  Shape s;
  s.type = t;
  s.size = size;
  s.body = body;
  return s;
}

SE3 At(const Vector3d& p, const Matrix3d& R = Matrix3d::Identity()) { return SE3(R, p); }

TEST(PlaneContacts, SphereBoxCylinderAgainstClosedForms) {
  std::vector<ContactPoint> c;
  PlaneContacts(Make(ShapeType::kSphere, {0.1, 0, 0}), At({0.3, 0.2, 0.095}), 0.0, 0.01, c);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR(c[0].depth, 0.005, 1e-15);
  EXPECT_LT((c[0].point - Vector3d(0.3, 0.2, -0.005)).norm(), 1e-15);
  EXPECT_EQ(c[0].normal, Vector3d::UnitZ());
  // a box tilted 30 deg about x: its lowest edge (2 corners) at z = centre - (h/2 cos + w/2 sin)
  c.clear();
  const double a = 30 * M_PI / 180;
  const Matrix3d R = Eigen::AngleAxisd(a, Vector3d::UnitX()).toRotationMatrix();
  const double low = 0.5 * 0.2 * std::cos(a) + 0.5 * 0.4 * std::sin(a);
  PlaneContacts(Make(ShapeType::kBox, {0.1, 0.4, 0.2}), At({0, 0, low - 0.002}, R), 0.0, 0.01, c);
  ASSERT_EQ(c.size(), 2u);
  for (const auto& p : c) EXPECT_NEAR(p.depth, 0.002, 1e-12);
  // a cylinder lying on its side (axis along x): both caps' lowest rim points at depth 0.003
  c.clear();
  const Matrix3d Ry = Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitY()).toRotationMatrix();
  PlaneContacts(Make(ShapeType::kCylinder, {0.05, 0.3, 0}), At({0, 0, 0.047}, Ry), 0.0, 0.01, c);
  ASSERT_EQ(c.size(), 2u);
  for (const auto& p : c) {
    EXPECT_NEAR(p.depth, 0.003, 1e-12);
    EXPECT_NEAR(std::abs(p.point.x()), 0.15, 1e-12);
  }
  // standing on a cap: four rim points, all at the same depth; gaps beyond the margin give nothing
  c.clear();
  PlaneContacts(Make(ShapeType::kCylinder, {0.05, 0.3, 0}), At({0, 0, 0.149}), 0.0, 0.01, c);
  ASSERT_EQ(c.size(), 4u);
  for (const auto& p : c) EXPECT_NEAR(p.depth, 0.001, 1e-12);
  c.clear();
  PlaneContacts(Make(ShapeType::kSphere, {0.1, 0, 0}), At({0, 0, 0.2}), 0.0, 0.01, c);
  EXPECT_TRUE(c.empty());
}

TEST(ShapePairContacts, SpheresAndBoxesPushApartAlongTheCentreLine) {
  std::vector<ContactPoint> c;
  // sphere a above sphere b, overlapping by 0.01: a is pushed up (+z)
  ShapePairContacts(Make(ShapeType::kSphere, {0.1, 0, 0}, 1), At({0, 0, 0.19}),
                    Make(ShapeType::kSphere, {0.1, 0, 0}, 0), At({0, 0, 0}), c);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR(c[0].depth, 0.01, 1e-9);
  EXPECT_LT((c[0].normal - Vector3d::UnitZ()).norm(), 1e-9);
  EXPECT_EQ(c[0].body, 1);
  EXPECT_EQ(c[0].other_body, 0);
  // a sphere resting 2 mm into a box's top face: pushed up, depth 2 mm
  c.clear();
  ShapePairContacts(Make(ShapeType::kSphere, {0.05, 0, 0}, 0), At({0.1, 0, 0.248}),
                    Make(ShapeType::kBox, {1, 1, 0.4}, -1), At({0, 0, 0}), c);
  ASSERT_GE(c.size(), 1u);
  EXPECT_NEAR(c[0].depth, 0.002, 1e-6);
  EXPECT_LT((c[0].normal - Vector3d::UnitZ()).norm(), 1e-6);
  // apart: nothing
  c.clear();
  ShapePairContacts(Make(ShapeType::kSphere, {0.1, 0, 0}, 1), At({0, 0, 0.21}),
                    Make(ShapeType::kSphere, {0.1, 0, 0}, 0), At({0, 0, 0}), c);
  EXPECT_TRUE(c.empty());
}

TEST(ConvexHull, OfACubeCloudIsItsCornersAndTwelveTriangles) {
  std::vector<Vector3d> pts;
  for (int i = 0; i < 8; ++i) pts.emplace_back((i & 1) ? 1 : -1, (i & 2) ? 1 : -1, (i & 4) ? 1 : -1);
  for (int i = 0; i < 50; ++i) pts.emplace_back(std::sin(i) * 0.9, std::cos(3 * i) * 0.9, std::sin(7 * i) * 0.9);
  const Hull h = ConvexHull(pts);
  EXPECT_EQ(h.vertices.size(), 8u);
  EXPECT_EQ(h.triangles.size(), 36u);
  // outward triangles: every normal points away from the centre
  for (std::size_t t = 0; t < h.triangles.size(); t += 3) {
    const Vector3d& a = h.vertices[h.triangles[t]];
    const Vector3d n = (h.vertices[h.triangles[t + 1]] - a).cross(h.vertices[h.triangles[t + 2]] - a);
    EXPECT_GT(n.dot(a), 0);
  }
  // a convex box made of the hull collides with the plane like the box primitive
  Shape s = Make(ShapeType::kConvex, Vector3d::Zero());
  s.hull = std::make_shared<Hull>(h);
  std::vector<ContactPoint> c;
  PlaneContacts(s, At({0, 0, 0.999}), 0.0, 1e-4, c);
  ASSERT_EQ(c.size(), 4u);
  for (const auto& p : c) EXPECT_NEAR(p.depth, 0.001, 1e-12);
  // and with a sphere through FCL (GJK/EPA): sphere of radius 0.5 at z = 1.4 overlaps by 0.1
  c.clear();
  ShapePairContacts(Make(ShapeType::kSphere, {0.5, 0, 0}, 1), At({0, 0, 1.4}), s, At({0, 0, 0}), c);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR(c[0].depth, 0.1, 1e-3);
  EXPECT_LT((c[0].normal - Vector3d::UnitZ()).norm(), 1e-3);
  EXPECT_THROW(ConvexHull({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0.5, 0.5, 0}}), std::runtime_error);
}

}  // namespace
}  // namespace chaindyn::contact

#include "core/urdf/robot.hpp"

namespace chaindyn::contact {
namespace {

TEST(ShapesOf, MergedLinksKeepTheirPlacementAndBareLinksAreListed) {
  const char* xml = R"(<robot name="s"><link name="base"/>
    <joint name="j" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
      <collision><geometry><box size="0.1 0.2 0.3"/></geometry></collision></link>
    <joint name="f" type="fixed"><parent link="a"/><child link="tool"/><origin xyz="0 0 0.5" rpy="1.5707963267948966 0 0"/></joint>
    <link name="tool"><collision><origin xyz="0 0.1 0"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  </robot>)";
  const urdf::Robot robot = urdf::LoadUrdfString(xml, "");
  const RobotShapes s = ShapesOf(robot);
  ASSERT_EQ(s.shapes.size(), 2u);
  EXPECT_EQ(s.shapes[1].body, 0);
  // the tool's y is a's z after the roll of 90 degrees: the sphere's centre at (0, 0, 0.6) in {a}
  EXPECT_LT((s.shapes[1].placement.p - Vector3d(0, 0, 0.6)).norm(), 1e-12);
  ASSERT_EQ(s.bare_links.size(), 1u);
  EXPECT_EQ(s.bare_links[0], "base");
  EXPECT_EQ(NoCollisionGeometryDetail(s), "links without <collision> touch nothing: 'base'");
  RobotShapes all = s;
  all.bare_links.clear();
  EXPECT_EQ(NoCollisionGeometryDetail(all), "");
}

}  // namespace
}  // namespace chaindyn::contact
