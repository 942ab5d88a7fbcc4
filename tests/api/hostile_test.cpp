// Hostile clients against the real server over raw sockets: requests hidden in bodies that the
// HTTP library answers early (416, 414, 400) or that a route leaves unread (a GET's body), Range
// amplification, the log of early answers, a port already in use, and an early 413 that must
// reach a client still sending (lingering close). docs/bad-input.md ("Hostile clients") lists
// what each attack now gets.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <thread>

#include "api/wire/gzip.hpp"
#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

int Connect(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  timeval tv{20, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

bool SendAll(int fd, const std::string& data) {
  std::size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t k = ::send(fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
    if (k <= 0) return false;
    sent += static_cast<std::size_t>(k);
  }
  return true;
}

// What the server sends until it closes the connection, or until `quiet_ms` pass without a
// byte (then `closed` is false: the connection was kept open).
struct Received {
  std::string bytes;
  bool closed = false;
  bool reset = false;
};
Received ReadUntilClose(int fd, int quiet_ms = 1500) {
  Received r;
  char buf[65536];
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, quiet_ms) <= 0) return r;
    const ssize_t k = ::recv(fd, buf, sizeof buf, 0);
    if (k == 0) {
      r.closed = true;
      return r;
    }
    if (k < 0) {
      r.closed = true;
      r.reset = errno == ECONNRESET;
      return r;
    }
    r.bytes.append(buf, static_cast<std::size_t>(k));
  }
}

std::size_t Count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

int StatusOf(const std::string& answer) {
  return answer.rfind("HTTP/1.1 ", 0) == 0 ? std::atoi(answer.c_str() + 9) : 0;
}

// The request a body hides: were it parsed, the connection would carry a second answer (a 404
// naming SMUGGLED).
const std::string kHidden = "GET /robots/SMUGGLED HTTP/1.1\r\nHost: x\r\n\r\n";

// Sends `request` on one connection and reads everything: exactly one answer, with
// `want_status`, "Connection: close", and then the connection closes; the hidden request never
// runs.
void ExpectOneAnswerThenClose(int port, const std::string& request, int want_status) {
  const int fd = Connect(port);
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(SendAll(fd, request));
  const Received r = ReadUntilClose(fd);
  ::close(fd);
  EXPECT_EQ(StatusOf(r.bytes), want_status) << r.bytes.substr(0, 400);
  EXPECT_EQ(Count(r.bytes, "HTTP/1.1 "), 1u) << "a second answer: the body was parsed as a request\n" << r.bytes;
  EXPECT_EQ(r.bytes.find("SMUGGLED"), std::string::npos) << r.bytes;
  EXPECT_NE(r.bytes.find("Connection: close"), std::string::npos) << r.bytes.substr(0, 400);
  EXPECT_TRUE(r.closed) << "the connection stayed open after an answer that left bytes unread";
}

std::string Post(const std::string& path, const std::string& extra_headers, const std::string& body) {
  return "POST " + path + " HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n" + extra_headers +
         "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
}

class Hostile : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { server_ = new TestServer(TestRobotsDir(), TempDir("data-hostile")); }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  static TestServer* server_;
};
TestServer* Hostile::server_ = nullptr;

// httplib answers an unparsable Range with 416 before any handler runs, its body unread.
TEST_F(Hostile, EarlyRange416ClosesBeforeTheBodyIsParsed) {
  ExpectOneAnswerThenClose(server_->port(), Post("/inverse-dynamics", "Range: bytes=x\r\n", kHidden), 416);
}

// The same with a keep-alive client that pipelines a request of its own after the hidden one:
// neither the hidden request nor the client's next one is answered on this connection.
TEST_F(Hostile, EarlyRange416WithAPipelinedRequestBehind) {
  ExpectOneAnswerThenClose(
      server_->port(), Post("/mass-matrix", "Range: bytes=x\r\n", kHidden) + "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n",
      416);
}

