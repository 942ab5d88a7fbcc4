// The service as a whole: the book's example over HTTP, the route table against the OpenAPI
// document, metrics, content negotiation, concurrency, slow clients.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <netinet/in.h>
#include <arpa/inet.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

#include "api/storage/store.hpp"
#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

using nlohmann::json;

class ServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    Limits l;
    l.read_timeout_s = 1;
    server_ = new TestServer(TestRobotsDir(), TempDir("data-service"), l);
  }
  static void TearDownTestSuite() { delete server_; }
  static TestServer* server_;
};
TestServer* ServiceTest::server_ = nullptr;

TEST_F(ServiceTest, BookExampleThroughInverseDynamics) {
  // Modern Robotics, InverseDynamics example (code library): the UR5's first three links.
  if (!server_->service().robots().Find("mr_example")) GTEST_SKIP() << "robots/mr_example not bundled";
  // The book's state as the book writes it: robots/mr_example keeps S1 = (1,0,1, 0,1,0) as written.
  const json body = {{"robot", "mr_example"},  {"q", {0.1, 0.1, 0.1}},  {"qd", {0.1, 0.2, 0.3}},
                     {"qdd", {2, 1.5, 1}}, {"gravity", {0, 0, -9.8}}, {"f_tip", {1, 1, 1, 1, 1, 1}}};
  auto r = server_->Client().Post("/inverse-dynamics", body.dump(), "application/json");
  ASSERT_EQ(r->status, 200) << r->body;
  const json tau = json::parse(r->body)["tau"];
  const double expect[3] = {74.69616155, -33.06766016, -3.23057314};
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(tau[i].get<double>(), expect[i], 1e-8);
}

TEST_F(ServiceTest, EveryRouteIsInTheOpenApiDocumentAndViceVersa) {
  auto r = server_->Client().Get("/openapi.json");
  ASSERT_EQ(r->status, 200);
  const json doc = json::parse(r->body);
  EXPECT_EQ(doc["openapi"].get<std::string>().substr(0, 3), "3.1");
  std::set<std::string> in_doc, in_table;
  for (auto p = doc["paths"].begin(); p != doc["paths"].end(); ++p)
    for (auto m = p.value().begin(); m != p.value().end(); ++m) {
      std::string method = m.key();
      for (auto& ch : method) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
      in_doc.insert(method + " " + p.key());
      EXPECT_TRUE(m.value().contains("responses")) << p.key();
      EXPECT_TRUE(m.value().contains("summary")) << p.key();
    }
  for (const Route& route : Routes()) in_table.insert(std::string(route.method) + " " + route.path);
  EXPECT_EQ(in_doc, in_table);
  // And every route answers something other than 404 "no route" (parameters filled in).
  auto c = server_->Client();
  for (const Route& route : Routes()) {
    std::string path = route.path;
    for (auto [from, to] : {std::pair{"{name}", "planar2r"}, std::pair{"{id}", "0123456789abcdef0123456789abcdef"},
                            std::pair{"{k}", "0"}})
      if (auto at = path.find(from); at != std::string::npos) path.replace(at, std::string(from).size(), to);
    httplib::Result res = std::string(route.method) == "GET"    ? c.Get(path)
                          : std::string(route.method) == "POST" ? c.Post(path, "{}", "application/json")
                                                                : c.Delete(path + "_absent");
    ASSERT_TRUE(res) << path;
    if (res->status == 404) {
      EXPECT_EQ(res->body.find("no route"), std::string::npos) << route.path;
    }
  }
}

