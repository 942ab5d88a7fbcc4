// Robots as their vendors publish them (tests/data/realworld, tests/data/robots): the Kinova
// Gen3 URDF as is, the Robotiq 2F-85 expanded from its xacro (five <mimic> joints), the two
// together, and a UR5 on the vendor's COLLADA/STL meshes. They load with the expected
// warnings and no refusal; DOF, masses and limits are the files'; the mimic fingers move
// together; M is SPD; gravity torques match a hand computation. Then the small regression
// packages of tests/data/regressions/urdf, each a published-robot case that was refused: rounding
// dust on a massless ankle, a milligram antenna welded to the base, a <mimic> naming a joint that
// does not exist, an absolute file:// mesh of the vendor's machine.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "core/coupled_dynamics.hpp"
#include "core/forward_kinematics.hpp"
#include "tests/urdf/urdf_test_util.hpp"

namespace chaindyn::test {
namespace {

namespace fs = std::filesystem;

fs::path DataDir() { return fs::path(CHAINDYN_ROBOTS_DIR) / ".." / "tests" / "data"; }

urdf::Robot LoadVendor(const fs::path& file) {
  urdf::LoadOptions opt;
  opt.package_paths = {DataDir() / "realworld"};
  opt.require_meshes = true;  // every mesh a vendor URDF names is in the package
  return urdf::LoadUrdfFile(file, opt);
}

const fs::path kGen3 = fs::path("realworld") / "kortex_description" / "arms" / "gen3" / "7dof" / "urdf" /
                       "GEN3-7DOF-NOVISION_FOR_URDF_ARM_V12.urdf";

void ExpectSpd(const urdf::Robot& r, unsigned seed) {
  CoupledData cd(r.model, r.coupling);
  std::mt19937 rng(seed);
  for (int trial = 0; trial < 3; ++trial) {
    VectorXd q(r.coupling.dof());
    for (int a = 0; a < q.size(); ++a) {
      const auto& L = r.model.joints[r.coupling.independent_joints()[a]].limits;
      q[a] = std::uniform_real_distribution<double>(std::isfinite(L.lower) ? L.lower : -2.0,
                                                    std::isfinite(L.upper) ? L.upper : 2.0)(rng);
    }
    const MatrixXd M = CoupledMassMatrix(r.model, r.coupling, cd, q);
    EXPECT_LT((M - M.transpose()).norm(), 1e-12 * M.norm());
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatrixXd>(M).eigenvalues().minCoeff(), 0);
  }
}

TEST(RealWorld, KinovaGen3AsPublished) {
  const urdf::Robot r = LoadVendor(DataDir() / kGen3);
  EXPECT_EQ(r.model.dof(), 7);
  EXPECT_TRUE(r.coupling.identity());
  EXPECT_EQ(r.joints, (std::vector<std::string>{"joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6", "joint_7"}));
  // the file's masses: base (fixed, not moving) excluded from the bodies
  EXPECT_NEAR(r.model.TotalMass(), 1.377 + 1.163 + 1.163 + 0.93 + 0.678 + 0.678 + 0.364, 1e-12);
  const auto& j2 = r.model.joints[1].limits;
  EXPECT_EQ(j2.lower, -2.24);
  EXPECT_EQ(j2.upper, 2.24);
  EXPECT_EQ(j2.effort, 39);
  EXPECT_EQ(r.model.joints[0].type, JointType::kContinuous);
  EXPECT_EQ(r.model.joints[6].limits.effort, 9);
  EXPECT_EQ(r.meshes.size(), 8u);  // upper-case .STL, package://kortex_description/... by package.xml
  EXPECT_TRUE(r.load_warnings.empty()) << r.warnings.front();
  ExpectSpd(r, 1);
}

TEST(RealWorld, Robotiq2F85MimicFingersMoveTogether) {
  const urdf::Robot r = LoadVendor(DataDir() / "robots" / "robotiq_2f_85.urdf");
  EXPECT_EQ(r.model.dof(), 6);
  EXPECT_EQ(r.coupling.dof(), 1);
  EXPECT_EQ(r.joints, std::vector<std::string>{"finger_joint"});
  ASSERT_EQ(r.mimic.size(), 5u);
  for (const auto& m : r.mimic) EXPECT_EQ(m.joint, "finger_joint");
  EXPECT_EQ(r.model.joints[0].limits.upper, 0.8);
  CoupledData cd(r.model, r.coupling);
  VectorXd q(1);
  q << 0.5;
  CoupledFramesForwardKinematics(r.model, r.coupling, cd, q);
  for (int k = 0; k < r.model.dof(); ++k)
    EXPECT_DOUBLE_EQ(std::abs(cd.q_full[k]), 0.5) << r.model.joints[k].name;
  // The two fingers are images of each other under the half turn about the gripper's z axis.
  const SE3 base = cd.full.oMf[r.model.FindFrame("robotiq_arg2f_base_link")];
  const auto in_base = [&](const char* frame) {
    return Vector3d(base.R.transpose() * (cd.full.oMf[r.model.FindFrame(frame)].p - base.p));
  };
  const Vector3d left = in_base("left_inner_finger_pad"), right = in_base("right_inner_finger_pad");
  EXPECT_LT((left - Vector3d(-right.x(), -right.y(), right.z())).norm(), 1e-12) << left.transpose() << " / " << right.transpose();
  // closing moves the pads towards each other
  q << 0.0;
  CoupledFramesForwardKinematics(r.model, r.coupling, cd, q);
  const double open_gap = std::abs(in_base("left_inner_finger_pad").y() - in_base("right_inner_finger_pad").y());
  EXPECT_GT(open_gap, std::abs(left.y() - right.y()) + 0.01);
  ExpectSpd(r, 2);
}

TEST(RealWorld, Gen3WithRobotiq2F85) {
  const urdf::Robot r = LoadVendor(DataDir() / "robots" / "gen3_robotiq_2f_85.urdf");
  EXPECT_EQ(r.model.dof(), 13);
  EXPECT_EQ(r.coupling.dof(), 8);
  EXPECT_EQ(r.joints.back(), "finger_joint");
  EXPECT_TRUE(r.load_warnings.empty()) << r.warnings.front();
  ExpectSpd(r, 3);
  // the COLLADA finger meshes and the STL arm meshes all resolve
  EXPECT_EQ(r.meshes.size(), 8u + 5u);
}

// UR5 at q = 0: the arm lies along +x from the shoulder; gravity (0, 0, -g) on a mass m at
// horizontal distance x from a joint with axis +y needs tau = -m g x to hold it.
TEST(RealWorld, Ur5OnVendorMeshesGravityByHand) {
  const urdf::Robot r = LoadVendor(DataDir() / "robots" / "ur5_vendor.urdf");
  EXPECT_EQ(r.model.dof(), 6);
  EXPECT_TRUE(r.load_warnings.empty()) << r.warnings.front();
  EXPECT_EQ(r.meshes.size(), 7u);  // the COLLADA visuals
  EXPECT_NEAR(r.model.TotalMass(), 3.7 + 8.393 + 2.275 + 1.219 + 1.219 + 0.1879, 1e-12);
  EXPECT_EQ(r.model.joints[2].limits.upper, 3.141592653589793);
  const double g = 9.81, wrist = 1.219 + 1.219 + 0.1879, x_wrist = 0.425 + 0.39225;
  const VectorXd tau = Tau(r.model, VectorXd::Zero(6), VectorXd::Zero(6), VectorXd::Zero(6), Loads::Of(r.model));
  EXPECT_NEAR(tau[0], 0, 1e-12);
  EXPECT_NEAR(tau[1], -g * (8.393 * 0.28 + 2.275 * (0.425 + 0.25) + wrist * x_wrist), 1e-9);
  EXPECT_NEAR(tau[2], -g * (2.275 * 0.25 + wrist * 0.39225), 1e-9);
  EXPECT_NEAR(tau[3], 0, 1e-9);  // the wrist's masses sit on the wrist_1 axis
  ExpectSpd(r, 4);
}

std::vector<std::string> Kinds(const urdf::Robot& r) {
  std::vector<std::string> k;
  for (const auto& w : r.load_warnings) k.push_back(w.kind);
  return k;
}

urdf::Robot LoadRegression(const std::string& file, bool strict = false) {
  urdf::LoadOptions opt;
  opt.strict = strict;
  return urdf::LoadUrdfFile(DataDir() / "regressions" / "urdf" / file, opt);
}

TEST(RealWorld, RegressionRoundingDustOnAMasslessAnkle) {
  const urdf::Robot r = LoadRegression("dust_inertia.urdf");
  EXPECT_EQ(Kinds(r), std::vector<std::string>{"inertia_clamped"});
  EXPECT_EQ(r.load_warnings[0].link, "ankle");
  EXPECT_EQ(r.model.dof(), 4);
  EXPECT_FALSE(r.mass_matrix_singular);
  ExpectSpd(r, 5);
  EXPECT_THROW(LoadRegression("dust_inertia.urdf", true), urdf::UrdfError);
}

TEST(RealWorld, RegressionMilligramAntennaWeldedToTheBase) {
  const urdf::Robot r = LoadRegression("welded_milligram.urdf");
  EXPECT_EQ(Kinds(r), std::vector<std::string>{"inertia_ignored"});
  EXPECT_EQ(r.load_warnings[0].link, "antenna");
  EXPECT_NEAR(r.model.TotalMass(), 2 + 1.5, 1e-12);  // the base and what is welded to it do not move
  ExpectSpd(r, 6);
  try {
    LoadRegression("welded_milligram.urdf", true);
    ADD_FAILURE() << "strict accepted it";
  } catch (const urdf::UrdfError& e) { EXPECT_EQ(e.element(), "link 'antenna'"); }
}

TEST(RealWorld, RegressionMimicNamingNoJoint) {
  const urdf::Robot r = LoadRegression("mimic_missing_leader.urdf");
  EXPECT_EQ(Kinds(r), std::vector<std::string>{"mimic_joint_missing"});
  EXPECT_EQ(r.joints, (std::vector<std::string>{"finger_joint", "right_finger_joint"}));
  EXPECT_TRUE(r.coupling.identity());
  ExpectSpd(r, 7);
  EXPECT_THROW(LoadRegression("mimic_missing_leader.urdf", true), urdf::UrdfError);
}

TEST(RealWorld, RegressionAbsoluteFileMeshOfTheVendorsMachine) {
  const urdf::Robot r = LoadRegression("file_absolute_missing.urdf");
  EXPECT_EQ(Kinds(r), std::vector<std::string>{"mesh_missing"});
  EXPECT_EQ(r.load_warnings[0].link, "arm");
  EXPECT_TRUE(r.meshes.empty());
  urdf::LoadOptions require;
  require.require_meshes = true;
  EXPECT_THROW(urdf::LoadUrdfFile(DataDir() / "regressions" / "urdf" / "file_absolute_missing.urdf", require),
               urdf::UrdfError);
}

}  // namespace
}  // namespace chaindyn::test
