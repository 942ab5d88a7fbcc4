// GET /simulations/{id} from the stored answer (api/endpoints/results.cpp): the bytes
// streamed from answer.json.gz are those the answer writer makes from the trajectory, gzip'd
// for a client that accepts it (Content-Encoding, Vary) and inflated for one that does not;
// ?fields= and the other formats keep the written path; a client that goes away mid-stream
// leaves the server serving.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <fstream>

#include "api/wire/gzip.hpp"
#include "api/storage/store.hpp"
#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

json Swing(int steps) {
  return {{"robot", "planar2r"}, {"q0", {0.8, -0.4}}, {"qd0", {0.0, 0.5}}, {"dt", 1e-3}, {"steps", steps},
          {"integrator", "rk4"}, {"gravity", {0, -9.81, 0}}};
}

struct Stored {
  std::string id, post_body;
};

Stored Simulate(TestServer& s, int steps) {
  auto c = s.Client();
  c.set_decompress(false);
  auto r = c.Post("/simulate", {{"Accept-Encoding", "identity"}}, Swing(steps).dump(), "application/json");
  EXPECT_TRUE(r);
  if (!r) return {};
  EXPECT_EQ(r->status, 200) << r->body.substr(0, 300);
  return {json::parse(r->body)["id"].get<std::string>(), r->body};
}

httplib::Result Get(TestServer& s, const std::string& path, const std::string& accept_encoding) {
  auto c = s.Client();
  c.set_decompress(false);
  return c.Get(path.c_str(), {{"Accept-Encoding", accept_encoding}});
}

TEST(StoredAnswer, StreamedBytesEqualTheWrittenAnswerGzipdOrNot) {
  const fs::path data = TempDir("data-answer");
  std::string id, streamed, gzipped, post_body;
  {
    TestServer s(TestRobotsDir(), data);
    const Stored st = Simulate(s, 3000);
    id = st.id;
    post_body = st.post_body;
    ASSERT_TRUE(fs::exists(data / "simulations" / id / "answer.json.gz"));

    auto plain = Get(s, "/simulations/" + id, "identity");
    ASSERT_TRUE(plain);
    EXPECT_EQ(plain->status, 200);
    EXPECT_FALSE(plain->has_header("Content-Encoding"));
    EXPECT_EQ(plain->get_header_value("Vary"), "Accept-Encoding");
    EXPECT_EQ(plain->get_header_value("Content-Type"), "application/json");
    streamed = plain->body;

    auto gz = Get(s, "/simulations/" + id, "br;q=0.5, gzip");
    ASSERT_TRUE(gz);
    EXPECT_EQ(gz->status, 200);
    EXPECT_EQ(gz->get_header_value_count("Content-Encoding"), 1u);
    EXPECT_EQ(gz->get_header_value("Content-Encoding"), "gzip");
    EXPECT_EQ(gz->get_header_value("Vary"), "Accept-Encoding");
    gzipped = gz->body;
    EXPECT_LT(gzipped.size(), streamed.size() / 2);
    EXPECT_EQ(Gunzip(gzipped, 1u << 30), streamed);  // the gzip round trip

    // gzip;q=0 is a refusal of gzip
    auto refused = Get(s, "/simulations/" + id, "gzip;q=0");
    ASSERT_TRUE(refused);
    EXPECT_FALSE(refused->has_header("Content-Encoding"));
    EXPECT_EQ(refused->body, streamed);
  }
  EXPECT_EQ(streamed, post_body);  // POST /simulate answers the stored bytes

  // The written answer: the same result without its stored answer is written from
  // trajectory.bin and meta.json by the answer writer, the path every GET took before.
  fs::remove(data / "simulations" / id / "answer.json.gz");
  TestServer s(TestRobotsDir(), data);
  auto written = Get(s, "/simulations/" + id, "identity");
  ASSERT_TRUE(written);
  EXPECT_EQ(written->status, 200);
  EXPECT_EQ(written->body, streamed);  // byte for byte
  const json doc = json::parse(streamed);
  EXPECT_EQ(doc["t"].size(), 3001u);
  EXPECT_EQ(doc["q"][0], json({0.8, -0.4}));
}

