// The poll() front of GatedServer (api/http/gate.cpp): idle, slowloris and keep-alive connections
// hold no worker; header deadlines, per-address caps, pipelining, stop with hostile clients.
#include "api/http/gate.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

// A raw TCP connection to 127.0.0.1:port (source address `from`, receive buffer `rcvbuf` bytes
// if not 0), closed on destruction.
struct RawSocket {
  explicit RawSocket(int port, const char* from = "127.0.0.1", int rcvbuf = 0) {
    fd = ::socket(AF_INET, SOCK_STREAM, 0);
    if (rcvbuf > 0) ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    sockaddr_in src{};
    src.sin_family = AF_INET;
    ::inet_pton(AF_INET, from, &src.sin_addr);
    ::bind(fd, reinterpret_cast<sockaddr*>(&src), sizeof src);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port));
    ::inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    connected = ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  }
  ~RawSocket() { ::close(fd); }
  RawSocket(const RawSocket&) = delete;
  void Send(const std::string& s) const { [[maybe_unused]] auto n = ::send(fd, s.data(), s.size(), MSG_NOSIGNAL); }
  // Everything the server sends until it closes or `seconds` pass.
  std::string ReadAll(double seconds) const {
    std::string out;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now());
      pollfd p{fd, POLLIN, 0};
      if (left.count() <= 0 || ::poll(&p, 1, static_cast<int>(left.count())) <= 0) return out;
      char buf[4096];
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      if (n <= 0) return out;
      out.append(buf, static_cast<std::size_t>(n));
    }
  }
  int fd;
  bool connected = false;
};

Options FewWorkers(const char* tag, int threads) {
  Options o = TestServer::MakeOptions(TestRobotsDir(), TempDir(tag));
  o.threads = threads;
  return o;
}

