// The route table (api/route.hpp, api/endpoints/*.cpp): every route carries its summary,
// example and OpenAPI fragment, and GET / and /openapi.json list exactly the table's routes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <string>

#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

using nlohmann::json;

std::string Label(const Route& r) { return std::string(r.method) + " " + r.path; }

TEST(RouteTable, EveryRouteHasSummaryExampleAndSchemaOnce) {
  std::set<std::string> seen;
  const Limits limits;
  for (const Route& r : Routes()) {
    EXPECT_TRUE(seen.insert(Label(r)).second) << "twice: " << Label(r);
    ASSERT_NE(r.handler, nullptr) << Label(r);
    EXPECT_GT(std::string(r.summary).size(), 5u) << Label(r);
    const std::string example = r.example;
    EXPECT_NE(example.find("BASE"), std::string::npos) << Label(r) << ": the example names the server as BASE";
    ASSERT_NE(r.operation, nullptr) << Label(r);
    const json op = r.operation(limits);
    ASSERT_TRUE(op.contains("responses")) << Label(r);
    bool success = false;
    for (auto it = op["responses"].begin(); it != op["responses"].end(); ++it)
      success = success || it.key()[0] == '2';
    EXPECT_TRUE(success) << Label(r) << " documents no 2xx answer";
    if (std::string(r.method) == "POST") {
      EXPECT_TRUE(op.contains("requestBody")) << Label(r);
    }
  }
  std::size_t in_families = 0;
  for (const EndpointFamily& f : Families()) in_families += f.routes().size();
  EXPECT_EQ(in_families, Routes().size());
}

// The gate's front thread matches a request to these rows by method and exact path
// (api/http/gate.cpp, CheapRoute): a row with path parameters would never match. Its rows are
// the single-state queries and the health check, never a body that is stored or drawn.
TEST(RouteTable, FrontAnswersOnlyRoutesWithoutPathParameters) {
  std::set<std::string> front;
  for (const Route& r : Routes())
    if (r.front_may_answer) {
      front.insert(Label(r));
      EXPECT_EQ(std::string(r.path).find('{'), std::string::npos) << Label(r);
    }
  EXPECT_TRUE(front.count("GET /healthz"));
  EXPECT_TRUE(front.count("POST /inverse-dynamics"));
  for (const char* never : {"POST /simulate", "POST /render", "POST /robots", "POST /inverse-kinematics"})
    EXPECT_FALSE(front.count(never)) << never;
}

// fuzz/fuzz_api_request.cpp reads the route from an input's first line, "<method> <path
// template>", and skips an input that names none: a renamed route must take its seeds along.
TEST(RouteTable, EveryFuzzSeedNamesARoute) {
  std::set<std::string> routes;
  for (const Route& r : Routes()) routes.insert(Label(r));
  const std::filesystem::path dir = std::filesystem::path(CHAINDYN_SOURCE_DIR) / "fuzz/corpus/fuzz_api_request";
  std::size_t seeds = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    std::ifstream in(e.path(), std::ios::binary);
    std::string line;
    ASSERT_TRUE(std::getline(in, line)) << e.path();
    EXPECT_TRUE(routes.count(line)) << e.path().filename() << " names \"" << line << "\", no route";
    char flags;
    EXPECT_TRUE(in.get(flags)) << e.path().filename() << ": no Content-Type/Accept byte after the route";
    ++seeds;
  }
  EXPECT_GT(seeds, 0u);
}

class RouteListing : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { server_ = new TestServer(TestRobotsDir(), TempDir("data-routes"), Limits{}); }
  static void TearDownTestSuite() { delete server_; }
  static TestServer* server_;
};
TestServer* RouteListing::server_ = nullptr;

TEST_F(RouteListing, IndexAndOpenApiListExactlyTheTable) {
  std::set<std::string> table;
  for (const Route& r : Routes()) table.insert(Label(r));

  auto c = server_->Client();
  auto index = c.Get("/", {{"Host", "example.test:1234"}});
  ASSERT_TRUE(index);
  ASSERT_EQ(index->status, 200);
  std::set<std::string> listed;
  const std::regex row("<tr><td><code>([A-Z]+) ([^<]+)</code>");
  for (auto it = std::sregex_iterator(index->body.begin(), index->body.end(), row); it != std::sregex_iterator(); ++it)
    listed.insert((*it)[1].str() + " " + (*it)[2].str());
  EXPECT_EQ(listed, table);
  EXPECT_EQ(index->body.find("BASE"), std::string::npos);
  EXPECT_NE(index->body.find("curl http://example.test:1234/healthz"), std::string::npos);

  auto doc = c.Get("/openapi.json");
  ASSERT_TRUE(doc);
  const json d = json::parse(doc->body);
  std::set<std::string> documented;
  for (auto p = d["paths"].begin(); p != d["paths"].end(); ++p)
    for (auto m = p.value().begin(); m != p.value().end(); ++m) {
      std::string method = m.key();
      for (auto& ch : method) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
      documented.insert(method + " " + p.key());
    }
  EXPECT_EQ(documented, table);
  // Every $ref resolves to a component schema some family defines.
  const std::string text = doc->body;
  const std::regex ref("#/components/schemas/([A-Za-z]+)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), ref); it != std::sregex_iterator(); ++it)
    EXPECT_TRUE(d["components"]["schemas"].contains((*it)[1].str())) << (*it)[1].str();
}

// A Host header that contains the placeholder itself is substituted once, not forever.
TEST_F(RouteListing, IndexWithAHostNamedLikeThePlaceholder) {
  auto index = server_->Client().Get("/", {{"Host", "BASE"}});
  ASSERT_TRUE(index);
  EXPECT_EQ(index->status, 200);
  EXPECT_NE(index->body.find("curl http://BASE/healthz"), std::string::npos);
}

}  // namespace
}  // namespace chaindyn::api::test