TEST(StoredAnswer, FieldsAndOtherFormatsAreWrittenAsBefore) {
  TestServer s(TestRobotsDir(), TempDir("data-answer"));
  const Stored st = Simulate(s, 200);
  const json whole = json::parse(st.post_body);

  auto some = Get(s, "/simulations/" + st.id + "?fields=t,q", "identity");
  ASSERT_TRUE(some);
  EXPECT_EQ(some->status, 200);
  const json f = json::parse(some->body);
  EXPECT_EQ(f["t"], whole["t"]);
  EXPECT_EQ(f["q"], whole["q"]);
  EXPECT_FALSE(f.contains("tau"));

  auto c = s.Client();
  auto cbor = c.Get(("/simulations/" + st.id).c_str(), {{"Accept", "application/cbor"}});
  ASSERT_TRUE(cbor);
  EXPECT_EQ(cbor->status, 200);
  EXPECT_EQ(cbor->get_header_value("Content-Type"), "application/cbor");
  const json decoded = json::from_cbor(cbor->body);
  EXPECT_EQ(decoded["q"], whole["q"]);
  EXPECT_EQ(decoded["created_at"], whole["created_at"]);

  // expired or deleted: the stored answer is not served
  auto del = c.Delete(("/simulations/" + st.id).c_str());
  ASSERT_TRUE(del);
  EXPECT_EQ(del->status, 204);
  EXPECT_EQ(Get(s, "/simulations/" + st.id, "gzip")->status, 404);
}

TEST(StoredAnswer, OverTheResponseCapIs413WithTheExactSize) {
  const fs::path data = TempDir("data-answer");
  std::string id;
  std::uint64_t gz_size = 0;
  {
    TestServer s(TestRobotsDir(), data);
    id = Simulate(s, 2000).id;
    gz_size = fs::file_size(data / "simulations" / id / "answer.json.gz");
  }
  Limits l;
  l.max_response_bytes = gz_size + 1;  // the gzip'd answer fits, the JSON does not
  TestServer s(TestRobotsDir(), data, l);
  EXPECT_EQ(Get(s, "/simulations/" + id, "gzip")->status, 200);
  auto big = Get(s, "/simulations/" + id, "identity");
  ASSERT_TRUE(big);
  EXPECT_EQ(big->status, 413);
  EXPECT_NE(big->body.find("response-too-large"), std::string::npos) << big->body;
}

// Sends a GET, reads `keep` bytes of the answer and closes the socket.
void ReadSomeAndHangUp(int port, const std::string& path, std::size_t keep) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  int small = 4096;  // a small receive buffer: the server is mid-answer when we leave
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  const std::string rq = "GET " + path + " HTTP/1.1\r\nHost: x\r\nAccept-Encoding: identity\r\n\r\n";
  ASSERT_EQ(::send(fd, rq.data(), rq.size(), 0), static_cast<ssize_t>(rq.size()));
  std::size_t got = 0;
  char buf[4096];
  while (got < keep) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  EXPECT_GE(got, keep);
  ::close(fd);
}

