// The URDF -> Model mapping (core/urdf/robot.cpp): origins, axes, inertial frames, fixed-joint
// merging, joint order, tip frame, limits, visuals, warnings.
#include <gtest/gtest.h>

#include <cmath>

#include "core/rigid_body_motions.hpp"
#include "tests/urdf/urdf_test_util.hpp"

namespace chaindyn::test {
namespace {

using urdf::LoadUrdfString;

std::string Link(const std::string& name, const std::string& inertial = "") {
  return "<link name=\"" + name + "\">" + inertial + "</link>\n";
}
std::string Inertial(double m, const std::string& xyz = "0 0 0", const std::string& rpy = "0 0 0",
                     const std::string& I = "ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.02\" iyz=\"0\" izz=\"0.025\"") {
  return "<inertial><origin xyz=\"" + xyz + "\" rpy=\"" + rpy + "\"/><mass value=\"" + std::to_string(m) +
         "\"/><inertia " + I + "/></inertial>";
}
std::string Joint(const std::string& name, const std::string& type, const std::string& parent, const std::string& child,
                  const std::string& xyz = "0 0 0", const std::string& rpy = "0 0 0", const std::string& axis = "0 0 1",
                  const std::string& extra = "<limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"2\"/>") {
  std::string s = "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent + "\"/><child link=\"" +
                  child + "\"/><origin xyz=\"" + xyz + "\" rpy=\"" + rpy + "\"/>";
  if (type != "fixed") s += "<axis xyz=\"" + axis + "\"/>" + extra;
  return s + "</joint>\n";
}
std::string Robot(const std::string& body) { return "<robot name=\"t\">\n" + body + "</robot>\n"; }

TEST(UrdfLoader, JointOriginRpyIsRzRyRx) {
  const auto r = LoadUrdfString(Robot(Link("base") + Link("a", Inertial(1)) +
                                      Joint("j", "revolute", "base", "a", "0.1 -0.2 0.3", "0.3 -0.7 1.1")), "");
  ASSERT_EQ(r.model.dof(), 1);
  EXPECT_LT((r.model.M[0].R - RpyToRotation(0.3, -0.7, 1.1)).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT((r.model.M[0].p - Vector3d(0.1, -0.2, 0.3)).norm(), 1e-15);
  // explicitly: Rz(yaw) Ry(pitch) Rx(roll)
  const Matrix3d R = (Eigen::AngleAxisd(1.1, Vector3d::UnitZ()) * Eigen::AngleAxisd(-0.7, Vector3d::UnitY()) *
                      Eigen::AngleAxisd(0.3, Vector3d::UnitX())).toRotationMatrix();
  EXPECT_LT((r.model.M[0].R - R).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_EQ(r.model.base_name, "base");
}

TEST(UrdfLoader, AxesAreNormalisedInTheChildFrame) {
  const auto r = LoadUrdfString(Robot(Link("base") + Link("a", Inertial(1)) + Link("b", Inertial(1)) +
                                      Joint("j1", "revolute", "base", "a", "0 0 0", "0 0 0", "0 0 2") +
                                      Joint("j2", "prismatic", "a", "b", "0 0 0", "0 0 0", "1 1 0")), "");
  Vector6d A1, A2;
  A1 << 0, 0, 1, 0, 0, 0;
  A2 << 0, 0, 0, std::sqrt(0.5), std::sqrt(0.5), 0;
  EXPECT_LT((r.model.joints[0].A - A1).norm(), 1e-15);
  EXPECT_LT((r.model.joints[1].A - A2).norm(), 1e-15);
  EXPECT_EQ(r.model.joints[1].type, JointType::kPrismatic);
}

// chaindyn extension: <axis normalize="false"> keeps the written length (a book screw axis with
// |omega| != 1); any other value than true/false is an error naming the joint.
TEST(UrdfLoader, AxisNormalizeFalseKeepsTheWrittenLength) {
  auto joint = [](const std::string& axis_attrs) {
    return "<joint name=\"j1\" type=\"continuous\"><parent link=\"base\"/><child link=\"a\"/>"
           "<axis " + axis_attrs + "/></joint>";
  };
  const auto kept = LoadUrdfString(Robot(Link("base") + Link("a", Inertial(1)) + joint("xyz=\"1 0 1\" normalize=\"false\"")), "");
  Vector6d A;
  A << 1, 0, 1, 0, 0, 0;
  EXPECT_LT((kept.model.joints[0].A - A).norm(), 1e-15);
  EXPECT_NEAR(kept.model.joints[0].scale, std::sqrt(2.0), 1e-15);
  const auto unit = LoadUrdfString(Robot(Link("base") + Link("a", Inertial(1)) + joint("xyz=\"1 0 1\" normalize=\"true\"")), "");
  EXPECT_NEAR(unit.model.joints[0].A.head<3>().norm(), 1.0, 1e-15);
  try {
    LoadUrdfString(Robot(Link("base") + Link("a", Inertial(1)) + joint("xyz=\"1 0 1\" normalize=\"maybe\"")), "");
    FAIL() << "normalize=maybe accepted";
  } catch (const urdf::UrdfError& e) {
    EXPECT_EQ(e.element(), "joint 'j1'");
  }
}

TEST(UrdfLoader, DefaultAxisIsX) {
  const std::string j = "<joint name=\"j\" type=\"continuous\"><parent link=\"base\"/><child link=\"a\"/></joint>";
  const auto r = LoadUrdfString(Robot(Link("base") + Link("a", Inertial(1)) + j), "");
  EXPECT_LT((r.model.joints[0].A.head<3>() - Vector3d::UnitX()).norm(), 1e-15);
  EXPECT_EQ(r.model.joints[0].type, JointType::kContinuous);
}

TEST(UrdfLoader, InertialOriginRotatesTheTensor) {
  const auto r = LoadUrdfString(
      Robot(Link("base") + Link("a", Inertial(2.5, "0.1 0.2 -0.3", "0.4 0.5 -0.6",
                                              "ixx=\"0.01\" ixy=\"0.001\" ixz=\"0\" iyy=\"0.02\" iyz=\"-0.002\" izz=\"0.025\"")) +
            Joint("j", "revolute", "base", "a")), "");
  Matrix3d I;
  I << 0.01, 0.001, 0, 0.001, 0.02, -0.002, 0, -0.002, 0.025;
  const Matrix3d R = RpyToRotation(0.4, 0.5, -0.6);
  const SpatialInertia& G = r.model.inertia[0];
  EXPECT_DOUBLE_EQ(G.mass, 2.5);
  EXPECT_LT((G.com - Vector3d(0.1, 0.2, -0.3)).norm(), 1e-15);
  EXPECT_LT((G.inertia_com - R * I * R.transpose()).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(UrdfLoader, FixedJointsMergeIntoTheParentAndStayFrames) {
  // Body a (1 kg at its origin) carries a fixed link f (3 kg point mass at f's origin, f 0.2 m
  // along x of a and rotated): composite mass 4, COM 0.15 along x, I_c by the parallel axis rule.
  const std::string pm = "ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"";
  const auto r = LoadUrdfString(
      Robot(Link("base") + Link("a", Inertial(1, "0 0 0", "0 0 0", pm)) + Link("f", Inertial(3, "0 0 0", "0 0 0", pm)) +
            Link("tool") + Joint("j", "revolute", "base", "a") + Joint("jf", "fixed", "a", "f", "0.2 0 0", "0 0 1.0") +
            Joint("jt", "fixed", "f", "tool", "0 0 0.1")), "");
  ASSERT_EQ(r.model.dof(), 1);
  const SpatialInertia& G = r.model.inertia[0];
  EXPECT_DOUBLE_EQ(G.mass, 4);
  EXPECT_LT((G.com - Vector3d(0.15, 0, 0)).norm(), 1e-15);
  // two point masses 1 kg at -0.15 and 3 kg at +0.05 (relative to the COM) along x
  const double Iyy = 1 * 0.15 * 0.15 + 3 * 0.05 * 0.05;
  EXPECT_NEAR(G.inertia_com(1, 1), Iyy, 1e-15);
  EXPECT_NEAR(G.inertia_com(2, 2), Iyy, 1e-15);
  EXPECT_NEAR(G.inertia_com(0, 0), 0, 1e-15);
  const int f = r.model.FindFrame("f"), t = r.model.FindFrame("tool");
  ASSERT_GE(f, 0);
  ASSERT_GE(t, 0);
  EXPECT_EQ(r.model.frames[f].body, 0);
  EXPECT_EQ(r.model.frames[t].body, 0);
  EXPECT_LT((r.model.frames[t].placement.p - Vector3d(0.2, 0, 0.1)).norm(), 1e-15);
  EXPECT_LT((r.model.frames[t].placement.R - RpyToRotation(0, 0, 1.0)).norm(), 1e-15);
  EXPECT_EQ(r.model.frames[r.model.tip_frame].name, "tool");
}

TEST(UrdfLoader, JointOrderIsDepthFirstInDocumentOrder) {
  // Document order of the joints: jc (a->c), ja (base->a), jb (base->b), jd (c->d).
  // Depth first from base, children in document order: ja, jc, jd, jb.
  const auto r = LoadUrdfString(Robot(Link("base") + Link("b", Inertial(1)) + Link("a", Inertial(1)) +
                                      Link("c", Inertial(1)) + Link("d", Inertial(1)) +
                                      Joint("jc", "revolute", "a", "c") + Joint("ja", "revolute", "base", "a") +
                                      Joint("jb", "revolute", "base", "b") + Joint("jd", "revolute", "c", "d")), "");
  ASSERT_EQ(r.model.dof(), 4);
  EXPECT_EQ(r.model.joints[0].name, "ja");
  EXPECT_EQ(r.model.joints[1].name, "jc");
  EXPECT_EQ(r.model.joints[2].name, "jd");
  EXPECT_EQ(r.model.joints[3].name, "jb");
  EXPECT_EQ(r.model.parent, (std::vector<int>{-1, 0, 1, -1}));
  EXPECT_EQ(r.model.frames[r.model.tip_frame].name, "d");  // deepest link of the longest chain
}

TEST(UrdfLoader, TipFrameDefaultPrefersARigidToolOverAFinger) {
  // Both "tcp" (fixed) and "finger" (prismatic) are at depth 3; the tool frame wins.
  const auto r = LoadUrdfString(Robot(Link("base") + Link("a", Inertial(1)) + Link("hand", Inertial(1)) +
                                      Link("finger", Inertial(0.1)) + Link("tcp") +
                                      Joint("j", "revolute", "base", "a") + Joint("jh", "fixed", "a", "hand") +
                                      Joint("jf", "prismatic", "hand", "finger") + Joint("jt", "fixed", "hand", "tcp")), "");
  EXPECT_EQ(r.model.frames[r.model.tip_frame].name, "tcp");
  urdf::LoadOptions opt;
  opt.tip_frame = "finger";
  const auto r2 = LoadUrdfString(r.urdf, "", opt);
  EXPECT_EQ(r2.model.frames[r2.model.tip_frame].name, "finger");
  opt.tip_frame = "nope";
  EXPECT_THROW(LoadUrdfString(r.urdf, "", opt), urdf::UrdfError);
}

TEST(UrdfLoader, LimitsDampingFrictionCarried) {
  const auto r = LoadUrdfString(
      Robot(Link("base") + Link("a", Inertial(1)) + Link("b", Inertial(1)) +
            Joint("j1", "revolute", "base", "a", "0 0 0", "0 0 0", "0 0 1",
                  "<limit lower=\"-1.5\" upper=\"2.5\" effort=\"40\" velocity=\"3\"/><dynamics damping=\"0.7\" friction=\"1.25\"/>") +
            Joint("j2", "continuous", "a", "b", "0 0 0", "0 0 0", "0 1 0", "<limit effort=\"5\" velocity=\"6\"/>")), "");
  const chaindyn::Joint& j1 = r.model.joints[0];
  EXPECT_DOUBLE_EQ(j1.limits.lower, -1.5);
  EXPECT_DOUBLE_EQ(j1.limits.upper, 2.5);
  EXPECT_DOUBLE_EQ(j1.limits.effort, 40);
  EXPECT_DOUBLE_EQ(j1.limits.velocity, 3);
  EXPECT_DOUBLE_EQ(j1.damping, 0.7);
  EXPECT_DOUBLE_EQ(j1.friction, 1.25);
  const chaindyn::Joint& j2 = r.model.joints[1];
  EXPECT_TRUE(std::isinf(j2.limits.lower) && j2.limits.lower < 0);
  EXPECT_TRUE(std::isinf(j2.limits.upper) && j2.limits.upper > 0);
  EXPECT_DOUBLE_EQ(j2.limits.effort, 5);
  EXPECT_DOUBLE_EQ(j2.limits.velocity, 6);
}

TEST(UrdfLoader, VisualsPrimitivesAndMaterials) {
  const std::string link =
      "<link name=\"a\">" + Inertial(1) +
      "<visual><origin xyz=\"0 0 0.1\" rpy=\"0 0 0\"/><geometry><box size=\"0.1 0.2 0.3\"/></geometry>"
      "<material name=\"red\"/></visual>"
      "<visual><geometry><cylinder radius=\"0.05\" length=\"0.4\"/></geometry>"
      "<material name=\"inline\"><color rgba=\"0 1 0 0.5\"/></material></visual>"
      "<visual><geometry><sphere radius=\"0.07\"/></geometry></visual></link>";
  const auto r = LoadUrdfString(
      Robot("<material name=\"red\"><color rgba=\"1 0 0 1\"/></material>" + Link("base") + link +
            Joint("j", "revolute", "base", "a")), "");
  ASSERT_EQ(r.visuals.size(), 3u);
  EXPECT_EQ(r.visuals[0].type, urdf::GeometryType::kBox);
  EXPECT_EQ(r.visuals[0].size, Vector3d(0.1, 0.2, 0.3));
  EXPECT_EQ(r.visuals[0].material, "red");
  EXPECT_TRUE(r.visuals[0].has_color);
  EXPECT_FLOAT_EQ(r.visuals[0].color.r, 1.0f);
  EXPECT_FLOAT_EQ(r.visuals[0].color.g, 0.0f);
  EXPECT_LT((r.visuals[0].origin.p - Vector3d(0, 0, 0.1)).norm(), 1e-15);
  EXPECT_EQ(r.visuals[1].type, urdf::GeometryType::kCylinder);
  EXPECT_EQ(r.visuals[1].size, Vector3d(0.05, 0.4, 0));
  EXPECT_FLOAT_EQ(r.visuals[1].color.a, 0.5f);
  EXPECT_EQ(r.visuals[2].type, urdf::GeometryType::kSphere);
  EXPECT_FALSE(r.visuals[2].has_color);
  EXPECT_EQ(r.visuals[2].frame, r.model.FindFrame("a"));
}

TEST(UrdfLoader, MissingInertialIsAWarningAndAMasslessTipMakesMSingular) {
  const auto r = LoadUrdfString(Robot(Link("base") + Link("a", Inertial(1)) + Link("b") +
                                      Joint("j1", "revolute", "base", "a") +
                                      Joint("j2", "revolute", "a", "b", "0.3 0 0")), "");
  EXPECT_TRUE(r.mass_matrix_singular);
  ASSERT_EQ(r.warnings.size(), 2u);
  EXPECT_NE(r.warnings[0].find("link 'b' has no <inertial>"), std::string::npos) << r.warnings[0];
  EXPECT_NE(r.warnings[1].find("joint 'j2' moves only massless links"), std::string::npos) << r.warnings[1];
}

TEST(UrdfLoader, PointMassOnItsOwnAxisIsASingularMassMatrix) {
  const std::string pm = "ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"";
  const auto r = LoadUrdfString(Robot(Link("base") + Link("a", Inertial(1, "0 0 0.5", "0 0 0", pm)) +
                                      Joint("j1", "revolute", "base", "a")), "");
  EXPECT_TRUE(r.mass_matrix_singular);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("singular"), std::string::npos);
}

TEST(UrdfLoader, LoadUrdfFileKeepsTheSourceFolder) {
  const auto r = LoadBundled("planar_2r");
  EXPECT_EQ(r.source_dir, std::filesystem::canonical(RobotsDir() / "planar_2r"));
  EXPECT_NE(r.urdf.find("<robot name=\"planar_2r\">"), std::string::npos);
  EXPECT_THROW(urdf::LoadUrdfFile(RobotsDir() / "no_such_robot.urdf"), urdf::UrdfError);
}

}  // namespace
}  // namespace chaindyn::test