// A request line over httplib's 8 KiB: 414 before any handler, the body unread.
TEST_F(Hostile, EarlyUriTooLong414Closes) {
  ExpectOneAnswerThenClose(server_->port(), Post("/inverse-dynamics?x=" + std::string(9000, 'a'), "", kHidden), 414);
}

// A request line httplib cannot parse (HTTP/1.2): its own 400, the body unread.
TEST_F(Hostile, EarlyMalformedRequestLine400Closes) {
  std::string request = Post("/inverse-dynamics", "", kHidden);
  request.replace(request.find("HTTP/1.1"), 8, "HTTP/1.2");
  ExpectOneAnswerThenClose(server_->port(), request, 400);
}

// "Content-Length : N" (a space before the colon) is another header to httplib, which then
// reads no body: the connection closes after the answer, never parsing those bytes.
TEST_F(Hostile, ALengthHttplibDoesNotSeeClosesTheConnection) {
  const int fd = Connect(server_->port());
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(SendAll(fd, "GET /healthz HTTP/1.1\r\nHost: x\r\nContent-Length : " + std::to_string(kHidden.size()) +
                              "\r\n\r\n" + kHidden));
  const Received r = ReadUntilClose(fd);
  ::close(fd);
  EXPECT_EQ(Count(r.bytes, "HTTP/1.1 "), 1u) << r.bytes;
  EXPECT_EQ(r.bytes.find("SMUGGLED"), std::string::npos) << r.bytes;
  EXPECT_TRUE(r.closed);
}

// httplib reads no body for GET: the bytes stay on the connection, which closes after the answer.
TEST_F(Hostile, GetWithBodyClosesBeforeTheBodyIsParsed) {
  ExpectOneAnswerThenClose(
      server_->port(),
      "GET /healthz HTTP/1.1\r\nHost: x\r\nContent-Length: " + std::to_string(kHidden.size()) + "\r\n\r\n" + kHidden,
      200);
}

// Plain keep-alive is untouched: two pipelined requests, two answers, the connection open.
TEST_F(Hostile, PipelinedRequestsStillServed) {
  const int fd = Connect(server_->port());
  ASSERT_GE(fd, 0);
  const std::string body = R"({"robot":"planar2r","q":[0.1,0.2]})";
  ASSERT_TRUE(SendAll(fd, Post("/mass-matrix", "", body) + "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n"));
  const Received r = ReadUntilClose(fd, 700);
  ::close(fd);
  EXPECT_EQ(Count(r.bytes, "HTTP/1.1 200"), 2u) << r.bytes;
  EXPECT_FALSE(r.closed);
}

// 2,600 ranges of "0-" on a route without range support: the whole answer once (200).
TEST_F(Hostile, ManyRangesDoNotMultiplyTheAnswer) {
  std::string ranges = "bytes=0-";
  for (int i = 1; i < 2600; ++i) ranges += ",0-";
  auto c = server_->Client();
  auto plain = c.Get("/openapi.json");
  ASSERT_TRUE(plain);
  auto ranged = c.Get("/openapi.json", {{"Range", ranges}});
  ASSERT_TRUE(ranged);
  EXPECT_EQ(ranged->status, 200);
  EXPECT_EQ(ranged->body.size(), plain->body.size());
  EXPECT_EQ(ranged->get_header_value("Content-Type"), plain->get_header_value("Content-Type"));
  // An error body is sent once, whatever the ranges.
  auto missing = c.Get("/robots/nope");
  auto missing_ranged = c.Get("/robots/nope", {{"Range", ranges}});
  ASSERT_TRUE(missing && missing_ranged);
  EXPECT_EQ(missing_ranged->status, 404);
  EXPECT_EQ(missing_ranged->body, missing->body);
  EXPECT_EQ(missing_ranged->get_header_value("Content-Type"), "application/problem+json");
}

