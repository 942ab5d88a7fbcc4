// Every bad URDF gives a UrdfError naming the element and the fault (docs/urdf.md lists the
// messages); never a crash or a hang.
#include <gtest/gtest.h>

#include "core/mass_matrix.hpp"
#include "tests/urdf/urdf_test_util.hpp"

namespace chaindyn::test {
namespace {

using urdf::LoadOptions;
using urdf::LoadUrdfString;
using urdf::UrdfError;

const std::string kInertial =
    "<inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial>";
const std::string kLimit = "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>";

std::string Arm(const std::string& link_a_body = kInertial, const std::string& joint_body = kLimit,
                const std::string& type = "revolute", const std::string& extra = "") {
  return "<robot name=\"bad\"><link name=\"base\"/><link name=\"a\">" + link_a_body +
         "</link><joint name=\"j\" type=\"" + type + "\"><parent link=\"base\"/><child link=\"a\"/>" + joint_body +
         "</joint>" + extra + "</robot>";
}

// Loads `xml` expecting a UrdfError whose element() is `element` and whose message contains `text`.
void ExpectError(const std::string& xml, const std::string& element, const std::string& text,
                 const LoadOptions& opt = {}) {
  try {
    LoadUrdfString(xml, "", opt);
    ADD_FAILURE() << "no error; expected: " << text;
  } catch (const UrdfError& e) {
    EXPECT_EQ(e.element(), element) << e.what();
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

TEST(BadUrdf, MalformedXml) {
  ExpectError("<robot name=\"x\"><link name=\"a\"></robot>", "", "malformed XML");
  ExpectError("<robot name=\"x\"><link name=\"a\"", "", "malformed XML: unterminated tag");
  ExpectError("", "", "malformed XML");
  ExpectError("<sdf><model/></sdf>", "", "a URDF needs <robot>");
}

TEST(BadUrdf, DoctypeAndEntitiesRejected) {
  ExpectError("<?xml version=\"1.0\"?><!DOCTYPE r [<!ENTITY a \"aaaa\">]><robot name=\"x\"/>", "",
              "DOCTYPE/ENTITY declarations are not allowed");
  ExpectError("<robot name=\"x\"><!ENTITY a SYSTEM \"file:///etc/passwd\"></robot>", "",
              "DOCTYPE/ENTITY declarations are not allowed");
}

TEST(BadUrdf, SizeAndDepthLimits) {
  LoadOptions opt;
  opt.max_bytes = 1000;
  ExpectError(Arm() + std::string(2000, ' '), "", "larger than the limit of 1000 bytes", opt);
  // 100,000 nested elements would overflow urdfdom's/TinyXML's recursion: rejected by the scan.
  std::string deep = "<robot name=\"x\"><link name=\"a\">";
  for (int i = 0; i < 100000; ++i) deep += "<e>";
  for (int i = 0; i < 100000; ++i) deep += "</e>";
  deep += "</link></robot>";
  ExpectError(deep, "", "XML nested deeper than the limit of 64 elements");
  // Comments, CDATA and quoted '>' do not count as nesting.
  const std::string ok = "<robot name=\"x\"><!-- <a><b><c> --><link name=\"base\"/><link name=\"a\" note=\"x>y\">" +
                         kInertial + "</link><joint name=\"j\" type=\"revolute\"><parent link=\"base\"/>"
                         "<child link=\"a\"/>" + kLimit + "</joint></robot>";
  LoadOptions shallow;
  shallow.max_depth = 4;
  EXPECT_EQ(LoadUrdfString(ok, "", shallow).model.dof(), 1);
  LoadOptions links;
  links.max_links = 1;
  ExpectError(Arm(), "", "the robot has 2 links, more than the limit of 1", links);
}

TEST(BadUrdf, NegativeOrNonFiniteMass) {
  ExpectError(Arm("<inertial><mass value=\"-2\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>"),
              "link 'a'", "is negative");
  ExpectError(Arm("<inertial><mass value=\"nan\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>"),
              "link 'a'", "<mass value=\"nan\">: 'nan' is not a finite number");
  ExpectError(Arm("<inertial><mass value=\"abc\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>"),
              "link 'a'", "'abc' is not a number");
}

TEST(BadUrdf, NanOrInfAnywhere) {
  ExpectError(Arm(kInertial, "<origin xyz=\"0 inf 0\"/>" + kLimit), "joint 'j'", "'inf' is not a finite number");
  ExpectError(Arm(kInertial, "<axis xyz=\"0 0 NaN\"/>" + kLimit), "joint 'j'", "'NaN' is not a finite number");
  ExpectError(Arm(kInertial, "<limit lower=\"-inf\" upper=\"1\" effort=\"1\" velocity=\"1\"/>"), "joint 'j'",
              "not a finite number");
  ExpectError(Arm("<inertial><mass value=\"1\"/><inertia ixx=\"1e999\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>"),
              "link 'a'", "out of range");
  ExpectError(Arm(kInertial + "<visual><geometry><box size=\"1 nan 1\"/></geometry></visual>"), "link 'a'",
              "not a finite number");
  ExpectError(Arm(kInertial, "<origin xyz=\"0 1\"/>" + kLimit), "joint 'j'", "expects 3 numbers, got 2");
}

// Refused without strict: only what leaves the dynamics undefined (a principal moment below
// -1e-9 of the largest). The rest is a warning (tests/urdf/cad_inertia_test.cpp).
TEST(BadUrdf, InertiaWithANegativePrincipalMoment) {
  ExpectError(Arm("<inertial><mass value=\"1\"/><inertia ixx=\"-0.1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>"),
              "link 'a'", "inertia has a negative principal moment (principal moments -0.1, 1, 1)");
  ExpectError(Arm("<inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"2\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>"),
              "link 'a'", "inertia has a negative principal moment");
  ExpectError(Arm("<inertial><mass value=\"1\"/><inertia ixx=\"-1\" ixy=\"0\" ixz=\"0\" iyy=\"-1\" iyz=\"0\" izz=\"-1\"/></inertial>"),
              "link 'a'", "inertia has a negative principal moment");
  ExpectError(Arm("<inertial><mass value=\"-1\"/></inertial>"), "link 'a'", "is negative");
}

// strict = true keeps the refusals of a physics engine's loader.
TEST(BadUrdf, StrictInertiaNotPositiveDefiniteOrBreakingTheTriangleInequality) {
  LoadOptions strict;
  strict.strict = true;
  ExpectError(Arm("<inertial><mass value=\"1\"/><inertia ixx=\"-0.1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>"),
              "link 'a'", "inertia is not positive definite", strict);
  ExpectError(Arm("<inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"2\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>"),
              "link 'a'", "inertia is not positive definite", strict);
  ExpectError(Arm("<inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"3\"/></inertial>"),
              "link 'a'", "inertia breaks the triangle inequality", strict);
  ExpectError(Arm("<inertial><mass value=\"1\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>"),
              "link 'a'", "inertia is not positive definite", strict);
}

TEST(BadUrdf, CyclesAndBrokenTrees) {
  // A cycle a -> b -> a that misses the root (urdfdom would accept it and a walk would never end).
  const std::string links = "<link name=\"base\"/><link name=\"a\">" + kInertial + "</link><link name=\"b\">" + kInertial + "</link>";
  const auto joint = [](const std::string& n, const std::string& p, const std::string& c) {
    return "<joint name=\"" + n + "\" type=\"revolute\"><parent link=\"" + p + "\"/><child link=\"" + c + "\"/>" + kLimit + "</joint>";
  };
  ExpectError("<robot name=\"c\">" + links + joint("j1", "a", "b") + joint("j2", "b", "a") + "</robot>", "link 'a'",
              "is not connected to the root link 'base': its joints form a cycle");
  // Every link has a parent: no root at all.
  ExpectError("<robot name=\"c\">" + links + joint("j1", "a", "b") + joint("j2", "b", "a") + joint("j3", "b", "base") + "</robot>", "",
              "no root link");
  ExpectError("<robot name=\"c\">" + links + joint("j1", "base", "a") + joint("j2", "b", "b") + "</robot>", "joint 'j2'",
              "to itself");
  ExpectError("<robot name=\"c\">" + links + joint("j1", "base", "a") + joint("j2", "base", "a") + "</robot>", "link 'a'",
              "is the child of two joints ('j1' and 'j2')");
  ExpectError("<robot name=\"c\">" + links + joint("j1", "base", "a") + "</robot>", "", "two root links 'base' and 'b'");
  ExpectError("<robot name=\"c\">" + links + joint("j1", "base", "a") + joint("j2", "a", "ghost") + "</robot>",
              "joint 'j2'", "child link 'ghost' does not exist");
  ExpectError("<robot name=\"c\">" + links + joint("j1", "nowhere", "a") + "</robot>", "joint 'j1'",
              "parent link 'nowhere' does not exist");
  ExpectError("<robot name=\"c\">" + links + "<link name=\"a\"/>" + joint("j1", "base", "a") + "</robot>", "link 'a'",
              "is defined twice");
  ExpectError("<robot name=\"c\">" + links + joint("j1", "base", "a") + joint("j1", "a", "b") + "</robot>", "joint 'j1'",
              "is defined twice");
  ExpectError("<robot name=\"c\">" + links + "<joint name=\"j\" type=\"fixed\"><child link=\"a\"/></joint></robot>",
              "joint 'j'", "has no <parent");
}

TEST(BadUrdf, EmptyRobotAndNoMovingJoints) {
  ExpectError("<robot name=\"empty\"/>", "", "the robot has no links (empty robot)");
  ExpectError("<robot name=\"one\"><link name=\"base\"/></robot>", "", "the robot has no moving joints");
  ExpectError(Arm(kInertial, "", "fixed"), "", "the robot has no moving joints");
}

TEST(BadUrdf, UnsupportedJoints) {
  // a floating joint is accepted only from a world root link with no other joint (tests/urdf/floating_test.cpp)
  ExpectError(Arm(kInertial, kLimit, "revolute",
                  "<link name=\"b\">" + kInertial + "</link><joint name=\"f\" type=\"floating\"><parent link=\"a\"/>"
                  "<child link=\"b\"/></joint>"),
              "joint 'f'", "type 'floating' is supported only from a world link");
  ExpectError(Arm(kInertial, "", "planar"), "joint 'j'", "type 'planar' is not supported");
  ExpectError(Arm(kInertial, "", "ball"), "joint 'j'", "unknown joint type 'ball'");
  LoadOptions strict;
  strict.strict = true;  // without it, the tag is ignored with a warning (mimic_test.cpp)
  ExpectError(Arm(kInertial, kLimit + "<mimic joint=\"other\" multiplier=\"1\"/>"), "joint 'j'",
              "<mimic joint=\"other\"> names a joint that does not exist", strict);
  ExpectError(Arm(kInertial, ""), "joint 'j'", "a revolute joint needs <limit");
  ExpectError(Arm(kInertial, "", "prismatic"), "joint 'j'", "a prismatic joint needs <limit");
}

TEST(BadUrdf, BadJointValues) {
  ExpectError(Arm(kInertial, "<axis xyz=\"0 0 0\"/>" + kLimit), "joint 'j'", "axis is zero");
  ExpectError(Arm(kInertial, "<limit lower=\"1\" upper=\"-1\" effort=\"1\" velocity=\"1\"/>"), "joint 'j'",
              "limit lower 1.000000 > upper -1.000000");
  ExpectError(Arm(kInertial, kLimit + "<dynamics damping=\"-1\"/>"), "joint 'j'", "damping is negative");
  ExpectError(Arm(kInertial, kLimit + "<dynamics friction=\"-1\"/>"), "joint 'j'", "friction is negative");
  ExpectError(Arm(kInertial, "<limit lower=\"-1\" upper=\"1\" effort=\"-1\" velocity=\"1\"/>"), "joint 'j'",
              "limit effort is negative");
}

TEST(BadUrdf, NamesAreRequired) {
  ExpectError("<robot name=\"x\"><link/></robot>", "", "a <link> has no name");
  ExpectError("<robot name=\"x\"><link name=\"a\"/><joint type=\"fixed\"/></robot>", "", "a <joint> has no name");
}

// Joint origins and centres of mass farther than 1e4 m from the base (at q = 0) are refused at
// load, naming the joint or link; just inside the bound the mass matrix still matches its
// closed form M = izz + m r^2.
TEST(BadUrdf, ModelPointsFarFromTheBaseAreRefused) {
  const std::string far = "<origin xyz=\"1e6 0 0\"/><axis xyz=\"0 0 1\"/>" + kLimit;
  ExpectError(Arm(kInertial, far), "joint 'j'", "its origin is 1e+06 m from the base origin at q = 0, beyond the bound of 10000 m");
  ExpectError(Arm(kInertial, "<origin xyz=\"0 -7e7 7e7\"/>" + kLimit), "joint 'j'", "9.9e+07 m from the base");
  // 6 km twice: the second joint is 12 km out
  const std::string two = "<robot name=\"bad\"><link name=\"base\"/><link name=\"a\">" + kInertial +
                          "</link><link name=\"b\">" + kInertial +
                          "</link><joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"a\"/>"
                          "<origin xyz=\"6000 0 0\"/>" + kLimit + "</joint><joint name=\"j2\" type=\"revolute\">"
                          "<parent link=\"a\"/><child link=\"b\"/><origin xyz=\"6000 0 0\"/>" + kLimit + "</joint></robot>";
  ExpectError(two, "joint 'j2'", "1.2e+04 m from the base");
  const std::string far_com = "<inertial><origin xyz=\"0 2e4 0\"/><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" "
                              "ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial>";
  ExpectError(Arm(far_com), "link 'a'", "its centre of mass is 2e+04 m from the base origin");
  // 9 km out, inside the bound: M = izz + m r^2 = 0.01 + 1 (0.2)^2 about the joint's z axis.
  const std::string com = "<inertial><origin xyz=\"0.2 0 0\"/><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" "
                          "ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial>";
  const urdf::Robot r = LoadUrdfString(Arm(com, "<origin xyz=\"9000 0 0\"/><axis xyz=\"0 0 1\"/>" + kLimit), "");
  Data data(r.model);
  const MatrixXd& M = MassMatrix(r.model, data, VectorXd::Constant(1, 0.3));
  EXPECT_NEAR(M(0, 0), 0.05, 0.05 * 1e-6);
}

}  // namespace
}  // namespace chaindyn::test
