// Inertias as CAD exports them: accepted with a structured warning unless the dynamics of the
// moving part are undefined, judged against the link's mass times the robot's length scale
// squared (core/urdf/inertia.hpp); links welded to the fixed base are not judged; strict = true
// refuses as before (tests/urdf/bad_urdf_test.cpp has the refusals).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "core/mass_matrix.hpp"
#include "tests/urdf/urdf_test_util.hpp"

namespace chaindyn::test {
namespace {

using urdf::LoadUrdfString;

std::string Arm(const std::string& inertial) {
  return "<robot name=\"cad\"><link name=\"base\"/><link name=\"a\">" + inertial +
         "</link><joint name=\"j\" type=\"revolute\"><parent link=\"base\"/><child link=\"a\"/><axis xyz=\"0 0 1\"/>"
         "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint></robot>";
}

std::string Inertial(const std::string& mass, const std::string& ixx, const std::string& ixy, const std::string& iyy,
                     const std::string& izz) {
  return "<inertial><origin xyz=\"0.1 0 0\"/><mass value=\"" + mass + "\"/><inertia ixx=\"" + ixx + "\" ixy=\"" + ixy +
         "\" ixz=\"0\" iyy=\"" + iyy + "\" iyz=\"0\" izz=\"" + izz + "\"/></inertial>";
}

std::vector<std::string> Kinds(const urdf::Robot& r) {
  std::vector<std::string> k;
  for (const auto& w : r.load_warnings) k.push_back(w.kind);
  return k;
}

TEST(CadInertia, TriangleInequalityBrokenIsAWarning) {
  const urdf::Robot r = LoadUrdfString(Arm(Inertial("1", "1", "0", "1", "3")), "");
  EXPECT_EQ(Kinds(r), (std::vector<std::string>{"inertia_triangle_inequality"}));
  EXPECT_EQ(r.load_warnings[0].link, "a");
  EXPECT_NE(r.warnings[0].find("link 'a': inertia breaks the triangle inequality"), std::string::npos) << r.warnings[0];
  EXPECT_DOUBLE_EQ(r.model.inertia[0].inertia_com(2, 2), 3);  // kept as written
}

// A moment of -1e-12 against a largest of 1 is rounding: clamped to 0, the rest kept.
TEST(CadInertia, NoiseLevelNegativeMomentIsClamped) {
  const urdf::Robot r = LoadUrdfString(Arm(Inertial("1", "0.5", "0.5", "0.5", "1")), "");  // moments 0, 1, 1
  EXPECT_EQ(Kinds(r), (std::vector<std::string>{"inertia_zero_moment"}));
  const urdf::Robot c = LoadUrdfString(Arm(Inertial("1", "0.5", "0.500000000001", "0.5", "1")), "");  // -1e-12, 1, 1
  EXPECT_EQ(Kinds(c), (std::vector<std::string>{"inertia_clamped"}));
  const Eigen::SelfAdjointEigenSolver<Matrix3d> es(c.model.inertia[0].inertia_com);
  EXPECT_GE(es.eigenvalues().minCoeff(), -1e-15);
  EXPECT_NEAR(es.eigenvalues().maxCoeff(), 1.000000000001, 1e-12);
  // -2e-9 of the largest is not rounding: refused, naming the link.
  EXPECT_THROW(LoadUrdfString(Arm(Inertial("1", "0.5", "0.500000002", "0.5", "1")), ""), urdf::UrdfError);
}

// A slender rod (one zero moment) is a warning; a point mass (I = 0) is the book's 2R arm: silent.
TEST(CadInertia, RodsWarnPointMassesDoNot) {
  const urdf::Robot rod = LoadUrdfString(Arm(Inertial("1", "0", "0", "0.1", "0.1")), "");
  EXPECT_EQ(Kinds(rod), (std::vector<std::string>{"inertia_zero_moment"}));
  const urdf::Robot point = LoadUrdfString(Arm(Inertial("1", "0", "0", "0", "0")), "");
  EXPECT_TRUE(point.load_warnings.empty()) << point.warnings.front();
  EXPECT_FALSE(point.mass_matrix_singular);  // the mass sits 0.1 m off the axis
}

TEST(CadInertia, MasslessBodiesWarnAndMarkTheMassMatrixSingular) {
  const urdf::Robot none = LoadUrdfString(Arm(""), "");
  EXPECT_EQ(Kinds(none), (std::vector<std::string>{"missing_inertial", "massless_body"}));
  EXPECT_TRUE(none.mass_matrix_singular);
  const urdf::Robot zero = LoadUrdfString(Arm(Inertial("0", "0", "0", "0", "0")), "");
  EXPECT_EQ(Kinds(zero), (std::vector<std::string>{"massless_body"}));
  EXPECT_EQ(zero.load_warnings[0].link, "a");
  EXPECT_TRUE(zero.mass_matrix_singular);
}

urdf::LoadOptions Strict() {
  urdf::LoadOptions o;
  o.strict = true;
  return o;
}

// A 1 m arm: base -j1-> a (1 m out) -j2-> b; `a_inertial` on a, a plain 1 kg link b, and
// `extra` links/joints appended (e.g. a link welded to the base).
std::string TwoLink(const std::string& a_inertial, const std::string& extra = "") {
  const std::string limit = "<axis xyz=\"0 0 1\"/><limit lower=\"-2\" upper=\"2\" effort=\"1\" velocity=\"1\"/>";
  return "<robot name=\"two\"><link name=\"base\"/><link name=\"a\">" + a_inertial + "</link><link name=\"b\">" +
         Inertial("1", "0.01", "0", "0.01", "0.01") + "</link>" + extra +
         "<joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"a\"/><origin xyz=\"1 0 0\"/>" +
         limit +
         "</joint><joint name=\"j2\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><origin xyz=\"0.5 0 "
         "0\"/>" +
         limit + "</joint></robot>";
}

// Rounding dust on a massless ankle link, principal moments (-1.4e-20, 0, 1.4e-20): far below
// the absolute floor of 1e-12 kg m^2, so the whole tensor is taken as 0 with a warning; the
// old rule (relative to the largest moment only) refused it, as strict still does.
TEST(CadInertia, RoundingDustOnAMasslessLinkIsTakenAsZero) {
  const std::string dust =
      "<inertial><mass value=\"0\"/><inertia ixx=\"0\" ixy=\"1.4e-20\" ixz=\"0\" iyy=\"0\" "
      "iyz=\"0\" izz=\"0\"/></inertial>";
  const urdf::Robot r = LoadUrdfString(TwoLink(dust), "");
  EXPECT_EQ(Kinds(r), (std::vector<std::string>{"inertia_clamped"}));
  EXPECT_EQ(r.load_warnings[0].link, "a");
  EXPECT_NE(r.warnings[0].find("is rounding noise"), std::string::npos) << r.warnings[0];
  EXPECT_EQ(r.model.inertia[0].inertia_com, Matrix3d::Zero());
  EXPECT_EQ(r.model.inertia[0].mass, 0);
  EXPECT_FALSE(r.mass_matrix_singular);  // b carries both joints
  // the same robot with a written as a massless point: identical dynamics
  const urdf::Robot point = LoadUrdfString(TwoLink(Inertial("0", "0", "0", "0", "0")), "");
  const VectorXd q = (VectorXd(2) << 0.4, -1.1).finished(), qd = (VectorXd(2) << 0.3, 0.2).finished();
  const VectorXd qdd = (VectorXd(2) << -0.5, 0.9).finished();
  EXPECT_EQ(Tau(r.model, q, qd, qdd, Loads::Of(r.model)), Tau(point.model, q, qd, qdd, Loads::Of(point.model)));
  EXPECT_THROW(LoadUrdfString(TwoLink(dust), "", Strict()), urdf::UrdfError);
}

// A 1 kg link of a 1.6 m robot: noise level eps = 1e-9 m L^2 + 1e-12 = 2.56e-9 kg m^2 (L = 1.6 m,
// b's joint 1.5 m and its COM 1.6 m from the base), though its own largest moment is only
// 1e-6. A moment of -1e-10 is clamped (the old rule, -1e-9 of 1e-6, refused it); -5e-9 is not
// rounding: refused, naming the link and the noise level.
TEST(CadInertia, NoiseIsJudgedAgainstMassTimesTheRobotsLengthSquared) {
  // moments (-d, 1e-6, 1e-6 + d) with the negative one in the xy plane: ixx = iyy = 5e-7, ixy = 5e-7 + d
  const auto tensor = [](const char* ixy) { return Inertial("1", "5e-7", ixy, "5e-7", "1e-6"); };
  const urdf::Robot r = LoadUrdfString(TwoLink(tensor("5.001e-7")), "");
  EXPECT_EQ(Kinds(r), (std::vector<std::string>{"inertia_clamped"}));
  const Eigen::SelfAdjointEigenSolver<Matrix3d> es(r.model.inertia[0].inertia_com);
  EXPECT_NEAR(es.eigenvalues()[0], 0, 1e-22);
  EXPECT_NEAR(es.eigenvalues()[1], 1e-6, 1e-18);
  EXPECT_NEAR(es.eigenvalues()[2], 1.0001e-6, 1e-18);
  // The clamp changed only the xy block: about the z axes M is unchanged; at q = 0 with
  // q2 = 0, M_22 = izz_b + m_b (0.1)^2 and M_11 = izz_a + m_a 0.1^2 + izz_b + m_b 0.6^2.
  Data data(r.model);
  const MatrixXd& M = MassMatrix(r.model, data, VectorXd::Zero(2));
  EXPECT_NEAR(M(1, 1), 0.01 + 0.01, 1e-15);
  EXPECT_NEAR(M(0, 0), 1e-6 + 0.01 + 0.01 + 0.36, 1e-14);
  try {
    LoadUrdfString(TwoLink(tensor("5.05e-7")), "");
    ADD_FAILURE() << "-5e-9 accepted";
  } catch (const urdf::UrdfError& e) {
    EXPECT_EQ(e.element(), "link 'a'");
    EXPECT_NE(std::string(e.what()).find("below -2.56e-09 kg m^2, the noise level of this link"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(LoadUrdfString(TwoLink(tensor("5.001e-7")), "", Strict()), urdf::UrdfError);
}

// A 1 mg antenna welded to the fixed base with an eigenvalue of -3.5e-8 (far beyond its noise
// level): it never enters the dynamics, so it loads with inertia_ignored and the dynamics are
// those of the robot without it; on a moving joint the same link is refused; strict refuses it
// welded too. A welded link with a negative mass is ignored the same way.
TEST(CadInertia, LinksWeldedToTheFixedBaseAreNotJudged) {
  const std::string bad = Inertial("1e-6", "1e-9", "3.6e-8", "1e-9", "1e-9");  // moments (-3.5e-8, 1e-9, 3.7e-8)
  const auto welded = [](const std::string& inertial) {
    return "<link name=\"mount\"/><link name=\"antenna\">" + inertial +
           "</link><joint name=\"wm\" type=\"fixed\"><parent link=\"base\"/><child link=\"mount\"/>"
           "<origin xyz=\"0 0.3 0\"/></joint><joint name=\"wa\" type=\"fixed\"><parent link=\"mount\"/>"
           "<child link=\"antenna\"/></joint>";
  };
  const urdf::Robot r = LoadUrdfString(TwoLink(Inertial("1", "0.01", "0", "0.01", "0.01"), welded(bad)), "");
  EXPECT_EQ(Kinds(r), (std::vector<std::string>{"inertia_ignored"}));
  EXPECT_EQ(r.load_warnings[0].link, "antenna");
  EXPECT_NE(r.warnings[0].find("link 'antenna' is welded to the fixed base"), std::string::npos) << r.warnings[0];
  const urdf::Robot plain = LoadUrdfString(TwoLink(Inertial("1", "0.01", "0", "0.01", "0.01")), "");
  const VectorXd q = (VectorXd(2) << -0.2, 0.7).finished(), qd = (VectorXd(2) << 1.0, -0.4).finished();
  const VectorXd qdd = (VectorXd(2) << 0.3, 0.1).finished();
  EXPECT_EQ(Tau(r.model, q, qd, qdd, Loads::Of(r.model)), Tau(plain.model, q, qd, qdd, Loads::Of(plain.model)));
  EXPECT_GE(r.model.FindFrame("antenna"), 0);  // still a frame
  EXPECT_THROW(LoadUrdfString(TwoLink(Inertial("1", "0.01", "0", "0.01", "0.01"), welded(bad)), "", Strict()),
               urdf::UrdfError);
  EXPECT_THROW(LoadUrdfString(TwoLink(bad), ""), urdf::UrdfError);  // the same link moving
  const urdf::Robot neg = LoadUrdfString(
      TwoLink(Inertial("1", "0.01", "0", "0.01", "0.01"), welded(Inertial("-0.001", "0", "0", "0", "0"))), "");
  EXPECT_EQ(Kinds(neg), (std::vector<std::string>{"inertia_ignored"}));
  EXPECT_NE(neg.warnings[0].find("negative mass"), std::string::npos) << neg.warnings[0];
  // a plausible welded inertia is silent
  EXPECT_TRUE(LoadUrdfString(TwoLink(Inertial("1", "0.01", "0", "0.01", "0.01"),
                                     welded(Inertial("1e-6", "1e-9", "0", "1e-9", "1e-9"))),
                             "")
                  .load_warnings.empty());
}

}  // namespace
}  // namespace chaindyn::test