TEST(StoredAnswer, AClientThatHangsUpMidStreamLeavesTheServerServing) {
  TestServer s(TestRobotsDir(), TempDir("data-answer"));
  const Stored st = Simulate(s, 100000);  // ~20 MB of JSON
  ASSERT_GT(st.post_body.size(), 10u << 20);
  for (int i = 0; i < 3; ++i) ReadSomeAndHangUp(s.port(), "/simulations/" + st.id, 64 * 1024);
  // the workers come back (the provider stops at the first failed write)
  for (int i = 0; i < 500 && s.server().busy() > 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(s.server().busy(), 0u);
  EXPECT_EQ(s.Client().Get("/healthz")->status, 200);
  auto whole = Get(s, "/simulations/" + st.id, "identity");
  ASSERT_TRUE(whole);
  EXPECT_EQ(whole->body, st.post_body);
}

// A server with two API keys (alice, bob) and a small share of the result store per client.
Options SharedOptions(const fs::path& dir, std::uint64_t share) {
  std::ofstream(dir / "keys.txt") << "alice-key-0001 alice\nbob-key-00002 bob\n";
  Options o = TestServer::MakeOptions(TestRobotsDir(), dir / "data");
  o.api_keys_file = dir / "keys.txt";
  o.limits.max_client_result_bytes = share;
  return o;
}

httplib::Result SimulateAs(TestServer& s, const char* key, int steps) {
  return s.Client().Post("/simulate", {{"X-API-Key", key}}, Swing(steps).dump(), "application/json");
}

// Issue 14, item 6: client A fills its share of the result store; it gets 507 with its own
// numbers, client B still simulates; the attribution survives a restart; a DELETE frees room.
TEST(ClientShare, AClientOverItsShareOfResultsIs507AndTheOthersAreServed) {
  const fs::path dir = TempDir("share");
  std::uint64_t one = 0;
  {  // the bytes one result takes, as the store counts them
    TestServer probe(SharedOptions(dir, 0));
    auto r = SimulateAs(probe, "alice-key-0001", 500);
    ASSERT_EQ(r->status, 200);
    one = probe.service().store().OwnerBytes("key:alice");
    ASSERT_GT(one, 0u);
    probe.service().store().Delete(json::parse(r->body)["id"]);
  }
  const std::uint64_t share = 3 * one + one / 2;  // room for 3
  std::vector<std::string> alice;
  std::uint64_t used = 0;
  {
    TestServer s(SharedOptions(dir, share));
    for (int i = 0; i < 3; ++i) {
      auto r = SimulateAs(s, "alice-key-0001", 500);
      ASSERT_EQ(r->status, 200) << r->body.substr(0, 300);
      alice.push_back(json::parse(r->body)["id"]);
    }
    used = s.service().store().OwnerBytes("key:alice");
    EXPECT_NEAR(double(used), 3.0 * double(one), 0.01 * double(one));  // equal runs; their stamps differ
    auto full = SimulateAs(s, "alice-key-0001", 500);
    ASSERT_EQ(full->status, 507);
    const json p = json::parse(full->body);
    EXPECT_EQ(p["type"], "urn:chaindyn:problem:client-storage-full");
    EXPECT_EQ(p["client"], "key:alice");
    EXPECT_EQ(p["used"], used);
    EXPECT_NEAR(p["asked"].get<double>(), double(one), 0.01 * double(one));
    EXPECT_EQ(p["cap"], share);
    EXPECT_EQ(p["limit"]["name"], "max-client-result-bytes");
    EXPECT_NE(p["detail"].get<std::string>().find("client key:alice holds " + std::to_string(used)),
              std::string::npos) << p;
    EXPECT_FALSE(full->has_header("Retry-After"));
    // an async job is queued while the share has room left (half a result), and fails when its
    // result does not fit
    json job = Swing(500);
    job["async"] = true;
    auto queued = s.Client().Post("/simulate", {{"X-API-Key", "alice-key-0001"}}, job.dump(), "application/json");
    ASSERT_EQ(queued->status, 202);
    const std::string url = json::parse(queued->body)["url"];
    json state;
    for (int i = 0; i < 500; ++i) {
      state = json::parse(s.Client().Get(url.c_str(), {{"X-API-Key", "alice-key-0001"}})->body);
      if (state["status"] != "queued" && state["status"] != "running") break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    EXPECT_EQ(state["status"], "failed");
    EXPECT_NE(state.value("reason", "").find("--max-client-result-bytes"), std::string::npos) << state;
    // bob is served
    auto b = SimulateAs(s, "bob-key-00002", 500);
    EXPECT_EQ(b->status, 200) << b->body.substr(0, 300);
  }
  // After a restart the store counts alice's results from their meta.json.
  TestServer s(SharedOptions(dir, share));
  EXPECT_EQ(s.service().store().OwnerBytes("key:alice"), used);
  EXPECT_EQ(SimulateAs(s, "alice-key-0001", 500)->status, 507);
  EXPECT_EQ(SimulateAs(s, "bob-key-00002", 500)->status, 200);
  for (const auto& id : alice)
    EXPECT_EQ(s.Client().Delete(("/simulations/" + id).c_str(), {{"X-API-Key", "alice-key-0001"}})->status, 204);
  EXPECT_EQ(SimulateAs(s, "alice-key-0001", 500)->status, 200);
}

// Without keys a client is its address.
TEST(ClientShare, WithoutKeysTheClientIsItsAddress) {
  Limits l;
  l.max_client_result_bytes = 1000;  // less than any result
  TestServer s(TestRobotsDir(), TempDir("share"), l);
  auto r = s.Client().Post("/simulate", Swing(100).dump(), "application/json");
  ASSERT_EQ(r->status, 507);
  const json p = json::parse(r->body);
  EXPECT_EQ(p["client"], "addr:127.0.0.1");
  EXPECT_EQ(p["used"], 0);
  EXPECT_EQ(p["cap"], 1000);
}

// The access log counts a streamed answer's bytes (it has no body string, only a length).
TEST(StoredAnswer, TheAccessLogCountsTheStreamedBytes) {
  const fs::path dir = TempDir("answer-log");
  std::string id, body;
  {
    Options o = TestServer::MakeOptions(TestRobotsDir(), dir / "data");
    o.access_log = (dir / "access.log").string();
    TestServer s(o);
    id = Simulate(s, 300).id;
    auto r = Get(s, "/simulations/" + id, "gzip");
    ASSERT_EQ(r->status, 200);
    body = r->body;
  }
  std::ifstream in(dir / "access.log");
  std::string line, last;
  while (std::getline(in, line)) last = line;
  EXPECT_NE(last.find(" GET /simulations/" + id + " 200 " + std::to_string(body.size()) + " "), std::string::npos)
      << last;
}

}  // namespace
}  // namespace chaindyn::api::test
