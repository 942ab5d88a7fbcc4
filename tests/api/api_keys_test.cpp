// api/http/api_keys: the --api-keys file (one key per line, an optional name, '#' comments), its
// errors by line number (a bad file refuses start-up), and requests attributed to the name.
#include "api/http/api_keys.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <set>

#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    ParseApiKeys(text, "keys.txt");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(ApiKeys, OneKeyPerLineWithAnOptionalNameAndComments) {
  const auto keys = ParseApiKeys(
      "# team keys\n"
      "alpha-key-0001   alice\n"
      "\n"
      "  beta-key-0002\tBob the builder  \r\n"
      "gamma-key-0003\n"
      "delta-key-0004 alice\n",
      "keys.txt");
  ASSERT_EQ(keys.size(), 4u);
  EXPECT_EQ(keys[0].key, "alpha-key-0001");
  EXPECT_EQ(keys[0].name, "alice");
  EXPECT_EQ(keys[1].key, "beta-key-0002");
  EXPECT_EQ(keys[1].name, "Bob the builder");
  EXPECT_EQ(keys[2].name, DefaultKeyName("gamma-key-0003"));
  EXPECT_EQ(keys[2].name.size(), 4u + 16u);
  EXPECT_EQ(keys[2].name.find("gamma"), std::string::npos);  // the key is never its name
  EXPECT_NE(DefaultKeyName("gamma-key-0003"), DefaultKeyName("gamma-key-0004"));
  EXPECT_EQ(keys[3].name, "alice");  // two keys may share a name (and a share)

  EXPECT_EQ(MatchApiKey(keys, "beta-key-0002"), "Bob the builder");
  EXPECT_EQ(MatchApiKey(keys, "delta-key-0004"), "alice");
  EXPECT_FALSE(MatchApiKey(keys, "beta-key-000"));
  EXPECT_FALSE(MatchApiKey(keys, "beta-key-00022"));
  EXPECT_FALSE(MatchApiKey(keys, ""));
}

TEST(ApiKeys, ABadFileNamesTheLine) {
  EXPECT_EQ(ErrorOf("alpha-key-0001 a\nalpha-key-0001 b\n"), "keys.txt: line 2: this key is also on an earlier line");
  EXPECT_EQ(ErrorOf("# c\nshort\n"), "keys.txt: line 2: the key has 5 characters; at least 8 are needed");
  EXPECT_EQ(ErrorOf("alpha-key-0001\nbeta-key\x01-0002\n"),
            "keys.txt: line 2: a control or non-ASCII byte (keys and names are printable ASCII)");
  EXPECT_EQ(ErrorOf(std::string("alpha-key-0001 al\0ce\n", 21)),
            "keys.txt: line 1: a control or non-ASCII byte (keys and names are printable ASCII)");
  EXPECT_EQ(ErrorOf("# only comments\n\n"), "keys.txt: no keys (one key per line, optionally a name after it)");
  EXPECT_EQ(ErrorOf("alpha-key-0001 " + std::string(129, 'n')), "keys.txt: line 1: the name has more than 128 characters");
}

TEST(ApiKeys, ABadFileRefusesStartUpAndAGoodOneAuthenticates) {
  const auto dir = TempDir("api-keys");
  std::ofstream(dir / "bad.txt") << "alpha-key-0001 alice\n\nx\n";
  Options bad = TestServer::MakeOptions(TestRobotsDir(), dir / "data");
  bad.api_keys_file = dir / "bad.txt";
  try {
    Service s(bad);
    ADD_FAILURE() << "the server started";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "--api-keys " + (dir / "bad.txt").string() +
                                         ": line 3: the key has 1 characters; at least 8 are needed");
  }
  Options missing = bad;
  missing.api_keys_file = dir / "none.txt";
  EXPECT_THROW(Service s(missing), std::runtime_error);

  std::ofstream(dir / "keys.txt") << "alpha-key-0001 alice\nbeta-key-0002\n";
  Options o = TestServer::MakeOptions(TestRobotsDir(), dir / "data");
  o.api_keys_file = dir / "keys.txt";
  o.api_key = "single-key-0003";
  TestServer s(o);
  auto c = s.Client();
  const char* body = R"({"robot":"planar2r","q":[0,0],"qd":[0,0],"qdd":[0,0]})";
  EXPECT_EQ(c.Post("/inverse-dynamics", body, "application/json")->status, 401);
  for (const char* key : {"alpha-key-0001", "beta-key-0002", "single-key-0003"})
    EXPECT_EQ(c.Post("/inverse-dynamics", {{"X-API-Key", key}}, body, "application/json")->status, 200) << key;
  EXPECT_EQ(c.Post("/inverse-dynamics", {{"Authorization", "Bearer beta-key-0002"}}, body, "application/json")->status,
            200);
  EXPECT_EQ(c.Post("/inverse-dynamics", {{"X-API-Key", "gamma-key-0004"}}, body, "application/json")->status, 401);
}