TEST_F(ServiceTest, IndexHealthAndMetrics) {
  auto c = server_->Client();
  auto index = c.Get("/");
  ASSERT_EQ(index->status, 200);
  for (const Route& r : Routes()) EXPECT_NE(index->body.find(r.path), std::string::npos) << r.path;
  EXPECT_NE(index->body.find("curl "), std::string::npos);
  auto h = c.Get("/healthz");
  EXPECT_EQ(json::parse(h->body)["status"], "ok");
  auto ok = c.Post("/inverse-dynamics", R"({"robot":"planar2r","q":[0,0],"qd":[0,0],"qdd":[0,0]})", "application/json");
  ASSERT_TRUE(ok) << httplib::to_string(ok.error());
  EXPECT_EQ(ok->status, 200) << ok->body;
  auto bad = c.Post("/inverse-dynamics", R"({"robot":"planar2r"})", "application/json");
  ASSERT_TRUE(bad) << httplib::to_string(bad.error());
  EXPECT_EQ(bad->status, 400) << bad->body;
  // A request is counted by the access logger, which httplib calls after the response has been
  // written: the client can see the answer before the count, and its next request (a new
  // connection: this client does not keep connections alive) may be served and counted by
  // another worker first. Wait (bounded) for both lines.
  const auto counted = [](const httplib::Result& m) {
    return m->body.find(R"(status="400")") != std::string::npos &&
           m->body.find(R"(route="/inverse-dynamics",method="POST",status="200")") != std::string::npos;
  };
  httplib::Result m = c.Get("/metrics");
  for (int k = 0; k < 200 && m && !counted(m); ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    m = c.Get("/metrics");
  }
  ASSERT_TRUE(m);
  ASSERT_EQ(m->status, 200);
  EXPECT_NE(m->body.find(R"(chaindyn_http_requests_total{route="/inverse-dynamics",method="POST",status="200"})"),
            std::string::npos);
  EXPECT_NE(m->body.find(R"(chaindyn_http_requests_total{route="/inverse-dynamics",method="POST",status="400"})"),
            std::string::npos);
  EXPECT_NE(m->body.find("chaindyn_http_request_duration_seconds_bucket{route=\"/inverse-dynamics\""),
            std::string::npos);
  EXPECT_NE(m->body.find("chaindyn_simulations_total"), std::string::npos);
  EXPECT_NE(m->body.find("chaindyn_frames_rendered_total"), std::string::npos);
}

TEST_F(ServiceTest, CborAndMsgpackInAndOut) {
  const json body = {{"robot", "planar2r"},
                     {"states", {{{"q", {0.1, 0.2}}, {"qd", {0.3, 0.4}}, {"qdd", {0.5, 0.6}}},
                                 {{"q", {-0.1, 0.7}}, {"qd", {0.0, 1.4}}, {"qdd", {2.5, 0.1}}}}}};
  auto c = server_->Client();
  auto js = c.Post("/inverse-dynamics", body.dump(), "application/json");
  ASSERT_EQ(js->status, 200);
  const json expect = json::parse(js->body);
  const auto cb = json::to_cbor(body);
  httplib::Headers h = {{"Accept", "application/cbor"}};
  auto r = c.Post("/inverse-dynamics", h, std::string(cb.begin(), cb.end()), "application/cbor");
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/cbor");
  EXPECT_EQ(json::from_cbor(r->body), expect);
  const auto mp = json::to_msgpack(body);
  httplib::Headers hm = {{"Accept", "application/msgpack"}};
  auto m = c.Post("/inverse-dynamics", hm, std::string(mp.begin(), mp.end()), "application/msgpack");
  ASSERT_EQ(m->status, 200);
  EXPECT_EQ(json::from_msgpack(m->body), expect);
  httplib::Headers bad = {{"Accept", "text/csv"}};
  // Unknown Accept: answered in JSON (the default), not refused.
  auto j2 = c.Post("/inverse-dynamics", bad, body.dump(), "application/json");
  EXPECT_EQ(j2->status, 200);
}

TEST_F(ServiceTest, ConcurrentClientsGetTheirOwnAnswers) {
  std::atomic<int> wrong{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t)
    threads.emplace_back([&, t] {
      auto c = server_->Client();
      for (int k = 0; k < 40; ++k) {
        const double a = 0.01 * (t * 100 + k);
        const json body = {{"robot", "planar2r"}, {"q", {a, -a}}, {"qd", {0, 0}}, {"qdd", {0, 0}},
                           {"gravity", {0, 0, 0}}};
        auto r = c.Post("/forward-kinematics", json({{"robot", "planar2r"}, {"q", {a, 0.0}}}).dump(), "application/json");
        if (!r || r->status != 200) {
          ++wrong;
          continue;
        }
        const double x = json::parse(r->body)["transform"][0][3].get<double>();
        if (std::abs(x - (kL1 + kL2) * std::cos(a)) > 1e-9) ++wrong;
        auto id = c.Post("/inverse-dynamics", body.dump(), "application/json");
        if (!id || id->status != 200 || json::parse(id->body)["tau"] != json({0.0, 0.0})) ++wrong;
      }
    });
  for (auto& th : threads) th.join();
  EXPECT_EQ(wrong.load(), 0);
}

