// --api-key and --cors-origin: off by default; when set, every route but /healthz needs
// the key, and CORS headers name exactly the configured origin.
#include <gtest/gtest.h>

#include <fstream>

#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

const char* kBody = R"({"robot":"planar2r","q":[0,0],"qd":[0,0],"qdd":[0,0]})";

TEST(Auth, OffByDefaultAndNoCorsHeaders) {
  TestServer s(TestServer::MakeOptions(TestRobotsDir(), TempDir("data-auth")));
  auto r = s.Client().Post("/inverse-dynamics", kBody, "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_FALSE(r->has_header("Access-Control-Allow-Origin"));
}

TEST(Auth, ApiKeyRequiredEverywhereButHealthz) {
  Options o;
  o.api_key = "s3cret-key";
  Options full = TestServer::MakeOptions(TestRobotsDir(), TempDir("data-auth"));
  full.api_key = o.api_key;
  full.cors_origin = o.cors_origin;
  TestServer s(full);
  auto c = s.Client();
  auto none = c.Post("/inverse-dynamics", kBody, "application/json");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 401);
  EXPECT_EQ(none->get_header_value("Content-Type"), "application/problem+json");
  EXPECT_NE(none->get_header_value("WWW-Authenticate").find("Bearer"), std::string::npos);
  EXPECT_EQ(c.Get("/robots")->status, 401);
  EXPECT_EQ(c.Get("/metrics")->status, 401);
  EXPECT_EQ(c.Get("/healthz")->status, 200);  // probes need no key

  auto wrong = c.Post("/inverse-dynamics", {{"Authorization", "Bearer s3cret-kez"}}, kBody, "application/json");
  EXPECT_EQ(wrong->status, 401);
  auto prefix = c.Post("/inverse-dynamics", {{"X-API-Key", "s3cret"}}, kBody, "application/json");
  EXPECT_EQ(prefix->status, 401);
  auto longer = c.Post("/inverse-dynamics", {{"X-API-Key", "s3cret-key!"}}, kBody, "application/json");
  EXPECT_EQ(longer->status, 401);

  auto bearer = c.Post("/inverse-dynamics", {{"Authorization", "Bearer s3cret-key"}}, kBody, "application/json");
  EXPECT_EQ(bearer->status, 200) << bearer->body;
  auto header = c.Post("/inverse-dynamics", {{"X-API-Key", "s3cret-key"}}, kBody, "application/json");
  EXPECT_EQ(header->status, 200) << header->body;
}

TEST(Auth, CorsOnlyForTheConfiguredOrigin) {
  Options o;
  o.cors_origin = "https://app.example";
  Options full = TestServer::MakeOptions(TestRobotsDir(), TempDir("data-auth"));
  full.api_key = o.api_key;
  full.cors_origin = o.cors_origin;
  TestServer s(full);
  auto c = s.Client();
  auto r = c.Post("/inverse-dynamics", {{"Origin", "https://app.example"}}, kBody, "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Access-Control-Allow-Origin"), "https://app.example");
  httplib::Headers pre = {{"Origin", "https://app.example"}, {"Access-Control-Request-Method", "POST"}};
  auto p = c.Options("/inverse-dynamics", pre);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->status, 204);
  EXPECT_NE(p->get_header_value("Access-Control-Allow-Methods").find("POST"), std::string::npos);
  EXPECT_NE(p->get_header_value("Access-Control-Allow-Headers").find("Content-Type"), std::string::npos);
}

// Two credentials in one request must both be valid and name one key (the
// bad-input rows auth-wrong-header-valid-bearer, auth-valid-header-wrong-bearer with one key).
TEST(Auth, TwoCredentialsMustNameOneValidKey) {
  const auto dir = TempDir("data-auth");
  std::ofstream(dir / "keys.txt") << "alice-key-0001 alice\nbob-key-00002 bob\n";
  Options o = TestServer::MakeOptions(TestRobotsDir(), dir / "data");
  o.api_keys_file = dir / "keys.txt";
  TestServer s(o);
  auto c = s.Client();
  auto two = c.Post("/inverse-dynamics", {{"X-API-Key", "alice-key-0001"}, {"Authorization", "Bearer bob-key-00002"}},
                    kBody, "application/json");
  ASSERT_TRUE(two);
  EXPECT_EQ(two->status, 401);
  EXPECT_NE(two->body.find("two different keys"), std::string::npos) << two->body;
  auto same = c.Post("/inverse-dynamics", {{"X-API-Key", "bob-key-00002"}, {"Authorization", "Bearer bob-key-00002"}},
                     kBody, "application/json");
  EXPECT_EQ(same->status, 200) << same->body;
  // (a NUL inside a key: httplib's client cuts the header there, so the raw-socket bad-input
  // rows auth-key-nul and auth-bearer-nul send it)
  // Basic credentials are no credential: the valid X-API-Key beside them decides
  auto basic = c.Post("/inverse-dynamics", {{"X-API-Key", "bob-key-00002"}, {"Authorization", "Basic Ym9iOng="}}, kBody,
                      "application/json");
  EXPECT_EQ(basic->status, 200) << basic->body;
}

}  // namespace
}  // namespace chaindyn::api::test
