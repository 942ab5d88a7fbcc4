// <mimic> in URDF: the coupling (chains resolved), Robot::joints and Robot::mimic, the
// warnings and refusals, and the coupled dynamics of a loaded robot against finite differences.
#include <gtest/gtest.h>

#include "core/coupled_dynamics.hpp"
#include "core/energy.hpp"
#include "tests/urdf/urdf_test_util.hpp"

namespace chaindyn::test {
namespace {

using urdf::LoadUrdfString;
using urdf::UrdfError;

const std::string kInertial =
    "<inertial><origin xyz=\"0.1 0.02 0\"/><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.02\" "
    "iyz=\"0\" izz=\"0.02\"/></inertial>";

std::string Link(const std::string& name) { return "<link name=\"" + name + "\">" + kInertial + "</link>"; }

std::string Joint(const std::string& name, const std::string& parent, const std::string& child,
                  const std::string& mimic = "", const std::string& type = "revolute", const std::string& axis = "0 0 1") {
  return "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent + "\"/><child link=\"" + child +
         "\"/><origin xyz=\"0.2 0 0.1\" rpy=\"0.3 0 0\"/><axis xyz=\"" + axis + "\"/>" +
         (type == "fixed" ? "" : "<limit lower=\"-2\" upper=\"2\" effort=\"5\" velocity=\"1\"/>") + mimic + "</joint>";
}

// base - a (j1) - b (j2 = 2 j1 + 0.1) - c (j3 = -0.5 j2) ; base - d (j4) - e (fixed, <mimic> ignored)
std::string Gripper(const std::string& j3_mimic = "<mimic joint=\"j2\" multiplier=\"-0.5\"/>") {
  return "<robot name=\"g\"><link name=\"base\"/>" + Link("a") + Link("b") + Link("c") + Link("d") + Link("e") +
         Joint("j1", "base", "a") + Joint("j2", "a", "b", "<mimic joint=\"j1\" multiplier=\"2\" offset=\"0.1\"/>") +
         Joint("j3", "b", "c", j3_mimic, "revolute", "1 0 0") + Joint("j4", "base", "d", "", "prismatic", "0 1 0") +
         Joint("jf", "d", "e", "<mimic joint=\"j1\"/>", "fixed") + "</robot>";
}

TEST(UrdfMimic, CouplingResolvesChains) {
  const urdf::Robot r = LoadUrdfString(Gripper(), "");
  EXPECT_EQ(r.model.dof(), 4);
  EXPECT_EQ(r.coupling.dof(), 2);
  EXPECT_EQ(r.joints, (std::vector<std::string>{"j1", "j4"}));
  ASSERT_EQ(r.mimic.size(), 2u);
  EXPECT_EQ(r.mimic[0].name, "j2");
  EXPECT_EQ(r.mimic[0].joint, "j1");
  EXPECT_EQ(r.mimic[0].multiplier, 2);
  EXPECT_EQ(r.mimic[0].offset, 0.1);
  EXPECT_EQ(r.mimic[1].name, "j3");
  EXPECT_EQ(r.mimic[1].offset, 0);  // URDF default
  // j3 = -0.5 (2 j1 + 0.1) = -j1 - 0.05
  MatrixXd G(4, 2);
  G << 1, 0, 2, 0, -1, 0, 0, 1;
  VectorXd o(4);
  o << 0, 0.1, -0.05, 0;
  EXPECT_TRUE(r.coupling.Matrix().isApprox(G, 1e-15));
  EXPECT_TRUE(r.coupling.Offset().isApprox(o, 1e-15));
  ASSERT_EQ(r.load_warnings.size(), 1u);
  EXPECT_EQ(r.load_warnings[0].kind, "mimic_on_fixed_joint");
  EXPECT_EQ(r.load_warnings[0].link, "e");
  EXPECT_EQ(r.warnings[0], r.load_warnings[0].detail);
  EXPECT_NE(r.warnings[0].find("joint 'jf' is fixed"), std::string::npos) << r.warnings[0];
  EXPECT_FALSE(r.mass_matrix_singular);
}

TEST(UrdfMimic, WithoutMimicsTheJointsAreTheModelsJoints) {
  const urdf::Robot r = LoadUrdfString(Gripper(""), "");
  EXPECT_TRUE(r.coupling.dof() == 3 && r.model.dof() == 4);  // j2 still mimics j1
  const urdf::Robot plain = LoadBundled("panda");
  EXPECT_TRUE(plain.coupling.identity());
  ASSERT_EQ(static_cast<int>(plain.joints.size()), plain.model.dof());
  for (int k = 0; k < plain.model.dof(); ++k) EXPECT_EQ(plain.joints[k], plain.model.joints[k].name);
  EXPECT_TRUE(plain.mimic.empty());
}

void ExpectError(const std::string& xml, const std::string& element, const std::string& text,
                 const urdf::LoadOptions& options = {}) {
  try {
    LoadUrdfString(xml, "", options);
    ADD_FAILURE() << "no error; expected: " << text;
  } catch (const UrdfError& e) {
    EXPECT_EQ(e.element(), element) << e.what();
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

TEST(UrdfMimic, CyclesFixedLeadersAndStrictlyMissingLeadersAreErrors) {
  const std::string cyc = "<robot name=\"g\"><link name=\"base\"/>" + Link("a") + Link("b") +
                          Joint("j1", "base", "a", "<mimic joint=\"j2\"/>") + Joint("j2", "a", "b", "<mimic joint=\"j1\"/>") +
                          "</robot>";
  try {
    LoadUrdfString(cyc, "");
    ADD_FAILURE() << "cycle accepted";
  } catch (const UrdfError& e) {  // a joint of the cycle is named
    EXPECT_TRUE(e.element() == "joint 'j1'" || e.element() == "joint 'j2'") << e.what();
    EXPECT_NE(std::string(e.what()).find("cycle"), std::string::npos) << e.what();
  }
  urdf::LoadOptions strict;
  strict.strict = true;
  ExpectError(Gripper("<mimic joint=\"nope\"/>"), "joint 'j3'",
              "<mimic joint=\"nope\"> names a joint that does not exist", strict);
  ExpectError(Gripper("<mimic joint=\"jf\"/>"), "joint 'j3'", "names a fixed joint");
  ExpectError(Gripper("<mimic joint=\"j3\"/>"), "joint 'j3'", "mimics itself");
  ExpectError(Gripper("<mimic joint=\"j1\" multiplier=\"nan\"/>"), "joint 'j3'", "not a finite number");
}

// A <mimic> naming a joint that does not exist (a published URDF bug) is ignored with a
// warning, as Pinocchio ignores mimic tags: the joint moves on its own; the rest of the coupling
// stays (j2 still follows j1).
TEST(UrdfMimic, AMissingLeaderIsIgnoredWithAWarning) {
  const urdf::Robot r = LoadUrdfString(Gripper("<mimic joint=\"nope\" multiplier=\"3\"/>"), "");
  EXPECT_EQ(r.model.dof(), 4);
  EXPECT_EQ(r.joints, (std::vector<std::string>{"j1", "j3", "j4"}));
  ASSERT_EQ(r.mimic.size(), 1u);
  EXPECT_EQ(r.mimic[0].name, "j2");
  MatrixXd G(4, 3);
  G << 1, 0, 0, 2, 0, 0, 0, 1, 0, 0, 0, 1;
  EXPECT_TRUE(r.coupling.Matrix().isApprox(G, 1e-15)) << r.coupling.Matrix();
  ASSERT_EQ(r.load_warnings.size(), 2u);
  EXPECT_EQ(r.load_warnings[0].kind, "mimic_joint_missing");
  EXPECT_EQ(r.load_warnings[0].link, "c");
  EXPECT_EQ(r.warnings[0],
            "joint 'j3': <mimic joint=\"nope\"> names a joint that does not exist: the tag is ignored, "
            "the joint moves on its own");
  EXPECT_EQ(r.load_warnings[1].kind, "mimic_on_fixed_joint");
  // j3 independent: its mass matrix entry is the one of the robot written without the tag
  const urdf::Robot plain = LoadUrdfString(Gripper(""), "");
  CoupledData a(r.model, r.coupling), b(plain.model, plain.coupling);
  const VectorXd q = (VectorXd(3) << 0.3, -0.7, 0.1).finished();
  EXPECT_LT(
      (CoupledMassMatrix(r.model, r.coupling, a, q) - CoupledMassMatrix(plain.model, plain.coupling, b, q)).norm(),
      1e-14);
}

// The coupled dynamics of the loaded robot: M from the kinetic energy's Hessian, tau from
// Euler-Lagrange by differences (as in tests/core/coupled_dynamics_test.cpp, on a URDF robot).
TEST(UrdfMimic, CoupledDynamicsOfTheLoadedRobot) {
  const urdf::Robot r = LoadUrdfString(Gripper(), "");
  CoupledData cd(r.model, r.coupling);
  Data full(r.model);
  VectorXd q(2), qd(2), qdd(2);
  q << 0.4, 0.05;
  qd << -0.7, 0.3;
  qdd << 1.1, -0.4;
  const Loads loads = Loads::Of(r.model);
  const MatrixXd M = CoupledMassMatrix(r.model, r.coupling, cd, q);
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      const VectorXd ea = VectorXd::Unit(2, a), eb = VectorXd::Unit(2, b);
      const auto K = [&](const VectorXd& v) { return CoupledKineticEnergy(r.model, r.coupling, cd, q, v); };
      const double H = a == b ? 2 * K(ea) : K(ea + eb) - K(ea) - K(eb);
      EXPECT_NEAR(H, M(a, b), 1e-12 * M.norm());
    }
  const MatrixXd G = r.coupling.Matrix();
  const VectorXd o = r.coupling.Offset();
  const auto L = [&](const VectorXd& qq, const VectorXd& vv) {
    return CoupledKineticEnergy(r.model, r.coupling, cd, qq, vv) - PotentialEnergy(r.model, full, G * qq + o, loads.gravity);
  };
  const double h = 1e-5;
  const auto p = [&](double t) {
    return VectorXd(CoupledMassMatrix(r.model, r.coupling, cd, q + qd * t + 0.5 * qdd * t * t) * (qd + qdd * t));
  };
  VectorXd el = (p(h) - p(-h)) / (2 * h);
  for (int a = 0; a < 2; ++a) {
    const VectorXd e = VectorXd::Unit(2, a) * h;
    el[a] -= (L(q + e, qd) - L(q - e, qd)) / (2 * h);
  }
  const VectorXd tau = CoupledInverseDynamics(r.model, r.coupling, cd, q, qd, qdd, loads);
  EXPECT_LT((el - tau).norm(), 1e-6 * std::max(1.0, tau.norm())) << el.transpose() << " vs " << tau.transpose();
  const VectorXd acc = CoupledForwardDynamics(r.model, r.coupling, cd, q, qd, tau, loads);
  EXPECT_LT((acc - qdd).norm(), 1e-9 * qdd.norm());
}

}  // namespace
}  // namespace chaindyn::test