// A frame (a body in memory) serves a few non-overlapping ranges; more, or overlapping ones, or
// one past the end: 416 with a problem document, never more bytes than the frame.
TEST_F(Hostile, RangesOnAFrame) {
  auto c = server_->Client();
  auto sim = c.Post("/simulate", R"({"robot":"planar2r","q0":[0.1,0.2],"dt":0.01,"steps":10})", "application/json");
  ASSERT_TRUE(sim && sim->status == 200) << (sim ? sim->body : "no answer");
  const std::string frame = "/simulations/" + Json(sim).at("id").get<std::string>() + "/frames/0.png";
  auto whole = c.Get(frame);
  ASSERT_TRUE(whole && whole->status == 200);
  const std::size_t n = whole->body.size();
  ASSERT_GT(n, 100u);
  auto part = c.Get(frame, {{"Range", "bytes=10-19"}});
  ASSERT_TRUE(part);
  EXPECT_EQ(part->status, 206);
  EXPECT_EQ(part->body, whole->body.substr(10, 10));
  EXPECT_EQ(part->get_header_value("Content-Range"), "bytes 10-19/" + std::to_string(n));
  auto tail = c.Get(frame, {{"Range", "bytes=-8"}});
  ASSERT_TRUE(tail);
  EXPECT_EQ(tail->status, 206);
  EXPECT_EQ(tail->body, whole->body.substr(n - 8));
  auto two = c.Get(frame, {{"Range", "bytes=0-3,20-29"}});
  ASSERT_TRUE(two);
  EXPECT_EQ(two->status, 206);
  EXPECT_NE(two->get_header_value("Content-Type").find("multipart/byteranges"), std::string::npos);
  EXPECT_LT(two->body.size(), n);
  for (const char* bad : {"bytes=0-,0-", "bytes=0-1,2-3,4-5,6-7,8-9", "bytes=999999-"}) {
    auto r = c.Get(frame, {{"Range", bad}});
    ASSERT_TRUE(r) << bad;
    EXPECT_EQ(r->status, 416) << bad;
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/problem+json") << bad;
    EXPECT_EQ(r->get_header_value("Content-Range"), "bytes */" + std::to_string(n)) << bad;
    EXPECT_NE(r->body.find("range-not-satisfiable"), std::string::npos) << r->body;
  }
}

// An early 416 on a connection whose previous request came 400 ms before logs its own duration,
// not the time since that request began, and no route.
TEST(HostileLog, EarlyAnswerLogsItsOwnDuration) {
  const auto dir = TempDir("data-hostile-log");
  Options o = TestServer::MakeOptions(TestRobotsDir(), dir);
  o.access_log = (dir / "access.log").string();
  TestServer server(o);
  const int fd = Connect(server.port());
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(SendAll(fd, "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n"));
  char buf[4096];
  ASSERT_GT(::recv(fd, buf, sizeof buf, 0), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  ASSERT_TRUE(SendAll(fd, "GET /healthz HTTP/1.1\r\nHost: x\r\nRange: bytes=x\r\n\r\n"));
  const Received r = ReadUntilClose(fd);
  ::close(fd);
  ASSERT_EQ(StatusOf(r.bytes), 416) << r.bytes;
  std::string line, last;
  for (int i = 0; i < 100 && last.find(" 416 ") == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::ifstream log(o.access_log);
    while (std::getline(log, line))
      if (line.find(" 416 ") != std::string::npos) last = line;
  }
  ASSERT_NE(last.find(" 416 "), std::string::npos);
  const double ms = std::atof(last.substr(last.rfind(' ') + 1).c_str());
  EXPECT_LT(ms, 200) << last;
  // The metrics count it under no route: the route of the earlier request (/healthz) has one
  // answer, with status 200.
  auto m = server.Client().Get("/metrics");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->body.find("route=\"/healthz\",method=\"GET\",status=\"416\""), std::string::npos)
      << m->body.substr(0, 2000);
}

