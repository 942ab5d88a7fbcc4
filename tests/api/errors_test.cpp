// Bad input, one case at a time: every error is an RFC 9457 problem document whose pointer
// names the failing field.
#include <gtest/gtest.h>

#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

using nlohmann::json;

class Errors : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    Limits l;
    l.max_body_bytes = 1 << 20;
    l.max_batch = 100;
    l.max_steps_dof = 10000;
    server_ = new TestServer(TestRobotsDir(), TempDir("data-err"), l);
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  // Posts `body` and expects a problem document with `status` and `pointer`.
  static json Problem(const std::string& path, const std::string& body, int status, const std::string& pointer,
                      const std::string& content_type = "application/json") {
    auto c = server_->Client();
    auto r = c.Post(path, body, content_type);
    EXPECT_TRUE(r);
    if (!r) return json();
    EXPECT_EQ(r->status, status) << body << " -> " << r->body;
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/problem+json") << r->body;
    json p = json::parse(r->body);
    EXPECT_EQ(p["status"], status);
    EXPECT_TRUE(p["title"].is_string());
    EXPECT_TRUE(p["detail"].is_string());
    if (!pointer.empty() || status == 400) {
      EXPECT_EQ(p["pointer"], pointer) << r->body;
    }
    return p;
  }
  static TestServer* server_;
};
TestServer* Errors::server_ = nullptr;

const std::string kGood = R"("robot":"planar2r","q":[0,0],"qd":[0,0],"qdd":[0,0])";

TEST_F(Errors, MalformedJson) {
  // A decoding error names the value it was reading ("/q": the array cut short).
  const json p = Problem("/inverse-dynamics", "{\"robot\": \"planar2r\", \"q\": [0, 0", 400, "/q");
  EXPECT_NE(p["detail"].get<std::string>().find("malformed JSON"), std::string::npos);
  Problem("/inverse-dynamics", "", 400, "");
  Problem("/inverse-dynamics", "{" + kGood + "} trailing", 400, "");
  Problem("/inverse-dynamics", "[1,2]", 400, "");
}

TEST_F(Errors, WrongTypes) {
  Problem("/inverse-dynamics", R"({"robot":"planar2r","q":"zero","qd":[0,0],"qdd":[0,0]})", 400, "/q");
  Problem("/inverse-dynamics", R"({"robot":"planar2r","q":[0,"x"],"qd":[0,0],"qdd":[0,0]})", 400, "/q/1");
  Problem("/inverse-dynamics", R"({"robot":7,"q":[0,0],"qd":[0,0],"qdd":[0,0]})", 400, "/robot");
  Problem("/inverse-dynamics", "{" + kGood + R"(,"explain":"yes"})", 400, "/explain");
}

TEST_F(Errors, WrongVectorLengthsNameTheField) {
  const json p = Problem("/inverse-dynamics", R"({"robot":"planar2r","q":[0,0,0],"qd":[0,0],"qdd":[0,0]})", 400, "/q");
  EXPECT_EQ(p["detail"], "q has 3 entries, the robot has 2 joints");
  Problem("/inverse-dynamics", R"({"robot":"planar2r","q":[0,0],"qd":[0],"qdd":[0,0]})", 400, "/qd");
  Problem("/inverse-dynamics", "{" + kGood + R"(,"f_tip":[1,2,3]})", 400, "/f_tip");
  Problem("/inverse-dynamics", "{" + kGood + R"(,"gravity":[0,0]})", 400, "/gravity");
}

TEST_F(Errors, NonFiniteNumbers) {
  // JSON has no NaN/Infinity literals, and 1e999 is not a finite double.
  Problem("/inverse-dynamics", R"({"robot":"planar2r","q":[NaN,0],"qd":[0,0],"qdd":[0,0]})", 400, "/q/0");
  Problem("/inverse-dynamics", R"({"robot":"planar2r","q":[1e999,0],"qd":[0,0],"qdd":[0,0]})", 400, "/q/0");
  // CBOR can carry a NaN: it is caught at the field.
  json body = {{"robot", "planar2r"}, {"q", {0, 0}}, {"qd", {0, 0}}, {"qdd", {std::nan(""), 0}}};
  const auto cbor = json::to_cbor(body);
  Problem("/inverse-dynamics", std::string(cbor.begin(), cbor.end()), 400, "/qdd/0", "application/cbor");
}

TEST_F(Errors, UnknownRobotAndFrame) {
  Problem("/inverse-dynamics", R"({"robot":"nope","q":[0,0],"qd":[0,0],"qdd":[0,0]})", 404, "/robot");
  Problem("/inverse-dynamics", "{" + kGood + R"(,"tip_frame":"nope"})", 400, "/tip_frame");
  Problem("/forward-kinematics", R"({"robot":"planar2r","q":[0,0],"frame":"nope"})", 400, "/frame");
  Problem("/inverse-dynamics", R"({"robot":{"urdf":"<robot"},"q":[0,0],"qd":[0,0],"qdd":[0,0]})", 400, "/robot/urdf");
}

TEST_F(Errors, UnknownFieldsAreRejected) {
  const json p = Problem("/inverse-dynamics", "{" + kGood + R"(,"qdd_typo":[0,0]})", 400, "/qdd_typo");
  EXPECT_NE(p["detail"].get<std::string>().find("unknown field"), std::string::npos);
  Problem("/inverse-dynamics", R"({"robot":"planar2r","states":[{"q":[0,0],"qd":[0,0],"qdd":[0,0],"x":1}]})", 400,
          "/states/0/x");
  Problem("/inverse-dynamics", R"({"robot":"planar2r","q":[0,0],"qd":[0,0]})", 400, "/qdd");  // missing
}

TEST_F(Errors, BatchEntriesNameTheirIndex) {
  std::string states;
  for (int i = 0; i < 5; ++i) states += std::string(i ? "," : "") + R"({"q":[0,0],"qd":[0,0],"qdd":[0,0]})";
  states += R"(,{"q":[0,0,1],"qd":[0,0],"qdd":[0,0]})";
  Problem("/inverse-dynamics", R"({"robot":"planar2r","states":[)" + states + "]}", 400, "/states/5/q");
  Problem("/inverse-dynamics", R"({"robot":"planar2r","states":[{"q":[0,0],"qd":[0,0],"qdd":[0,0]}],"q":[0,0]})", 400,
          "/q");
}

TEST_F(Errors, LimitsAreEnforced) {
  std::string states;
  for (int i = 0; i < 101; ++i) states += std::string(i ? "," : "") + R"({"q":[0,0],"qd":[0,0],"qdd":[0,0]})";
  const json p = Problem("/inverse-dynamics", R"({"robot":"planar2r","states":[)" + states + "]}", 400, "/states");
  EXPECT_EQ(p["limit"]["name"], "max-batch");
  // Body over --max-body-bytes: 413 before the body is read.
  Problem("/inverse-dynamics", std::string(2 << 20, ' '), 413, "");
}

TEST_F(Errors, RoutesAndMethods) {
  auto c = server_->Client();
  auto r = c.Get("/no/such/route");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 404);
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/problem+json");
  r = c.Get("/inverse-dynamics");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 405);
  EXPECT_EQ(r->get_header_value("Allow"), "POST");
  Problem("/inverse-dynamics", "<xml/>", 415, "", "application/xml");
}

}  // namespace
}  // namespace chaindyn::api::test