TEST_F(ServiceTest, SlowClientIsCutOffAndOthersAreServed) {
  // A client that sends half a request and stalls: the server closes it after the read
  // timeout (1 s here) while serving everyone else.
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(server_->port()));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  const std::string partial = "POST /inverse-dynamics HTTP/1.1\r\nHost: x\r\nContent-Length: 100\r\n\r\n{\"ro";
  ASSERT_EQ(::send(fd, partial.data(), partial.size(), 0), static_cast<ssize_t>(partial.size()));
  EXPECT_EQ(server_->Client().Get("/healthz")->status, 200);
  timeval tv{20, 0};  // generous upper bound: the cut-off itself is what is tested
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  char buf[4096];
  ssize_t got;
  std::string answer;
  while ((got = ::recv(fd, buf, sizeof buf, 0)) > 0) answer.append(buf, static_cast<std::size_t>(got));
  EXPECT_EQ(got, 0) << "the server did not close the stalled connection";
  ::close(fd);
}

// A percent-decoded path with a line feed, a carriage return or an ESC byte cannot forge a
// line of the access log or reach the terminal that shows it: one request, one line.
TEST(ServiceLog, ControlBytesInThePathNeverSplitOrColourTheAccessLog) {
  const auto dir = TempDir("data-log");
  Options o = TestServer::MakeOptions(TestRobotsDir(), dir);
  o.access_log = (dir / "access.log").string();
  {
    TestServer server(o);
    auto c = server.Client();
    ASSERT_TRUE(c.Get("/robots/x%0a2026-01-01T00:00:00Z%20127.0.0.1%20DELETE%20/robots/ur5%20204"));
    ASSERT_TRUE(c.Get("/robots/%1b[31mred%0d"));
    ASSERT_TRUE(c.Get("/healthz"));
  }
  std::ifstream in(dir / "access.log");
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_NE(lines[0].find(" GET /robots/x\\x0a2026-01-01T00:00:00Z\\x20127.0.0.1\\x20DELETE\\x20/robots/ur5\\x20204 404 "),
            std::string::npos) << lines[0];
  EXPECT_NE(lines[1].find(" GET /robots/\\x1b[31mred\\x0d 404 "), std::string::npos) << lines[1];
  for (const auto& l : lines) {
    std::istringstream fields(l);
    std::vector<std::string> f;
    for (std::string w; fields >> w;) f.push_back(w);
    EXPECT_EQ(f.size(), 7u) << l;  // time address method path status bytes duration
    for (const char ch : l) EXPECT_FALSE(static_cast<unsigned char>(ch) < 0x20) << l;
  }
}