// With keys, results, jobs and uploaded robots belong to their key's name: Bob neither lists,
// reads, draws nor deletes Alice's (404, as for an unknown id); the admin key name sees all.
TEST(ApiKeys, ResultsJobsAndRobotsBelongToTheirKey) {
  const auto dir = TempDir("api-keys-owner");
  std::ofstream(dir / "keys.txt") << "alice-key-0001 alice\nbob-key-00002 bob\nroot-key-0003 ops\n";
  Options o = TestServer::MakeOptions(TestRobotsDir(), dir / "data");
  o.api_keys_file = dir / "keys.txt";
  o.admin_key_name = "ops";
  TestServer s(o);
  auto c = s.Client();
  const httplib::Headers alice{{"X-API-Key", "alice-key-0001"}}, bob{{"X-API-Key", "bob-key-00002"}},
      ops{{"X-API-Key", "root-key-0003"}};
  auto sim =
      c.Post("/simulate", alice, R"({"robot":"planar2r","q0":[0.1,0.2],"dt":0.01,"steps":10})", "application/json");
  ASSERT_TRUE(sim && sim->status == 200) << (sim ? sim->body : "no answer");
  const std::string id = nlohmann::json::parse(sim->body).at("id").get<std::string>();
  auto job = c.Post("/simulate", alice, R"({"robot":"planar2r","q0":[0.1,0.2],"dt":0.01,"steps":10,"async":true})",
                    "application/json");
  ASSERT_TRUE(job && job->status == 202) << (job ? job->body : "no answer");
  const std::string job_id = nlohmann::json::parse(job->body).at("id").get<std::string>();
  auto listed = [&](const httplib::Headers& who) {
    std::set<std::string> ids;
    const nlohmann::json all = nlohmann::json::parse(c.Get("/simulations", who)->body);
    for (const auto& l : all.at("simulations")) ids.insert(l.at("id").get<std::string>());
    return ids;
  };
  EXPECT_TRUE(listed(alice).count(id) && listed(alice).count(job_id));
  EXPECT_TRUE(listed(bob).empty());
  EXPECT_TRUE(listed(ops).count(id) && listed(ops).count(job_id));
  for (const std::string& path : {"/simulations/" + id, "/simulations/" + job_id, "/simulations/" + id + "/plot.svg",
                                  "/simulations/" + id + "/frames/0.png", "/simulations/" + id + "?fields=t"}) {
    EXPECT_EQ(c.Get(path, bob)->status, 404) << path;
    EXPECT_EQ(c.Get(path, ops)->status, 200) << path;
    EXPECT_EQ(c.Get(path, alice)->status, 200) << path;
  }
  EXPECT_EQ(c.Delete("/simulations/" + id, bob)->status, 404);
  EXPECT_EQ(c.Delete("/simulations/" + job_id, bob)->status, 404);
  EXPECT_EQ(c.Get("/simulations/" + id, alice)->status, 200);  // untouched by Bob's DELETE
  EXPECT_EQ(c.Delete("/simulations/" + id, ops)->status, 204);
  EXPECT_EQ(c.Delete("/simulations/" + job_id, alice)->status, 204);
  // An uploaded robot: everyone may use it, only its owner (or the admin) deletes it.
  ASSERT_EQ(c.Post("/robots?name=alices_arm", alice, Planar2R("alices_arm"), "application/xml")->status, 201);
  EXPECT_EQ(c.Delete("/robots/alices_arm", bob)->status, 404);
  EXPECT_EQ(c.Get("/robots/alices_arm", bob)->status, 200);
  EXPECT_EQ(c.Delete("/robots/planar2r", bob)->status, 409);  // bundled
  EXPECT_EQ(c.Delete("/robots/alices_arm", alice)->status, 204);
}

}  // namespace
}  // namespace chaindyn::api::test
