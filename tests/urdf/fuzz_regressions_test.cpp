// Regression tests for the URDF nesting-limit bypasses found while fuzzing (docs/fuzzing.md,
// findings 1-3 and 8). The first three once crashed the process: the text scan (CheckXmlText)
// that bounds TinyXML's recursion counted nesting differently from TinyXML, so TinyXML recursed
// 50,000 elements deep and overflowed the stack.
#include <gtest/gtest.h>

#include <string>

#include "core/urdf/robot.hpp"

namespace chaindyn::test {
namespace {

using urdf::LoadUrdfString;
using urdf::UrdfError;

const std::string kRobot = "<robot name=\"x\"><link name=\"a\"/></robot>";

std::string Nested(int levels) {
  std::string s;
  for (int i = 0; i < levels; ++i) s += "<e>";
  for (int i = 0; i < levels; ++i) s += "</e>";
  return s;
}

std::string ErrorOf(const std::string& xml) {
  try {
    LoadUrdfString(xml, "");
  } catch (const UrdfError& e) {
    return e.what();
  }
  return "(loaded)";
}

constexpr int kDeep = 50000;  // urdfdom's TinyXML overflows the stack at ~40,000 (docs/urdf.md)

TEST(FuzzRegressions, ClosingTagsBeforeTheRootDoNotBuyNestingDepth) {
  // Scan: 50,000 x "</a>" took the depth to -50,000, so 50,000 nested <e> passed as depth 0.
  // TinyXML: "</a>" at document level is an "unknown" node; the <e>s nest for real.
  std::string xml;
  for (int i = 0; i < kDeep; ++i) xml += "</a>";
  xml += kRobot + Nested(kDeep);
  EXPECT_NE(ErrorOf(xml).find("malformed XML: closing tag without an open element at line 1"), std::string::npos)
      << ErrorOf(xml);
  // After the root element too.
  EXPECT_NE(ErrorOf(kRobot + "</robot>" + Nested(10)).find("closing tag without an open element"), std::string::npos);
}

TEST(FuzzRegressions, GreaterThanInsideADeclarationIsRejected) {
  // Scan: skipped "<?x > <e><e>... ?>" to the "?>". TinyXML: the declaration ends at the first
  // '>', then it parses the <e>s.
  const std::string xml = "<?x >" + Nested(kDeep) + "?>" + kRobot;
  EXPECT_NE(ErrorOf(xml).find("malformed XML: '>' inside <?...?> at line 1"), std::string::npos) << ErrorOf(xml);
  EXPECT_NE(ErrorOf("<?xml version=\"1.0\" x=\">\"?>" + kRobot).find("'>' inside <?...?>"), std::string::npos);
}

TEST(FuzzRegressions, UnknownNodesWithQuotesAreRejected) {
  // Scan: "<1 \"<e><e>...\">" was one tag with a quoted value. TinyXML: "<1" starts an unknown
  // node that ends at the first '>' (no quotes), then it parses the <e>s.
  const std::string xml = "<robot name=\"x\"><1 \"" + Nested(kDeep) + "\"><link name=\"a\"/></robot>";
  EXPECT_NE(ErrorOf(xml).find("malformed XML: '<' not followed by an element name at line 1"), std::string::npos)
      << ErrorOf(xml);
  for (const char* bad : {"< robot/>", "<1/>", "<:x/>", "<\xc3\xa4/>", "<"})
    EXPECT_NE(ErrorOf(bad).find("not followed by an element name"), std::string::npos) << bad;
}

TEST(FuzzRegressions, SelfClosingElementsCountTowardsTheDepth) {
  // fuzz_urdf: a self-closing element inside max_depth open ones sat at depth max_depth + 1.
  urdf::LoadOptions opt;
  opt.max_depth = 1;
  try {
    LoadUrdfString(kRobot, "", opt);  // <link/> is at depth 2
    ADD_FAILURE() << "loaded";
  } catch (const UrdfError& e) {
    EXPECT_NE(std::string(e.what()).find("XML nested deeper than the limit of 1 elements"), std::string::npos) << e.what();
  }
  opt.max_depth = 2;  // passes the scan; rejected later for having no joint
  try {
    LoadUrdfString(kRobot, "", opt);
    ADD_FAILURE() << "loaded";
  } catch (const UrdfError& e) {
    EXPECT_NE(std::string(e.what()).find("no moving joints"), std::string::npos) << e.what();
  }
}

TEST(FuzzRegressions, OrdinaryProloguesStillLoad) {
  const std::string limit = "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>";
  const std::string xml =
      "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n<!-- generated -->\n<?ignored instruction?>\n"
      "<robot name=\"ok\"><link name=\"_base\"/><link name=\"a\"><inertial><mass value=\"1\"/>"
      "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>"
      "<joint name=\"j\" type=\"revolute\"><parent link=\"_base\"/><child link=\"a\"/>" + limit +
      "</joint></robot>\n<!-- trailing comment -->\n";
  EXPECT_EQ(LoadUrdfString(xml, "").model.dof(), 1);
}

}  // namespace
}  // namespace chaindyn::test
