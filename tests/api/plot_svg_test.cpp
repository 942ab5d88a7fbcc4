// plot.svg stays well-formed XML whatever the joint names hold: a real XML parser (expat, the
// parser of Python's xml.etree and of Firefox) reads the plot of a robot whose joint names carry
// control characters ("&#1;"), bytes that are not UTF-8 and markup characters.
#include "api/endpoints/plot_svg.hpp"

#include <expat.h>
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

// True if expat parses `xml` as one well-formed document (XML 1.0: characters, UTF-8, markup,
// one root element, every tag closed); its complaint with line and column in `error` otherwise.
bool ParsesAsXml(const std::string& xml, std::string& error) {
  const std::unique_ptr<XML_ParserStruct, void (*)(XML_Parser)> parser(XML_ParserCreate(nullptr), XML_ParserFree);
  if (!parser) {
    error = "XML_ParserCreate failed";
    return false;
  }
  if (XML_Parse(parser.get(), xml.data(), static_cast<int>(xml.size()), /*isFinal=*/1) == XML_STATUS_OK) return true;
  error = std::string(XML_ErrorString(XML_GetErrorCode(parser.get()))) + " at line " +
          std::to_string(XML_GetCurrentLineNumber(parser.get())) + ", column " +
          std::to_string(XML_GetCurrentColumnNumber(parser.get()));
  return false;
}

// The checker rejects what the tests below must never see, so their passes mean something.
TEST(PlotSvg, TheXmlCheckerRejectsWhatXmlCannotHold) {
  std::string error;
  EXPECT_TRUE(ParsesAsXml("<svg a=\"&lt;&#9;\xc3\xa9\">t&amp;\xf0\x9f\xa4\x96</svg>", error)) << error;
  for (const std::string& bad : {
           std::string("<svg>&#1;</svg>"),          // a control character by reference
           std::string("<svg>\x01</svg>"),          // ... and as a raw byte
           std::string("<svg>&#xFFFE;</svg>"),      // a non-character
           std::string("<svg>\xff</svg>"),          // not UTF-8
           std::string("<svg>\xed\xa0\x80</svg>"),  // a UTF-16 surrogate in UTF-8
           std::string("<svg>a < b</svg>"),         // an unescaped '<'
           std::string("<svg a=\"x\"y\"/>"),        // an unescaped quote in an attribute
           std::string("<svg><g></svg>"),           // an unclosed element
       }) {
    error.clear();
    EXPECT_FALSE(ParsesAsXml(bad, error)) << bad;
    EXPECT_FALSE(error.empty()) << bad;
  }
}

// A 2-joint arm whose joints are named `a` and `b` (as written in the XML).
std::string Arm(const std::string& a, const std::string& b) {
  auto link = [](const std::string& n) {
    return "<link name=\"" + n + "\"><inertial><origin xyz=\"0.2 0 0\"/><mass value=\"1\"/><inertia ixx=\"0.01\" "
           "iyy=\"0.01\" izz=\"0.01\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>";
  };
  auto joint = [](const std::string& n, const char* parent, const char* child) {
    return "<joint name=\"" + n + "\" type=\"revolute\"><parent link=\"" + parent + "\"/><child link=\"" + child +
           "\"/><origin xyz=\"0.4 0 0\"/><axis xyz=\"0 1 0\"/><limit lower=\"-3\" upper=\"3\" effort=\"9\" "
           "velocity=\"9\"/></joint>";
  };
  return "<robot name=\"names\"><link name=\"base\"/>" + link("l1") + link("l2") + joint(a, "base", "l1") +
         joint(b, "l1", "l2") + "</robot>";
}

TEST(PlotSvg, JointNamesWithControlCharactersKeepTheSvgWellFormed) {
  TestServer server(TestRobotsDir(), TempDir("svg"));
  auto c = server.Client();
  const std::string cases[][2] = {
      {"a&#1;b", "c&#x1F;d"},           // control characters XML 1.0 cannot hold
      {"e&lt;f&amp;g", "h&quot;i&#9;j"},  // markup characters and a tab (allowed)
      {"k\xc3\xa9l", "m&#xFFFE;n"},      // UTF-8 (kept) and a non-character
  };
  for (const auto& names : cases) {
    const nlohmann::json body = {{"robot", {{"urdf", Arm(names[0], names[1])}}}, {"q0", {0.1, 0.2}}, {"dt", 0.01},
                                 {"steps", 20}};
    auto sim = c.Post("/simulate", body.dump(), "application/json");
    ASSERT_TRUE(sim);
    ASSERT_EQ(sim->status, 200) << names[0] << " " << sim->body;
    const std::string id = Json(sim)["id"];
    auto svg = c.Get(("/simulations/" + id + "/plot.svg").c_str());
    ASSERT_TRUE(svg);
    ASSERT_EQ(svg->status, 200);
    std::string error;
    EXPECT_TRUE(ParsesAsXml(svg->body, error)) << names[0] << ", " << names[1] << ": " << error;
    EXPECT_EQ(svg->body.find('\x01'), std::string::npos);
  }
}

TEST(PlotSvg, WhatXmlCannotHoldIsReplacedAndTheRestKept) {
  // A plot straight from PlotSvg, checked by the same parser: every byte 0x00-0x1f, broken and
  // overlong UTF-8, a surrogate, U+FFFF; and the characters that must survive as they are.
  std::string bad;
  for (int c = 0; c < 0x20; ++c) bad += static_cast<char>(c);
  bad += "\xff\xc0\xaf\xed\xa0\x80\xef\xbf\xbf\xe2\x82";
  const std::string good = "tab\there \xc3\xa9 \xe2\x82\xac \xf0\x9f\xa4\x96 <&>\"";
  PlotPanel panel{"panel " + bad, {{"series " + bad + good, {0.0, 1.0, 0.5}}}, {}};
  const std::string svg = PlotSvg("title " + good, {0.0, 0.1, 0.2}, {panel});
  std::string error;
  EXPECT_TRUE(ParsesAsXml(svg, error)) << error;
  EXPECT_NE(svg.find("\xc3\xa9 \xe2\x82\xac \xf0\x9f\xa4\x96 &lt;&amp;&gt;&quot;"), std::string::npos);
  EXPECT_NE(svg.find("\xef\xbf\xbd"), std::string::npos);  // U+FFFD in place of the rest
}

}  // namespace
}  // namespace chaindyn::api::test