// Waits up to `seconds` for the front to hold at least `n` connections; returns how many it holds.
std::size_t AwaitWaiting(GatedServer& server, std::size_t n, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (server.waiting() < n && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  return server.waiting();
}

// GET `path` on a fresh connection from 127.0.0.1; the seconds it took (a failure fails the test).
double TimedGet(const TestServer& server, const char* path) {
  auto probe = server.Client();
  probe.set_connection_timeout(2, 0);
  probe.set_read_timeout(2, 0);
  const auto t0 = std::chrono::steady_clock::now();
  auto r = probe.Get(path);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(r) << path << ": " << httplib::to_string(r.error());
  if (r) {
    EXPECT_EQ(r->status, 200) << path;
  }
  return took;
}

// /healthz and a small query answer within 1 s beside 200 idle and slowloris
// connections. Before the front, each of these connections held one of the 2 workers until its
// timeout. The hostile clients come from two other addresses (100 each, under the per-address
// cap of 128 waiting connections).
TEST(Gate, HealthzAnswersBesideIdleSlowlorisAndKeptAliveConnections) {
  Options o = FewWorkers("gate-idle", 2);
  o.limits.keep_alive_timeout_s = 60;  // the idle ones stay for the whole test, however slow the machine
  o.limits.header_timeout_s = 60;
  TestServer server(o);
  std::vector<std::unique_ptr<RawSocket>> hostile;
  for (const char* from : {"127.0.0.2", "127.0.0.3"}) {
    for (int i = 0; i < 50; ++i) hostile.push_back(std::make_unique<RawSocket>(server.port(), from));  // idle
    for (int i = 0; i < 50; ++i) {
      hostile.push_back(std::make_unique<RawSocket>(server.port(), from));
      hostile.back()->Send("GET /healthz HTTP/1.1\r\nHost: x\r\nX-Slow:");  // header never ends
    }
  }
  auto kept = server.Client();  // a keep-alive connection left open after its request
  kept.set_keep_alive(true);
  ASSERT_EQ(kept.Get("/healthz")->status, 200);
  for (const auto& s : hostile) ASSERT_TRUE(s->connected);
  // All of them (and the kept one) are in the front, none in a worker, when the probes run.
  ASSERT_GE(AwaitWaiting(server.server(), 201, 10), 201u);
  for (const char* path : {"/healthz", "/robots", "/healthz"}) EXPECT_LT(TimedGet(server, path), 1.0) << path;
  EXPECT_GE(server.server().waiting(), 201u);
  ASSERT_EQ(kept.Get("/healthz")->status, 200);  // the kept connection still works
}

// Slow readers hold a worker each (inside a write), but one address at most
// --max-client-workers of them: the other clients keep the rest.
TEST(Gate, HealthzAnswersBesideSlowReaders) {
  Options o = FewWorkers("gate-slowread", 4);
  o.limits.max_client_workers = 2;
  TestServer server(o);
  auto openapi = server.Client().Get("/openapi.json");
  ASSERT_TRUE(openapi);
  // 100 answers per connection (~8 MB) are more than the loopback socket buffers take (the
  // server's send buffer grows to net.ipv4.tcp_wmem's maximum, 4 MiB here), so each
  // connection's worker ends up blocked in a write.
  ASSERT_GT(openapi->body.size(), 65536u);
  std::string pipelined;
  for (int i = 0; i < 100; ++i) pipelined += "GET /openapi.json HTTP/1.1\r\nHost: x\r\n\r\n";
  std::vector<std::unique_ptr<RawSocket>> hostile;
  for (int i = 0; i < 20; ++i) {
    hostile.push_back(std::make_unique<RawSocket>(server.port(), "127.0.0.2", 4096));
    hostile.back()->Send(pipelined);  // never read
  }
  // The address's share of workers fills and stays full (blocked writes): busy() == 2 for
  // 0.5 s on end. Until the socket buffers are full, a connection goes back to the front
  // between its answers and busy() dips.
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  for (int steady = 0; steady < 50 && std::chrono::steady_clock::now() < end;) {
    steady = server.server().busy() == 2 ? steady + 1 : 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(server.server().busy(), 2u);
  for (const char* path : {"/healthz", "/robots", "/healthz"}) EXPECT_LT(TimedGet(server, path), 1.0) << path;
  EXPECT_GE(server.server().busy(), 2u);  // still held by the slow readers (the last probe may not have left)
}

// Slow request bodies (1 byte/s) hold a worker each, but one address at most a quarter of
// --threads by default, and each only until its progress deadline: /healthz and a small query
// of another address answer within 1 s beside 40 of them with 16 workers.
TEST(Gate, HealthzAnswersBesideFortySlowBodiesOfOneAddress) {
  Options o = FewWorkers("gate-slowbody", 16);
  ASSERT_EQ(o.limits.max_client_workers, 0u);  // the default: threads / 4
  EXPECT_EQ(WorkersPerAddress(o), 4u);
  TestServer server(o);
  std::vector<std::unique_ptr<RawSocket>> hostile;
  for (int i = 0; i < 40; ++i) {
    hostile.push_back(std::make_unique<RawSocket>(server.port(), "127.0.0.2"));
    hostile.back()->Send("POST /forward-kinematics HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                         "Content-Length: 100000\r\n\r\n{");
  }
  std::atomic<bool> stop{false};
  std::thread drip([&] {
    while (!stop) {
      for (const auto& h : hostile) h->Send(" ");
      std::this_thread::sleep_for(std::chrono::seconds(1));
    }
  });
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (server.server().busy() < 4 && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(server.server().busy(), 4u);  // the address's share, held by slow bodies
  for (const char* path : {"/healthz", "/robots", "/healthz"}) EXPECT_LT(TimedGet(server, path), 1.0) << path;
  stop = true;
  drip.join();
}

TEST(Gate, ASlowBodyIsCutWith408AtItsProgressDeadline) {
  Options o = FewWorkers("gate-bodycut", 2);
  o.limits.body_timeout_s = 1;
  o.limits.min_body_rate = 1000;
  TestServer server(o);
  RawSocket slow(server.port());
  slow.Send("POST /forward-kinematics HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
            "Content-Length: 100000\r\n\r\n{\"robot\":");
  // 10 bytes: due by 1 s + 10 / 1000 s; nothing more comes.
  const auto t0 = std::chrono::steady_clock::now();
  const std::string answer = slow.ReadAll(8);
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(answer.rfind("HTTP/1.1 408", 0), 0u) << answer;
  EXPECT_NE(answer.find("--min-body-rate"), std::string::npos) << answer;
  EXPECT_LT(waited, 4.0);  // cut at ~1 s and closed, not at the read timeout (10 s)
  // A body that keeps up the rate is read whole: 2,000 bytes at ~4,000 bytes/s.
  RawSocket steady(server.port());
  const std::string head = "{\"robot\":\"planar2r\",\"q\":[0,0]";
  const std::string body = head + std::string(1999 - head.size(), ' ') + "}";
  ASSERT_EQ(body.size(), 2000u);
  steady.Send("POST /forward-kinematics HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
              "Connection: close\r\nContent-Length: 2000\r\n\r\n");
  for (std::size_t at = 0; at < body.size(); at += 100) {
    steady.Send(body.substr(at, 100));
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  EXPECT_EQ(steady.ReadAll(5).rfind("HTTP/1.1 200", 0), 0u);
}

TEST(Gate, AnIncompleteHeaderIsCutOffAtTheHeaderDeadline) {
  Options o = FewWorkers("gate-deadline", 2);
  o.limits.header_timeout_s = 1;
  TestServer server(o);
  RawSocket slow(server.port());
  slow.Send("GET /healthz HTTP/1.1\r\n");
  const auto t0 = std::chrono::steady_clock::now();
  const std::string answer = slow.ReadAll(5);
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(answer.rfind("HTTP/1.1 408", 0), 0u) << answer;
  EXPECT_LT(waited, 4.0);  // closed at the deadline (1 s), not at the ReadAll limit (5 s)
}

TEST(Gate, AnAddressWithTooManyWaitingConnectionsGets429AndOthersAreServed) {
  Options o = FewWorkers("gate-cap", 2);
  o.limits.max_client_connections = 3;
  TestServer server(o);
  std::vector<std::unique_ptr<RawSocket>> idle;
  for (int i = 0; i < 3; ++i) idle.push_back(std::make_unique<RawSocket>(server.port()));
  for (int i = 0; i < 200 && server.server().waiting() < 3; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  RawSocket fourth(server.port());
  EXPECT_EQ(fourth.ReadAll(3).rfind("HTTP/1.1 429", 0), 0u);
  RawSocket other(server.port(), "127.0.0.2");  // another client is not affected
  other.Send("GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(other.ReadAll(3).rfind("HTTP/1.1 200", 0), 0u);
}

TEST(Gate, PipelinedRequestsOnOneConnectionAreAllAnswered) {
  TestServer server(FewWorkers("gate-pipe", 1));
  RawSocket s(server.port());
  s.Send("GET /healthz HTTP/1.1\r\nHost: x\r\n\r\nGET /nope HTTP/1.1\r\nHost: x\r\n\r\n"
         "GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  const std::string all = s.ReadAll(5);
  std::vector<std::string> statuses;
  for (std::size_t at = all.find("HTTP/1.1 "); at != std::string::npos; at = all.find("HTTP/1.1 ", at + 1))
    statuses.push_back(all.substr(at + 9, 3));
  EXPECT_EQ(statuses, (std::vector<std::string>{"200", "404", "200"})) << all;
}

// Responses are gathered before they are sent: a client that asks "Expect: 100-continue" still
// gets the interim answer before it sends the body (pending bytes go out before any read).
TEST(Gate, ExpectContinueIsAnsweredBeforeTheBodyIsSent) {
  TestServer server(FewWorkers("gate-continue", 2));
  RawSocket s(server.port());
  const std::string body = R"({"robot":"planar2r","q":[0.1,0.2],"qd":[0,0],"qdd":[0,0]})";
  s.Send("POST /inverse-dynamics HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
         "Expect: 100-continue\r\nConnection: close\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n");
  const std::string interim = s.ReadAll(1.0);
  EXPECT_EQ(interim.rfind("HTTP/1.1 100 Continue\r\n", 0), 0u) << interim;
  s.Send(body);
  const std::string answer = s.ReadAll(5);
  EXPECT_EQ(answer.rfind("HTTP/1.1 200 OK\r\n", 0), 0u) << answer.substr(0, 300);
  EXPECT_NE(answer.find("\"tau\""), std::string::npos);
}

// An answer many times the write batch and the client's receive buffer arrives whole: the
// gathered bytes go out in batches, waiting for room when the socket is full.
TEST(Gate, AnAnswerLargerThanTheSocketBuffersArrivesWhole) {
  TestServer server(FewWorkers("gate-large", 2));
  nlohmann::json states = nlohmann::json::array();
  for (int k = 0; k < 3000; ++k) states.push_back({{"q", {0.001 * k, -0.2}}, {"qd", {0.1, 0.2}}, {"qdd", {0.3, 0.4}}});
  const std::string body = nlohmann::json{{"robot", "planar2r"}, {"states", states}}.dump();
  RawSocket s(server.port(), "127.0.0.1", 4096);
  s.Send("POST /inverse-dynamics HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nConnection: close\r\n"
         "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body);
  const std::string answer = s.ReadAll(10);
  const std::size_t head_end = answer.find("\r\n\r\n");
  ASSERT_NE(head_end, std::string::npos) << answer.substr(0, 300);
  const std::size_t cl = answer.find("Content-Length: ");
  ASSERT_LT(cl, head_end);
  const std::size_t length = std::stoul(answer.substr(cl + 16));
  EXPECT_GT(length, 2 * 64 * 1024u);
  EXPECT_EQ(answer.size() - head_end - 4, length);
  const auto results = nlohmann::json::parse(answer.substr(head_end + 4))["results"];
  EXPECT_EQ(results.size(), 3000u);
}


std::string Post(const std::string& path, const std::string& body, const std::string& extra_headers = "") {
  return "POST " + path + " HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n" + extra_headers +
         "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
}

// Which requests the front answers itself: a single-state query and the health check, whole in
// its buffer; never a batch, an Expect: 100-continue, a chunked body, or another route.
TEST(Gate, TheFrontAnswersSmallWholeQueriesAndWorkersTheRest) {
  TestServer server(FewWorkers("gate-front", 2));
  GatedServer& gate = server.server();
  const std::string id = R"({"robot":"planar2r","q":[0.1,0.2],"qd":[0,0],"qdd":[0,0]})";
  auto answered = [&](const std::string& request, const char* status = "200") {
    const std::uint64_t before = gate.served_in_front();
    RawSocket s(server.port());
    s.Send(request);
    const std::string answer = s.ReadAll(5);
    EXPECT_EQ(answer.rfind(std::string("HTTP/1.1 ") + status, 0), 0u) << answer.substr(0, 300);
    return gate.served_in_front() - before;
  };
  EXPECT_EQ(answered(Post("/inverse-dynamics", id, "Connection: close\r\n")), 1u);
  EXPECT_EQ(answered("GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"), 1u);
  EXPECT_EQ(answered(Post("/forward-kinematics", R"({"robot":"planar2r","q":[0.1,0.2]})", "Connection: close\r\n")), 1u);
  const std::string batch = R"({"robot":"planar2r","states":[{"q":[0.1,0.2],"qd":[0,0],"qdd":[0,0]}]})";
  EXPECT_EQ(answered(Post("/inverse-dynamics", batch, "Connection: close\r\n")), 0u);
  EXPECT_EQ(answered("GET /robots HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"), 0u);
  std::string chunked = "POST /inverse-dynamics HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                        "Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n";
  char size[16];
  std::snprintf(size, sizeof size, "%zx\r\n", id.size());
  chunked += size + id + "\r\n0\r\n\r\n";
  EXPECT_EQ(answered(chunked, "411"), 0u);  // a worker's screening refuses chunked bodies
  // Three pipelined on one connection: all answered in order, by the front.
  const std::uint64_t before = gate.served_in_front();
  RawSocket s(server.port());
  s.Send(Post("/inverse-dynamics", id) + "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n" +
         Post("/inverse-dynamics", id, "Connection: close\r\n"));
  const std::string all = s.ReadAll(5);
  std::vector<std::size_t> starts;
  for (std::size_t at = all.find("HTTP/1.1 200 OK"); at != std::string::npos; at = all.find("HTTP/1.1 200 OK", at + 1))
    starts.push_back(at);
  ASSERT_EQ(starts.size(), 3u) << all;
  EXPECT_LT(all.find("\"tau\""), starts[1]);
  EXPECT_GT(all.find("\"status\":\"ok\""), starts[1]);
  EXPECT_GT(all.rfind("\"tau\""), starts[2]);
  EXPECT_EQ(gate.served_in_front() - before, 3u);
}

// The front never waits on the socket: answers the socket does not take at once (a 60-joint
// chain's mass matrix, ~70 KB a request, 100 pipelined: more than loopback's largest send
// buffer, 4 MiB, to a client with a 4 KiB receive buffer that reads only after a pause) are
// finished by a worker and arrive whole and in order, while the front answers another client.
TEST(Gate, AnswersTheFrontCannotSendAtOnceArriveWholeInOrderAndTheFrontGoesOn) {
  const std::filesystem::path robots = TempDir("gate-chain-robots");
  std::ofstream(robots / "chain60.urdf") << ChainUrdf(60);
  Options o = FewWorkers("gate-unsent", 2);
  o.robots_dir = robots;
  TestServer server(o);
  std::string q = "[";
  for (int i = 0; i < 60; ++i) q += (i ? ",0." : "0.") + std::to_string(i % 10);
  q += "]";
  constexpr int kRequests = 100;
  std::string requests;
  for (int r = 0; r < kRequests; ++r)
    requests += Post("/mass-matrix", R"({"robot":"chain60","q":)" + q + "}", r + 1 == kRequests ? "Connection: close\r\n" : "");
  RawSocket s(server.port(), "127.0.0.1", 4096);
  s.Send(requests);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  RawSocket other(server.port(), "127.0.0.2");
  other.Send("GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(other.ReadAll(3).rfind("HTTP/1.1 200", 0), 0u);
  const std::string all = s.ReadAll(30);
  std::size_t at = 0;
  std::string first;
  for (int r = 0; r < kRequests; ++r) {
    SCOPED_TRACE(r);
    ASSERT_EQ(all.compare(at, 15, "HTTP/1.1 200 OK"), 0) << all.substr(at, 200);
    const std::size_t head_end = all.find("\r\n\r\n", at);
    const std::size_t cl = all.find("Content-Length: ", at);
    ASSERT_LT(cl, head_end);
    const std::size_t length = std::stoul(all.substr(cl + 16));
    ASSERT_LE(head_end + 4 + length, all.size());
    const std::string body = all.substr(head_end + 4, length);
    if (r == 0) first = body;
    EXPECT_EQ(body, first);  // the same state every time
    at = head_end + 4 + length;
  }
  EXPECT_EQ(at, all.size());
  EXPECT_GT(all.size(), 5u << 20);
}

// A one-state query on a robot larger than --front-max-dof (a 500-joint chain's mass matrix:
// 250,000 numbers, ~5 MB of JSON, ~40 ms) goes to a worker from the first request of every
// address, decided from the robot before answering; a small robot's goes to the front.
TEST(Gate, ALargeRobotsQueryIsServedByAWorkerFromTheFirstRequest) {
  const std::filesystem::path robots = TempDir("gate-large-robots");
  std::ofstream(robots / "chain500.urdf") << ChainUrdf(500);
  std::ofstream(robots / "chain8.urdf") << ChainUrdf(8);
  Options o = FewWorkers("gate-large", 2);
  o.robots_dir = robots;
  o.limits.max_urdf_bytes = 4u << 20;
  TestServer server(o);
  GatedServer& gate = server.server();
  auto in_front = [&](const char* from, const std::string& robot, int n) {
    std::string q = "[";
    for (int i = 0; i < n; ++i) q += i ? ",0" : "0";
    const std::uint64_t before = gate.served_in_front();
    RawSocket s(server.port(), from);
    s.Send(Post("/mass-matrix", R"({"robot":")" + robot + R"(","q":)" + q + "]}", "Connection: close\r\n"));
    const std::string answer = s.ReadAll(20);
    EXPECT_EQ(answer.rfind("HTTP/1.1 200 OK\r\n", 0), 0u) << answer.substr(0, 300);
    return gate.served_in_front() - before;
  };
  for (const char* from : {"127.0.0.1", "127.0.0.4", "127.0.0.5"}) {
    EXPECT_EQ(in_front(from, "chain500", 500), 0u) << from;
    EXPECT_EQ(in_front(from, "chain8", 8), 1u) << from;
  }
}

// An address whose requests held the front too long twice (with --front-max-dof raised to let
// a 500-joint chain's mass matrix into the front) has its next requests served by workers;
// other addresses still by the front.
TEST(Gate, AnAddressWithASlowFrontRequestIsServedByWorkersForAWhile) {
  const std::filesystem::path robots = TempDir("gate-slow-robots");
  std::ofstream(robots / "chain500.urdf") << ChainUrdf(500);
  Options o = FewWorkers("gate-slow", 2);
  o.robots_dir = robots;
  o.limits.max_urdf_bytes = 4u << 20;
  o.limits.front_max_dof = 512;
  TestServer server(o);
  GatedServer& gate = server.server();
  std::string q = "[";
  for (int i = 0; i < 500; ++i) q += i ? ",0" : "0";
  q += "]";
  const std::string heavy = R"({"robot":"chain500","q":)" + q + "}";
  auto in_front = [&](const char* from, const std::string& body) {
    const std::uint64_t before = gate.served_in_front();
    RawSocket s(server.port(), from);
    s.Send(Post("/mass-matrix", body, "Connection: close\r\n"));
    const std::string answer = s.ReadAll(20);
    EXPECT_EQ(answer.rfind("HTTP/1.1 200 OK\r\n", 0), 0u) << answer.substr(0, 300);
    return gate.served_in_front() - before;
  };
  ASSERT_EQ(in_front("127.0.0.1", heavy), 1u);  // the first goes to the front, and is slow
  ASSERT_EQ(in_front("127.0.0.1", heavy), 1u);  // so is the second (one may be a preemption)
  EXPECT_EQ(in_front("127.0.0.1", heavy), 0u);  // the next of that address: a worker
  EXPECT_EQ(in_front("127.0.0.3", heavy), 1u);  // another address: the front
}

TEST(Gate, OneAddressKeepsAtMostItsShareOfWorkersBusy) {
  Options o = FewWorkers("gate-share", 4);
  o.limits.max_client_workers = 1;
  TestServer server(o);
  // A slow uploader holds its worker inside the body read (Content-Length promised, not sent).
  RawSocket uploader(server.port());
  uploader.Send("POST /fk HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{");
  RawSocket second(server.port());  // same address, a request for a worker: waits, unread
  second.Send("GET /robots HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(second.ReadAll(1), "");
  RawSocket other(server.port(), "127.0.0.2");
  other.Send("GET /robots HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(other.ReadAll(3).rfind("HTTP/1.1 200", 0), 0u);
  // The health check and a single-state query take no worker (the front answers them): the
  // address whose share is in use still gets them.
  RawSocket health(server.port());
  health.Send("GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(health.ReadAll(3).rfind("HTTP/1.1 200", 0), 0u);
  const std::string fk = R"({"robot":"planar_2r","q":[0.1,0.2]})";
  RawSocket query(server.port());
  query.Send("POST /forward-kinematics HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nConnection: close\r\n"
             "Content-Length: " + std::to_string(fk.size()) + "\r\n\r\n" + fk);
  EXPECT_EQ(query.ReadAll(3).rfind("HTTP/1.1 200", 0), 0u);
}

TEST(Gate, StopEndsPromptlyWithSlowlorisClientsOpen) {
  auto server = std::make_unique<TestServer>(FewWorkers("gate-stop", 2));
  std::vector<std::unique_ptr<RawSocket>> slow;
  for (int i = 0; i < 5; ++i) {
    slow.push_back(std::make_unique<RawSocket>(server->port()));
    slow.back()->Send("GET /healthz HTTP/1.1\r\n");
  }
  for (int i = 0; i < 200 && server->server().waiting() < 5; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const auto t0 = std::chrono::steady_clock::now();
  server.reset();  // stop(): accepting ends, waiting connections close, the pool drains
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(took, 3.0);  // the header deadline (10 s) and the read timeout (10 s) are not waited for
  for (const auto& s : slow) EXPECT_EQ(s->ReadAll(1), "");  // closed
}

TEST(Gate, LogFieldEscapesEveryByteThatCouldForgeALine) {
  EXPECT_EQ(LogField("/robots/ur5"), "/robots/ur5");
  EXPECT_EQ(LogField("/robots/x\n2026-01-01T00:00:00Z 1.2.3.4 DELETE /robots/ur5 204"),
            "/robots/x\\x0a2026-01-01T00:00:00Z\\x201.2.3.4\\x20DELETE\\x20/robots/ur5\\x20204");
  EXPECT_EQ(LogField("a\x1b[31mb\r\\"), "a\\x1b[31mb\\x0d\\x5c");
  EXPECT_EQ(LogField(std::string("n\0l\x7f\xc3\xa9", 6)), "n\\x00l\\x7f\\xc3\\xa9");
  EXPECT_EQ(LogField(""), "-");
}

}  // namespace
}  // namespace chaindyn::api::test
