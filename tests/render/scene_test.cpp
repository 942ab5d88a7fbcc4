// Scene stage, no GL: drawable poses against forward kinematics and against closed forms.
#include "render/scene.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/forward_kinematics.hpp"
#include "render_test_robots.hpp"

namespace chaindyn::render {
namespace {

double PoseError(const SE3& a, const SE3& b) { return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff(); }

TEST(BuildScene, PosesEqualFramePoseTimesVisualOrigin) {
  const urdf::Robot robot = test::RandomTreeRobot(9, 7);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-2, 2);
  Data data(robot.model);
  for (int trial = 0; trial < 10; ++trial) {
    VectorXd q(robot.model.dof());
    for (int i = 0; i < q.size(); ++i) q[i] = U(rng);
    const Scene scene = BuildScene(robot, q);
    ASSERT_EQ(scene.drawables.size(), robot.visuals.size());
    for (size_t v = 0; v < robot.visuals.size(); ++v) {
      const Drawable& d = scene.drawables[v];
      EXPECT_EQ(d.visual, static_cast<int>(v));
      // independent path: FramePose (4x4, its own FK call) times the visual origin
      const SE3 expected = SE3(FramePose(robot.model, data, q, robot.visuals[v].frame)) * robot.visuals[v].origin;
      EXPECT_LT(PoseError(d.pose, expected), 1e-12) << "visual " << v;
      EXPECT_EQ(d.body, robot.model.frames[robot.visuals[v].frame].body);
    }
  }
}

TEST(BuildScene, Arm3MatchesClosedForm) {
  // planar in x-z after joint1: the tip sphere centre at
  //   R_z(q1) (l2 cos q2 + l3 cos(q2+q3), 0, h - l2 sin q2 - l3 sin(q2+q3)),  l2 = 0.5, l3 = 0.3, h = 0.45
  // (rotation about +y by q tilts +x towards -z).
  const urdf::Robot robot = test::Arm3();
  const double q1 = 0.7, q2 = -0.4, q3 = 1.1;
  VectorXd q(3);
  q << q1, q2, q3;
  const Scene scene = BuildScene(robot, q);
  const double r = 0.5 * std::cos(q2) + 0.3 * std::cos(q2 + q3);
  const Vector3d tip(std::cos(q1) * r, std::sin(q1) * r, 0.45 - 0.5 * std::sin(q2) - 0.3 * std::sin(q2 + q3));
  EXPECT_LT((scene.drawables[4].pose.p - tip).norm(), 1e-12);
  EXPECT_LT((scene.tip.p - tip).norm(), 1e-12);
  // the base plate does not move
  EXPECT_LT((scene.drawables[0].pose.p - Vector3d(0, 0, 0.025)).norm(), 1e-15);
  EXPECT_EQ(scene.drawables[2].shape, Shape::kBox);
  EXPECT_EQ(scene.drawables[1].shape, Shape::kCylinder);
  EXPECT_EQ(scene.drawables[1].scale, Vector3d(0.06, 0.06, 0.4));  // (r, r, length)
  EXPECT_EQ(scene.drawables[4].scale, Vector3d::Constant(0.05));
}

TEST(BuildScene, MovingJointKMovesExactlyTheDrawablesAfterIt) {
  const urdf::Robot robot = test::RandomTreeRobot(10, 11);
  const int n = robot.model.dof();
  const VectorXd q0 = VectorXd::Constant(n, 0.3);
  const Scene before = BuildScene(robot, q0);
  for (int k = 0; k < n; ++k) {
    VectorXd q = q0;
    q[k] += 0.5;
    const Scene after = BuildScene(robot, q);
    int moved = 0;
    for (size_t v = 0; v < before.drawables.size(); ++v) {
      const int body = before.drawables[v].body;
      const bool should_move = body >= 0 && robot.model.InSubtree(k, body);
      const double err = PoseError(before.drawables[v].pose, after.drawables[v].pose);
      if (should_move) {
        EXPECT_GT(err, 1e-6) << "joint " << k << " visual " << v;
        ++moved;
      } else {
        EXPECT_EQ(err, 0.0) << "joint " << k << " visual " << v;
      }
    }
    EXPECT_GE(moved, 1);
  }
}

TEST(BuildScene, BoundsContainEveryPrimitiveCorner) {
  const urdf::Robot robot = test::Arm3();
  VectorXd q(3);
  q << 0.3, -1.0, 0.5;
  const Scene scene = BuildScene(robot, q);
  for (const Drawable& d : scene.drawables) {
    const AlignedBox3d local = PrimitiveBounds(d.shape, d.scale);
    for (int c = 0; c < 8; ++c) {
      const Vector3d p = d.pose.transformPoint(local.corner(static_cast<AlignedBox3d::CornerType>(c)));
      EXPECT_TRUE(scene.bounds.contains(p)) << p.transpose();
    }
  }
  // and it is tight: the sphere's top is the highest point of this pose or below the link boxes
  EXPECT_LT(scene.bounds.max().z(), 1.2);
  EXPECT_GT(scene.bounds.volume(), 0.0);
}

TEST(BuildScene, MeshBoundsExtendTheSceneBounds) {
  urdf::Robot robot = test::Arm3();
  urdf::Visual v = robot.visuals[3];
  v.type = urdf::GeometryType::kMesh;
  v.mesh_path = "/nonexistent/m.stl";
  robot.visuals.push_back(v);
  std::vector<AlignedBox3d> mb(robot.visuals.size());
  mb.back() = AlignedBox3d(Vector3d(0, -0.1, -0.1), Vector3d(3.0, 0.1, 0.1));  // a 3 m long mesh
  const VectorXd q = VectorXd::Zero(3);
  const Scene without = BuildScene(robot, q);
  const Scene with = BuildScene(robot, q, &mb);
  EXPECT_LT(without.bounds.max().x(), 1.0);
  // link3 starts at x = 0.5 and the visual origin is 0.15 further: 0.65 + 3.0
  EXPECT_NEAR(with.bounds.max().x(), 3.65, 1e-12);
  EXPECT_EQ(with.drawables.back().shape, Shape::kMesh);
  EXPECT_EQ(with.drawables.back().mesh_path, std::filesystem::path("/nonexistent/m.stl"));
}

TEST(BuildScene, RejectsWrongSizeAndNonFiniteQ) {
  const urdf::Robot robot = test::Arm3();
  try {
    BuildScene(robot, VectorXd::Zero(2));
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "q");
  }
  VectorXd q = VectorXd::Zero(3);
  q[1] = std::nan("");
  EXPECT_THROW(BuildScene(robot, q), InvalidArgument);
  std::vector<AlignedBox3d> wrong(2);
  EXPECT_THROW(BuildScene(robot, VectorXd::Zero(3), &wrong), InvalidArgument);
}

TEST(TransformBox, RotatedUnitBoxHasTheRotatedExtent) {
  const SE3 T(RpyToRotation(0, 0, M_PI / 4), Vector3d(1, 2, 3));
  const AlignedBox3d b = TransformBox(T, AlignedBox3d(Vector3d(-1, -1, -1), Vector3d(1, 1, 1)));
  EXPECT_NEAR(b.max().x(), 1 + std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(b.min().y(), 2 - std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(b.max().z(), 4, 1e-12);
  EXPECT_TRUE(TransformBox(T, AlignedBox3d()).isEmpty());
}

}  // namespace
}  // namespace chaindyn::render