// A port another server listens on refuses start-up with a clear message, even when that
// server (like httplib's own binding) set SO_REUSEPORT.
TEST(HostilePort, PortInUseRefusesToStart) {
  TestServer first(TestRobotsDir(), TempDir("data-hostile-port"));
  Options o = TestServer::MakeOptions(TestRobotsDir(), TempDir("data-hostile-port2"));
  GatedServer second(o);
  try {
    second.Bind("127.0.0.1", first.port());
    ADD_FAILURE() << "a second server bound the port another one serves";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("already in use"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(std::to_string(first.port())), std::string::npos) << e.what();
  }
  // A foreign listener with SO_REUSEPORT.
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  const int on = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on);
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEPORT, &on, sizeof on);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(fd, 4), 0);
  socklen_t len = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  GatedServer third(o);
  EXPECT_THROW(third.Bind("127.0.0.1", ntohs(addr.sin_port)), std::runtime_error);
  ::close(fd);
  // The first server still answers everything (no connection went to another process).
  auto h = first.Client().Get("/healthz");
  ASSERT_TRUE(h);
  EXPECT_EQ(h->status, 200);
}

// A body of 8 MiB against --max-body-bytes 1 MiB: refused unread (over twice the limit), and
// the client, which sends all of it before reading, still reads the 413 and its problem
// document: the server shuts its write side and drains before closing (no reset).
TEST(HostileLinger, EarlyRefusalReachesASendingClient) {
  Limits l;
  l.max_body_bytes = 1 << 20;
  TestServer server(TestRobotsDir(), TempDir("data-hostile-linger"), l);
  for (int attempt = 0; attempt < 3; ++attempt) {
    const int fd = Connect(server.port());
    ASSERT_GE(fd, 0);
    const std::string body(8 << 20, ' ');
    const bool sent = SendAll(fd, Post("/inverse-dynamics", "", body));
    const Received r = ReadUntilClose(fd, 5000);
    ::close(fd);
    EXPECT_TRUE(sent) << "the server reset the connection while the body was arriving";
    EXPECT_FALSE(r.reset);
    EXPECT_EQ(StatusOf(r.bytes), 413) << r.bytes.substr(0, 300);
    EXPECT_NE(r.bytes.find("max-body-bytes"), std::string::npos) << r.bytes.substr(0, 600);
  }
}

// A small gzip'd CBOR body whose 60 nested arrays each announce 65,536 elements: each count is
// within the bytes that remain, so each array reserves its Values before reading them (60 x
// 65,536 x 24 bytes = 94 MB from 66 KB inflated, ~200 bytes sent). The decoding stops at
// --max-decoded-bytes: 413 naming the limit. A JSON array of 300,000 numbers is over it too; a
// plain request is not.
TEST(HostileDecode, TheDecodedDocumentStaysWithinItsBudget) {
  Limits l;
  l.max_decoded_bytes = 4u << 20;
  TestServer server(TestRobotsDir(), TempDir("data-hostile-decode"), l);
  auto c = server.Client();
  std::string cbor;
  for (int i = 0; i < 60; ++i) cbor += std::string("\x9a\x00\x01\x00\x00", 5);
  cbor += std::string(65536, '\0');
  const std::string sent = Gzip(cbor, 9);
  ASSERT_LT(sent.size(), 2000u);
  auto r = c.Post("/inverse-dynamics", {{"Content-Encoding", "gzip"}}, sent, "application/cbor");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 413) << r->body;
  EXPECT_NE(r->body.find("\"max-decoded-bytes\""), std::string::npos) << r->body;
  std::string numbers = "[0";
  for (int i = 0; i < 300000; ++i) numbers += ",0";
  auto j = c.Post("/inverse-dynamics", numbers + "]", "application/json");
  ASSERT_TRUE(j);
  EXPECT_EQ(j->status, 413) << j->body;
  auto ok =
      c.Post("/inverse-dynamics", R"({"robot":"planar2r","q":[0.1,0.2],"qd":[0,0],"qdd":[0,0]})", "application/json");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200) << ok->body;
}

}  // namespace
}  // namespace chaindyn::api::test
