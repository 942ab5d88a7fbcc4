// Result retention through HTTP: created_at / expires_at in the answer, everything of a
// result fetchable until expires_at, 410 afterwards; a full store answers 507 with
// Retry-After and keeps what it holds; the store's gauges in /metrics.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "api/storage/store.hpp"
#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

using nlohmann::json;

json Swing(int steps) {
  return {{"robot", "planar2r"}, {"q0", {0.8, -0.4}}, {"qd0", {0.0, 0.5}}, {"dt", 1e-3}, {"steps", steps},
          {"integrator", "rk4"}, {"gravity", {0, -9.81, 0}}};
}

std::int64_t ParseRfc3339(const std::string& s) {
  std::tm tm{};
  EXPECT_TRUE(strptime(s.c_str(), "%Y-%m-%dT%H:%M:%SZ", &tm)) << s;
  return static_cast<std::int64_t>(timegm(&tm));
}

TEST(Retention, ResultIsFetchableUntilItsExpiryThenGone) {
  Limits l;
  l.result_ttl_s = 2;
  l.max_frames = 10;
  const auto data = TempDir("data-ttl");
  TestServer server(TestRobotsDir(), data, l);
  auto c = server.Client();
  auto r = c.Post("/simulate", Swing(100).dump(), "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  const json sim = json::parse(r->body);
  const std::string id = sim.at("id");
  const std::int64_t created = ParseRfc3339(sim.at("created_at"));
  const std::int64_t expires = ParseRfc3339(sim.at("expires_at"));
  EXPECT_EQ(expires - created, 2);
  const std::string base = "/simulations/" + id;
  for (const std::string& path : {base, base + "/frames/0.png", base + "/plot.svg", base + "/view"}) {
    auto g = c.Get(path);
    ASSERT_TRUE(g);
    EXPECT_EQ(g->status, 200) << path << ": " << g->body.substr(0, 300);
  }
  EXPECT_EQ(json::parse(c.Get(base)->body).at("expires_at"), sim.at("expires_at"));

  // Wait until the wall clock has passed expires_at.
  while (std::chrono::system_clock::now() < std::chrono::system_clock::time_point(std::chrono::seconds(expires)))
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  for (const std::string& path : {base, base + "/frames/0.png", base + "/plot.svg"}) {
    auto g = c.Get(path);
    ASSERT_TRUE(g);
    // 410 until the sweeper (every second at this TTL) deleted it, 404 afterwards.
    EXPECT_TRUE(g->status == 410 || g->status == 404) << path << ": " << g->status;
    EXPECT_EQ(g->get_header_value("Content-Type"), "application/problem+json");
    if (g->status == 410) {
      EXPECT_NE(g->body.find("expired at " + sim.at("expires_at").get<std::string>()), std::string::npos) << g->body;
    }
  }
  // The sweeper deletes it from disk within a few of its periods (1 s at this TTL); it drops
  // the index entry first, then the folder, then counts it.
  const auto folder = data / "simulations" / id;
  for (int i = 0; i < 200 && (server.service().store().usage().expired_total == 0 || std::filesystem::exists(folder)); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(std::filesystem::exists(folder));
  EXPECT_EQ(server.service().store().usage().results, 0u);
  auto m = c.Get("/metrics");
  ASSERT_TRUE(m);
  EXPECT_NE(m->body.find("chaindyn_results_stored 0\n"), std::string::npos);
  EXPECT_NE(m->body.find("chaindyn_results_expired_total 1\n"), std::string::npos) << m->body.substr(m->body.size() - 600);
}

TEST(Retention, FullStoreAnswers507AndKeepsWhatItHolds) {
  Limits l;
  l.result_ttl_s = 3600;
  TestServer probe(TestRobotsDir(), TempDir("data-probe"), l);
  auto pc = probe.Client();
  ASSERT_EQ(pc.Post("/simulate", Swing(400).dump(), "application/json")->status, 200);
  const std::uint64_t one = probe.service().store().usage().bytes;
  ASSERT_GT(one, 400u * 10 * 8);

  l.max_result_bytes = one + one / 2;  // room for one
  TestServer server(TestRobotsDir(), TempDir("data-full"), l);
  auto c = server.Client();
  auto first = c.Post("/simulate", Swing(400).dump(), "application/json");
  ASSERT_EQ(first->status, 200);
  const std::string id = json::parse(first->body).at("id");
  auto second = c.Post("/simulate", Swing(400).dump(), "application/json");
  ASSERT_TRUE(second);
  EXPECT_EQ(second->status, 507);
  EXPECT_EQ(second->get_header_value("Content-Type"), "application/problem+json");
  const json p = json::parse(second->body);
  EXPECT_EQ(p.at("type"), "urn:chaindyn:problem:storage-full");
  EXPECT_NE(p.at("detail").get<std::string>().find("--max-result-bytes"), std::string::npos);
  const int retry = std::stoi(second->get_header_value("Retry-After"));
  EXPECT_GT(retry, 3500);
  EXPECT_LE(retry, 3600);
  auto g = c.Get("/simulations/" + id);
  ASSERT_TRUE(g);
  EXPECT_EQ(g->status, 200);
  EXPECT_EQ(server.service().store().usage().results, 1u);
  // Small queries are not affected by a full store.
  auto h = c.Get("/healthz");
  EXPECT_EQ(h->status, 200);
}

}  // namespace
}  // namespace chaindyn::api::test
