// The loader's floating cases: a `floating` joint from a world link, a `world` root fixed to the
// robot, robots without a moving joint, the root link's inertia; and the bundled solo12.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "core/centroidal.hpp"
#include "core/floating_base.hpp"
#include "core/forward_dynamics.hpp"
#include "core/forward_kinematics.hpp"
#include "core/mass_matrix.hpp"
#include "tests/urdf/urdf_test_util.hpp"

namespace chaindyn::test {
namespace {

using urdf::BaseMode;
using urdf::LoadOptions;
using urdf::LoadUrdfString;

std::string Inertial(double m) {
  return "<inertial><origin xyz=\"0.01 0.02 0.03\"/><mass value=\"" + std::to_string(m) +
         "\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.02\" iyz=\"0\" izz=\"0.03\"/></inertial>";
}
const std::string kLimit = "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>";

// world -(root_type)-> trunk (mass 2) -revolute-> leg (mass 0.5) [-fixed-> foot (mass 0.1)]
std::string Robot(const std::string& root_type, bool with_world = true, bool leg = true) {
  std::string s = "<robot name=\"r\">";
  if (with_world)
    s += "<link name=\"world\"/><joint name=\"root\" type=\"" + root_type +
         "\"><origin xyz=\"1 2 3\"/><parent link=\"world\"/><child link=\"trunk\"/></joint>";
  s += "<link name=\"trunk\">" + Inertial(2) + "</link>";
  if (leg)
    s += "<link name=\"leg\">" + Inertial(0.5) +
         "</link><joint name=\"hip\" type=\"revolute\"><origin xyz=\"0.1 0 0\"/><axis xyz=\"0 1 0\"/>"
         "<parent link=\"trunk\"/><child link=\"leg\"/>" + kLimit + "</joint>";
  s += "<link name=\"foot\">" + Inertial(0.1) + "</link><joint name=\"ankle\" type=\"fixed\"><origin xyz=\"0 0 -0.2\"/>"
       "<parent link=\"" + std::string(leg ? "leg" : "trunk") + "\"/><child link=\"foot\"/></joint></robot>";
  return s;
}

TEST(UrdfFloating, FloatingJointFromTheWorldMakesTheRobotFloat) {
  const urdf::Robot r = LoadUrdfString(Robot("floating"), "");
  const Model& m = r.model;
  EXPECT_TRUE(m.floating);
  EXPECT_TRUE(r.floating_in_urdf);
  EXPECT_EQ(r.dropped_world_link, "world");
  EXPECT_EQ(m.base_name, "trunk");
  EXPECT_EQ(m.FindFrame("world"), -1);
  EXPECT_EQ(m.dof(), 1);
  EXPECT_EQ(m.nq(), 8);
  EXPECT_EQ(m.nv(), 7);
  EXPECT_NEAR(m.base_inertia.mass, 2, 0);
  EXPECT_NEAR(m.RobotMass(), 2.6, 1e-15);  // the foot merges into the leg
  // the same URDF bolted: the world link still goes, the trunk is at the identity
  LoadOptions fixed;
  fixed.base = BaseMode::kFixed;
  const urdf::Robot rf = LoadUrdfString(Robot("floating"), "", fixed);
  EXPECT_FALSE(rf.model.floating);
  EXPECT_EQ(rf.model.base_name, "trunk");
  Data d(rf.model);
  EXPECT_NEAR(Centroidal(rf.model, d, VectorXd::Zero(1), VectorXd::Zero(1)).mass, 2.6, 1e-15);
}

TEST(UrdfFloating, WorldRootFixedToTheRobotIsDroppedWhenFloating) {
  const urdf::Robot fixed = LoadUrdfString(Robot("fixed"), "");
  EXPECT_FALSE(fixed.model.floating);
  EXPECT_EQ(fixed.model.base_name, "world");
  EXPECT_TRUE(urdf::FloatingVariantDropsWorldLink(fixed));
  // the trunk is fixed to the world: its inertia is the root's, at its origin (1, 2, 3)
  EXPECT_NEAR(fixed.model.base_inertia.mass, 2, 1e-15);
  EXPECT_NEAR(fixed.model.base_inertia.com.z(), 3.03, 1e-15);
  LoadOptions opt;
  opt.base = BaseMode::kFloating;
  const urdf::Robot floating = LoadUrdfString(Robot("fixed"), "", opt);
  EXPECT_TRUE(floating.model.floating);
  EXPECT_EQ(floating.model.base_name, "trunk");
  EXPECT_EQ(floating.dropped_world_link, "world");
  EXPECT_NEAR(floating.model.base_inertia.com.z(), 0.03, 1e-15);
  // any other root forced floating: no link dropped, the root link floats
  const urdf::Robot plain = LoadUrdfString(Robot("", false), "", opt);
  EXPECT_TRUE(plain.model.floating);
  EXPECT_EQ(plain.model.base_name, "trunk");
  EXPECT_FALSE(urdf::FloatingVariantDropsWorldLink(plain));
  EXPECT_TRUE(plain.dropped_world_link.empty());
}

// A drone body: no moving joint. Floating, it falls freely: Vdot_b = (0, R_sb^T g).
TEST(UrdfFloating, NoMovingJoints) {
  const urdf::Robot drone = LoadUrdfString(Robot("floating", true, false), "");
  const Model& m = drone.model;
  ASSERT_TRUE(m.floating);
  ASSERT_EQ(m.dof(), 0);
  EXPECT_NEAR(m.base_inertia.mass, 2.1, 1e-15);
  Data d(m);
  VectorXd q = NeutralConfiguration(m);
  q.segment<4>(3) = Eigen::Vector4d(0.9, 0.1, -0.3, 0.2).normalized();
  const VectorXd qdd = ForwardDynamics(m, d, q, VectorXd::Zero(6), VectorXd::Zero(6));
  EXPECT_LT(qdd.head<3>().norm(), 1e-14);
  EXPECT_LT((qdd.tail<3>() - BasePose(q).R.transpose() * m.gravity).norm(), 1e-14);
  // fixed with dof 0: refused unless asked for (the routes that need joints must guard it)
  const std::string body = Robot("", false, false);
  EXPECT_THROW(LoadUrdfString(body, ""), urdf::UrdfError);
  LoadOptions opt;
  opt.allow_no_moving_joints = true;
  const urdf::Robot fixed = LoadUrdfString(body, "", opt);
  EXPECT_EQ(fixed.model.dof(), 0);
  Data df(fixed.model);
  const CentroidalState& c = Centroidal(fixed.model, df, VectorXd::Zero(0), VectorXd::Zero(0));
  EXPECT_NEAR(c.mass, 2.1, 1e-15);
  // CoM: trunk's (0.01, 0.02, 0.03) and the foot's at (0.01, 0.02, -0.17)
  EXPECT_LT((c.com - Vector3d(0.01, 0.02, (2 * 0.03 + 0.1 * -0.17) / 2.1)).norm(), 1e-15);
}

TEST(UrdfFloating, FixedRobotsKeepTheirRootLinksInertia) {
  // ur5's root link has an <inertial>: it now counts for the mass and the CoM (not the dynamics)
  const urdf::Robot r = LoadBundled("ur5");
  EXPECT_GT(r.model.base_inertia.mass, 0);
  EXPECT_FALSE(r.model.floating);
  Data d(r.model);
  EXPECT_NEAR(Centroidal(r.model, d, VectorXd::Zero(6), VectorXd::Zero(6)).mass, r.model.RobotMass(), 1e-12);
}

// solo12 (robots/solo12): floating by default, its SRDF standing pose puts the feet on the ground.
TEST(UrdfFloating, BundledSolo12) {
  const urdf::Robot r = LoadBundled("solo12");
  const Model& m = r.model;
  ASSERT_TRUE(m.floating);
  EXPECT_EQ(m.name, "solo12");
  EXPECT_EQ(m.base_name, "base_link");
  ASSERT_EQ(m.dof(), 12);
  EXPECT_EQ(m.nq(), 19);
  EXPECT_EQ(m.nv(), 18);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
  EXPECT_FALSE(r.mass_matrix_singular);
  EXPECT_EQ(m.frames[m.tip_frame].name, "FL_FOOT");  // robots/README.md
  EXPECT_NEAR(m.RobotMass(), 2.50, 0.005);
  EXPECT_NEAR(m.base_inertia.mass, 1.16115091, 1e-12);
  const std::vector<std::string> joints = {"FL_HAA", "FL_HFE", "FL_KFE", "FR_HAA", "FR_HFE", "FR_KFE",
                                           "HL_HAA", "HL_HFE", "HL_KFE", "HR_HAA", "HR_HFE", "HR_KFE"};
  for (int i = 0; i < 12; ++i) EXPECT_EQ(m.joints[i].name, joints[i]);
  for (const auto& v : r.visuals)
    if (v.type == urdf::GeometryType::kMesh) {
      EXPECT_TRUE(std::filesystem::is_regular_file(v.mesh_path)) << v.mesh_uri;
    }
  // the standing pose (robots/solo12/README.md)
  VectorXd q(19);
  q << 0, 0, 0.235, 1, 0, 0, 0, 0.1, 0.8, -1.6, -0.1, 0.8, -1.6, 0.1, -0.8, 1.6, -0.1, -0.8, 1.6;
  Data d(m);
  FramesForwardKinematics(m, d, q);
  for (const char* foot : {"FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"}) {
    const int f = m.FindFrame(foot);
    ASSERT_GE(f, 0) << foot;
    EXPECT_NEAR(d.oMf[f].p.z(), 0.0, 0.02) << foot;  // on the ground (the foot's centre, within its radius)
  }
  // M = the nv inverse-dynamics calls, symmetric positive definite
  const MatrixXd M = MassMatrix(m, d, q);
  EXPECT_LT((M - MassMatrixNaive(m, d, q)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatrixXd>(M).eigenvalues().minCoeff(), 0);
  EXPECT_NEAR(M(3, 3), m.RobotMass(), 1e-12);
}

}  // namespace
}  // namespace chaindyn::test