// Issue 14, item 2: an answer whose size is known before computing it (batch states x the first
// state's bytes, vectorised batches states x dof, simulation records x dof) is refused over
// --max-response-bytes with 413, naming the estimate and the cap; smaller ones are answered.
TEST(ServiceLimits, AnAnswerOverMaxResponseBytesIsRefusedBeforeComputing) {
  Limits l;
  l.max_response_bytes = 20000;
  TestServer server(TestRobotsDir(), TempDir("data-response"), l);
  auto c = server.Client();
  auto states = [](int count, const char* fields) {
    std::string s = "[";
    for (int i = 0; i < count; ++i) s += std::string(i ? "," : "") + "{" + fields + "}";
    return s + "]";
  };
  auto post = [&](const char* path, const std::string& body) {
    return c.Post(path, body, "application/json");
  };
  auto expect_413 = [](const httplib::Result& r, const char* estimate_at_least) {
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 413) << r->body;
    const json p = json::parse(r->body);
    EXPECT_EQ(p["type"], "urn:chaindyn:problem:response-too-large");
    EXPECT_EQ(p["limit"]["name"], "max-response-bytes") << p.dump();
    EXPECT_EQ(p["limit"]["value"], 20000) << p.dump();
    const std::string d = p["detail"];
    EXPECT_NE(d.find("more than --max-response-bytes 20000"), std::string::npos) << d;
    const auto at = d.find("about ");
    ASSERT_NE(at, std::string::npos) << d;
    EXPECT_GE(std::stod(d.substr(at + 6)), std::stod(estimate_at_least)) << d;
  };
  const char* mm = "\"q\":[0.1,0.2]";
  // /mass-matrix (the vectorised batch): 1000 states x 2 x 2 numbers x 25 bytes = 100,000
  EXPECT_EQ(post("/mass-matrix", "{\"robot\":\"planar2r\",\"states\":" + states(20, mm) + "}")->status, 200);
  expect_413(post("/mass-matrix", "{\"robot\":\"planar2r\",\"states\":" + states(1000, mm) + "}"), "20000");
  // /inverse-dynamics (the vectorised batch): 1000 states x 2 joints x 25 bytes = 50,000
  const char* id = "\"q\":[0.1,0.2],\"qd\":[0,0],\"qdd\":[0,0]";
  EXPECT_EQ(post("/inverse-dynamics", "{\"robot\":\"planar2r\",\"states\":" + states(100, id) + "}")->status, 200);
  expect_413(post("/inverse-dynamics", "{\"robot\":\"planar2r\",\"states\":" + states(1000, id) + "}"), "50000");
  // /simulate: 1001 records x (2 + 4 x 2) numbers x 25 bytes = 250,250; nothing is stored
  const std::string sim = "{\"robot\":\"planar2r\",\"q0\":[0,0],\"dt\":0.001,\"steps\":";
  expect_413(post("/simulate", sim + "1000}"), "250250");
  EXPECT_EQ(server.service().store().usage().results, 0u);
  // A stored result (a job) over the cap: the whole of it is 413, ?fields= of it is answered.
  auto job = post("/simulate", sim + "1000,\"async\":true}");
  ASSERT_EQ(job->status, 202) << job->body;
  const std::string url = json::parse(job->body)["url"];
  for (int i = 0; i < 500 && json::parse(c.Get(url)->body).contains("progress"); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  // its size is known exactly: the stored answer's, gzip'd when the client accepts gzip
  const std::string sim_id = url.substr(url.rfind('/') + 1);
  const std::optional<StoredAnswer> stored = server.service().store().Answer(sim_id);
  ASSERT_TRUE(stored);
  for (const char* coding : {"identity", "gzip"}) {
    const std::uint64_t size = std::string(coding) == "gzip" ? stored->gzip_bytes : stored->bytes;
    auto r = c.Get(url.c_str(), {{"Accept-Encoding", coding}});
    ASSERT_EQ(r->status, size > 20000 ? 413 : 200) << coding << " " << r->body.substr(0, 300);
    if (r->status == 200) continue;  // the gzip'd answer of this run fits
    const json p = json::parse(r->body);
    EXPECT_EQ(p["type"], "urn:chaindyn:problem:response-too-large");
    EXPECT_EQ(p["limit"]["value"], 20000);
    EXPECT_NE(p["detail"].get<std::string>().find(" is " + std::to_string(size) + " bytes"), std::string::npos) << p;
  }
  auto some = c.Get(url + "?fields=t");
  ASSERT_EQ(some->status, 200) << some->body;
  EXPECT_EQ(json::parse(some->body)["t"].size(), 1001u);
  EXPECT_EQ(post("/simulate", sim + "10}")->status, 200);
}

// HEAD on every GET route answers as GET would (status, Content-Type, Content-Length), without
// the body: the route table is walked, so a new GET route is covered too.
TEST(ServiceHead, EveryGetRouteAnswersHeadAsGetWithoutTheBody) {
  TestServer server(TestRobotsDir(), TempDir("head"));
  auto c = server.Client();
  auto sim = c.Post("/simulate", R"({"robot":"planar2r","q0":[0.1,0.2],"dt":0.01,"steps":10})", "application/json");
  ASSERT_TRUE(sim);
  ASSERT_EQ(sim->status, 200);
  const std::string id = Json(sim)["id"];
  int checked = 0;
  for (const Route& r : Routes()) {
    if (std::string(r.method) != "GET") continue;
    std::string path = r.path;
    for (const auto& [from, to] : {std::pair<std::string, std::string>{"{name}", "planar2r"}, {"{id}", id}, {"{k}", "0"}})
      for (std::size_t at; (at = path.find(from)) != std::string::npos;) path.replace(at, from.size(), to);
    ASSERT_EQ(path.find('{'), std::string::npos) << r.path;
    for (const std::string& p : {path, path + "-missing"}) {
      auto get = c.Get(p.c_str());
      auto head = c.Head(p.c_str());
      ASSERT_TRUE(get && head) << p;
      EXPECT_EQ(head->status, get->status) << p;
      EXPECT_EQ(head->get_header_value("Content-Type"), get->get_header_value("Content-Type")) << p;
      // The length of a 2xx answer (a problem document names the method; /metrics changes).
      if (get->status < 300 && p != "/metrics") {
        EXPECT_EQ(head->get_header_value("Content-Length"), std::to_string(get->body.size())) << p;
      }
      EXPECT_TRUE(head->body.empty()) << p;
    }
    ++checked;
  }
  EXPECT_GE(checked, 12);
}

}  // namespace
}  // namespace chaindyn::api::test
