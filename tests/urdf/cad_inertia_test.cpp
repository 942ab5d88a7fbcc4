// Inertias as CAD exports them: accepted with a structured warning unless the dynamics are
// undefined; strict = true refuses as before (tests/urdf/bad_urdf_test.cpp has the refusals).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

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

}  // namespace
}  // namespace chaindyn::test
