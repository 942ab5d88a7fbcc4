// The bad-input table (docs/bad-input.md, issue 7), kept true: every row of the table is sent
// to a real server as raw bytes over a socket (so paths, headers and bodies reach the server
// exactly as written, with no client-side normalisation), and the answer is checked: status,
// Content-Type application/problem+json, the problem's type, status, title, detail and pointer.
// One gtest per row, named by the row's id. After each row, and again after the table, the
// server must still answer /healthz (nothing crashed or wedged); a hang fails the row after the
// 60 s receive timeout.
//
// The notation of the table (also described at the top of docs/bad-input.md):
//   $(N*TEXT)$   TEXT repeated N times (path, headers and body)
//   {sim}        in a path: the id of a simulation the suite creates first (planar2r, 10 steps)
//   hex:...      body given as hexadecimal bytes (after $( )$ expansion)
//   multipart:   body built as multipart/form-data; parts separated by " ++ ", each
//                NAME;FILENAME=CONTENT (";FILENAME" optional)
//   -            no body / no headers / no pointer member expected / no detail check
//   ""           the empty JSON pointer (the whole body)
//   headers      separated by <br>; pseudo-headers (not sent): @server=api-key (a second server
//                started with an API key), @no-content-type (no Content-Type header is sent)
//   \xHH         in headers: the byte 0xHH (a NUL or another control byte inside a header value)
//   \|           a literal | inside a cell
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cctype>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "api/wire/writer.hpp"
#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

using nlohmann::json;

struct Row {
  std::string id, what, method, path, headers, body, type, pointer, detail;
  int status = 0;
  int line = 0;
};

// gtest prints a parameter with this (not as a byte dump).
void PrintTo(const Row& r, std::ostream* os) { *os << r.id << " (docs/bad-input.md:" << r.line << ")"; }

// ------------------------------------------------------------------- table parsing ----
std::string Trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

// Splits a markdown table line on '|' that are not escaped as "\|"; unescapes them.
std::vector<std::string> SplitCells(const std::string& line) {
  std::vector<std::string> cells;
  std::string cur;
  for (std::size_t i = 0; i < line.size(); ++i) {
    if (line[i] == '\\' && i + 1 < line.size() && line[i + 1] == '|') {
      cur += '|';
      ++i;
    } else if (line[i] == '|') {
      cells.push_back(cur);
      cur.clear();
    } else {
      cur += line[i];
    }
  }
  cells.push_back(cur);
  // A table line starts and ends with '|': drop the empty outer cells.
  if (!cells.empty() && Trim(cells.front()).empty()) cells.erase(cells.begin());
  if (!cells.empty() && Trim(cells.back()).empty()) cells.pop_back();
  for (auto& c : cells) {
    c = Trim(c);
    if (c.size() >= 2 && c.front() == '`' && c.back() == '`') c = c.substr(1, c.size() - 2);
  }
  return cells;
}

const std::vector<std::string> kColumns = {"id",   "input",  "method", "path",    "headers",
                                           "body", "status", "type",   "pointer", "detail has"};

// All rows of the one table in docs/bad-input.md. Throws std::runtime_error with the line.
std::vector<Row> ParseTable(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot open " + file);
  std::vector<Row> rows;
  std::string line;
  int n = 0;
  bool in_table = false;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line[0] != '|') {
      if (in_table && !rows.empty()) break;  // the table ended
      continue;
    }
    const auto cells = SplitCells(line);
    if (!in_table) {
      std::vector<std::string> lower;
      for (auto c : cells) {
        for (auto& ch : c) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
        lower.push_back(c);
      }
      if (lower != kColumns) throw std::runtime_error(file + ":" + std::to_string(n) + ": unexpected table header");
      in_table = true;
      continue;
    }
    if (cells.size() >= 1 && cells[0].find("---") != std::string::npos) continue;  // separator
    if (cells.size() != kColumns.size())
      throw std::runtime_error(file + ":" + std::to_string(n) + ": " + std::to_string(cells.size()) +
                               " cells, expected " + std::to_string(kColumns.size()));
    Row r;
    r.line = n;
    r.id = cells[0];
    r.what = cells[1];
    r.method = cells[2];
    r.path = cells[3];
    r.headers = cells[4];
    r.body = cells[5];
    r.type = cells[7];
    r.pointer = cells[8];
    r.detail = cells[9];
    try {
      r.status = std::stoi(cells[6]);
    } catch (const std::exception&) {
      throw std::runtime_error(file + ":" + std::to_string(n) + ": status '" + cells[6] + "' is not a number");
    }
    if (r.id.empty() || r.method.empty() || r.path.empty() || r.path[0] != '/' || r.type.empty() ||
        r.pointer.empty() || r.detail.empty() || r.status < 100 || r.status > 599)
      throw std::runtime_error(file + ":" + std::to_string(n) + ": incomplete row '" + r.id + "'");
    for (char c : r.id)
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-')
        throw std::runtime_error(file + ":" + std::to_string(n) + ": id '" + r.id + "' is not [A-Za-z0-9-]");
    rows.push_back(std::move(r));
  }
  return rows;
}

std::string TablePath() { return std::string(CHAINDYN_SOURCE_DIR) + "/docs/bad-input.md"; }

std::string& ParseErrorText() {
  static std::string e;
  return e;
}

std::vector<Row> LoadRows() {
  try {
    return ParseTable(TablePath());
  } catch (const std::exception& e) {
    ParseErrorText() = e.what();
    return {};
  }
}

// ----------------------------------------------------------------- body notation ----
// $(N*TEXT)$ -> TEXT repeated N times.
std::string Expand(const std::string& s) {
  std::string out;
  std::size_t i = 0;
  while (i < s.size()) {
    const std::size_t open = s.find("$(", i);
    if (open == std::string::npos) break;
    const std::size_t star = s.find('*', open + 2);
    const std::size_t close = s.find(")$", open + 2);
    if (star == std::string::npos || close == std::string::npos || star > close)
      throw std::runtime_error("bad $(N*TEXT)$ in: " + s.substr(0, 80));
    const std::string count = s.substr(open + 2, star - open - 2);
    if (count.empty() || count.find_first_not_of("0123456789") != std::string::npos)
      throw std::runtime_error("bad repeat count '" + count + "'");
    const std::size_t times = std::stoull(count);
    const std::string text = s.substr(star + 1, close - star - 1);
    out.append(s, i, open - i);
    out.reserve(out.size() + times * text.size());
    for (std::size_t k = 0; k < times; ++k) out += text;
    i = close + 2;
  }
  out.append(s, i, std::string::npos);
  return out;
}

// \xHH in a headers cell -> the byte 0xHH.
std::string HeaderBytes(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.compare(i, 2, "\\x") == 0 && i + 3 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 2])) &&
        std::isxdigit(static_cast<unsigned char>(s[i + 3]))) {
      out += static_cast<char>(std::stoi(s.substr(i + 2, 2), nullptr, 16));
      i += 3;
    } else {
      out += s[i];
    }
  }
  return out;
}

std::string FromHex(const std::string& h) {
  std::string out;
  int nib = -1;
  for (char c : h) {
    if (std::isspace(static_cast<unsigned char>(c))) continue;
    if (!std::isxdigit(static_cast<unsigned char>(c))) throw std::runtime_error("bad hex body");
    const int v = std::isdigit(static_cast<unsigned char>(c)) ? c - '0' : std::tolower(c) - 'a' + 10;
    if (nib < 0) {
      nib = v;
    } else {
      out += static_cast<char>(nib * 16 + v);
      nib = -1;
    }
  }
  if (nib >= 0) throw std::runtime_error("odd hex body");
  return out;
}

constexpr const char* kBoundary = "chaindyn-bad-input-boundary";

std::string Multipart(const std::string& spec) {
  std::string out;
  std::size_t start = 0;
  while (start <= spec.size()) {
    std::size_t end = spec.find(" ++ ", start);
    const std::string part = Trim(spec.substr(start, end == std::string::npos ? std::string::npos : end - start));
    const std::size_t eq = part.find('=');
    if (eq == std::string::npos) throw std::runtime_error("multipart part without '=': " + part);
    const std::string head = part.substr(0, eq), content = part.substr(eq + 1);
    const std::size_t semi = head.find(';');
    const std::string name = head.substr(0, semi);
    out += std::string("--") + kBoundary + "\r\nContent-Disposition: form-data; name=\"" + name + "\"";
    if (semi != std::string::npos) out += "; filename=\"" + head.substr(semi + 1) + "\"";
    out += "\r\nContent-Type: application/octet-stream\r\n\r\n" + content + "\r\n";
    if (end == std::string::npos) break;
    start = end + 4;
  }
  out += std::string("--") + kBoundary + "--\r\n";
  return out;
}

// ---------------------------------------------------------------------- raw HTTP ----
struct Answer {
  bool ok = false;
  std::string error;
  int status = 0;
  std::map<std::string, std::string> headers;  // lower-case names
  std::string body;
};

void SendAll(int fd, const std::string& data) {
  std::size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t k = ::send(fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
    if (k <= 0) return;  // the server may answer and close before reading everything
    sent += static_cast<std::size_t>(k);
  }
}

// Sends `request` to 127.0.0.1:port on a fresh connection and reads one answer (with
// until_close: everything the server sends until it closes, in body after the first header).
Answer RawExchange(int port, const std::string& request, bool until_close = false) {
  Answer a;
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) {
    a.error = "socket failed";
    return a;
  }
  timeval tv{60, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    a.error = "connect failed";
    return a;
  }
  SendAll(fd, request);
  std::string in;
  char buf[65536];
  std::size_t header_end = std::string::npos, need = std::string::npos;
  while (true) {
    const ssize_t k = ::recv(fd, buf, sizeof buf, 0);
    if (k <= 0) break;
    in.append(buf, static_cast<std::size_t>(k));
    if (header_end == std::string::npos) {
      header_end = in.find("\r\n\r\n");
      if (header_end != std::string::npos) {
        std::string lower = in.substr(0, header_end);
        for (auto& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        const auto cl = lower.find("\r\ncontent-length:");
        if (cl != std::string::npos) need = header_end + 4 + std::stoull(lower.substr(cl + 17));
      }
    }
    if (!until_close && need != std::string::npos && in.size() >= need) break;
  }
  ::close(fd);
  if (header_end == std::string::npos) {
    a.error = in.empty() ? "no answer (connection closed or timed out)" : "no complete header in: " + in.substr(0, 200);
    return a;
  }
  std::istringstream hs(in.substr(0, header_end));
  std::string status_line;
  std::getline(hs, status_line);
  if (status_line.rfind("HTTP/1.", 0) != 0 || status_line.size() < 12) {
    a.error = "bad status line: " + status_line;
    return a;
  }
  a.status = std::atoi(status_line.c_str() + 9);
  for (std::string h; std::getline(hs, h);) {
    if (!h.empty() && h.back() == '\r') h.pop_back();
    const auto colon = h.find(':');
    if (colon == std::string::npos) continue;
    std::string name = h.substr(0, colon);
    for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    a.headers[name] = Trim(h.substr(colon + 1));
  }
  a.body = in.substr(header_end + 4);
  if (need != std::string::npos && !until_close) a.body.resize(std::min(a.body.size(), need - header_end - 4));
  a.ok = true;
  return a;
}

// The request bytes of a row.
std::string BuildRequest(const Row& row, const std::string& sim_id, bool& api_key_server) {
  std::string path = Expand(row.path);
  for (std::size_t at; (at = path.find("{sim}")) != std::string::npos;) path.replace(at, 5, sim_id);
  std::string body;
  bool multipart = false;
  if (row.body != "-") {
    body = Expand(row.body);
    if (body.rfind("hex:", 0) == 0) {
      body = FromHex(body.substr(4));
    } else if (body.rfind("multipart:", 0) == 0) {
      body = Multipart(body.substr(10));
      multipart = true;
    }
  }
  std::vector<std::string> headers;
  bool content_type = false, no_content_type = false, length = false, chunked = false;
  api_key_server = false;
  if (row.headers != "-") {
    const std::string hs = HeaderBytes(Expand(row.headers));
    std::size_t start = 0;
    while (start <= hs.size()) {
      const std::size_t end = hs.find("<br>", start);
      const std::string h = Trim(hs.substr(start, end == std::string::npos ? std::string::npos : end - start));
      if (h == "@server=api-key") api_key_server = true;
      else if (h == "@no-content-type") no_content_type = true;
      else if (!h.empty()) {
        std::string lower = h;
        for (auto& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        if (lower.rfind("content-type:", 0) == 0) content_type = true;
        if (lower.rfind("content-length:", 0) == 0) length = true;
        if (lower.rfind("transfer-encoding:", 0) == 0 && lower.find("chunked") != std::string::npos) chunked = true;
        headers.push_back(h);
      }
      if (end == std::string::npos) break;
      start = end + 4;
    }
  }
  std::string req = row.method + " " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n";
  for (const auto& h : headers) req += h + "\r\n";
  if (!content_type && !no_content_type && !body.empty())
    req += multipart ? std::string("Content-Type: multipart/form-data; boundary=") + kBoundary + "\r\n"
                     : std::string("Content-Type: application/json\r\n");
  if (chunked) {
    req += "\r\n";
    // Chunks of 1 MiB, then the last chunk.
    constexpr std::size_t kChunk = 1 << 20;
    char size[32];
    for (std::size_t at = 0; at < body.size(); at += kChunk) {
      const std::size_t n = std::min(kChunk, body.size() - at);
      std::snprintf(size, sizeof size, "%zx\r\n", n);
      req += size;
      req.append(body, at, n);
      req += "\r\n";
    }
    req += "0\r\n\r\n";
    return req;
  }
  if (!length && (!body.empty() || row.method == "POST" || row.method == "PUT" || row.method == "PATCH"))
    req += "Content-Length: " + std::to_string(body.size()) + "\r\n";
  req += "\r\n" + body;
  return req;
}

// --------------------------------------------------------------------- the suite ----
class BadInput : public ::testing::TestWithParam<Row> {
 protected:
  // Servers and the simulation are made on first use: ctest runs every row in its own process.
  static TestServer& Server() {
    if (!server_) server_ = new TestServer(TestServer::MakeOptions(TestRobotsDir(), TempDir("data-bad")));
    return *server_;
  }
  static TestServer& KeyServer() {
    if (!key_server_) {
      Options keyed = TestServer::MakeOptions(TestRobotsDir(), TempDir("data-bad-key"));
      keyed.api_key = "bad-input-key";
      key_server_ = new TestServer(keyed);
    }
    return *key_server_;
  }
  static const std::string& SimId() {
    if (sim_id_.empty()) {
      auto r = Server().Client().Post("/simulate", R"({"robot":"planar2r","q0":[0.1,0.2],"dt":0.01,"steps":10})",
                                      "application/json");
      if (r && r->status == 200) sim_id_ = json::parse(r->body).at("id").get<std::string>();
    }
    return sim_id_;
  }
  static void TearDownTestSuite() {
    // After every row: the servers still answer (the rows did not crash or wedge them).
    for (TestServer* s : {server_, key_server_}) {
      if (!s) continue;
      auto r = s->Client().Get("/healthz");
      if (!r || r->status != 200) ADD_FAILURE() << "a server no longer answers /healthz after the table";
    }
    delete server_;
    delete key_server_;
    server_ = key_server_ = nullptr;
    sim_id_.clear();
  }
  static TestServer* server_;
  static TestServer* key_server_;
  static std::string sim_id_;
};
TestServer* BadInput::server_ = nullptr;
TestServer* BadInput::key_server_ = nullptr;
std::string BadInput::sim_id_;

TEST_P(BadInput, Answers) {
  const Row& row = GetParam();
  SCOPED_TRACE("docs/bad-input.md:" + std::to_string(row.line) + " row " + row.id + " (" + row.what + ")");
  std::string sim;
  if (row.path.find("{sim}") != std::string::npos) {
    sim = SimId();
    ASSERT_FALSE(sim.empty()) << "the suite could not create its simulation";
  }
  bool keyed = false;
  const std::string request = BuildRequest(row, sim, keyed);
  TestServer& server = keyed ? KeyServer() : Server();
  const Answer a = RawExchange(server.port(), request);
  ASSERT_TRUE(a.ok) << a.error;
  EXPECT_EQ(a.status, row.status) << a.body.substr(0, 600);
  const auto ct = a.headers.count("content-type") ? a.headers.at("content-type") : std::string();
  if (row.status >= 400) {
    ASSERT_EQ(ct, "application/problem+json") << a.body.substr(0, 600);
    json p;
    try {
      p = json::parse(a.body);  // strict: also rejects invalid UTF-8
    } catch (const std::exception& e) {
      FAIL() << "the problem document is not valid JSON: " << e.what() << "\n" << a.body.substr(0, 600);
    }
    ASSERT_TRUE(p.is_object());
    EXPECT_EQ(p.value("type", ""), "urn:chaindyn:problem:" + row.type) << a.body.substr(0, 600);
    EXPECT_EQ(p.value("status", 0), a.status);
    EXPECT_TRUE(p.contains("title") && p["title"].is_string() && !p["title"].get<std::string>().empty());
    ASSERT_TRUE(p.contains("detail") && p["detail"].is_string());
    const std::string detail = p["detail"].get<std::string>();
    EXPECT_FALSE(detail.empty());
    if (row.pointer == "-") {
      EXPECT_FALSE(p.contains("pointer")) << a.body.substr(0, 600);
    } else {
      const std::string want = row.pointer == "\"\"" ? std::string() : row.pointer;
      EXPECT_TRUE(p.contains("pointer") && p["pointer"].is_string()) << a.body.substr(0, 600);
      EXPECT_EQ(p.value("pointer", std::string("<absent>")), want) << a.body.substr(0, 600);
    }
    if (row.detail != "-") {
      // The decoded detail, or its escaped text in the answer (for a detail with "\u0000").
      EXPECT_TRUE(detail.find(row.detail) != std::string::npos || a.body.find(row.detail) != std::string::npos)
          << "the detail does not contain \"" << row.detail << "\": " << a.body.substr(0, 600);
    }
  } else {
    // A row that is answered normally: the type column is the media type of the answer.
    EXPECT_EQ(ct.substr(0, ct.find(';')), row.type) << a.body.substr(0, 300);
    if (row.detail != "-") {
      EXPECT_NE(a.body.find(row.detail), std::string::npos) << a.body.substr(0, 300);
    }
  }
  // The server still answers after this row (no crash, no wedged worker).
  const Answer h = RawExchange(server.port(),
                               "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
  ASSERT_TRUE(h.ok) << "no answer to /healthz after the row: " << h.error;
  EXPECT_EQ(h.status, 200) << h.body;
}

std::string RowName(const ::testing::TestParamInfo<Row>& info) {
  std::string n = info.param.id;
  for (auto& c : n)
    if (c == '-') c = '_';
  return n;
}

INSTANTIATE_TEST_SUITE_P(Table, BadInput, ::testing::ValuesIn(LoadRows()), RowName);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(BadInput);

// The table parses, is not empty, and its ids are unique (gtest names must be).
TEST(BadInputTable, ParsesWithUniqueIds) {
  std::vector<Row> rows;
  ASSERT_NO_THROW(rows = ParseTable(TablePath())) << ParseErrorText();
  EXPECT_GE(rows.size(), 60u);
  std::set<std::string> ids;
  for (const Row& r : rows) EXPECT_TRUE(ids.insert(r.id).second) << "duplicate id " << r.id << " (line " << r.line << ")";
}

// A refused chunked body (411, before it is read) closes the connection right after the answer:
// bytes sent after it are never taken for a second request (request smuggling), and the client
// is not left waiting for the keep-alive timeout.
TEST(BadInputChunked, RefusalClosesTheConnection) {
  TestServer s(TestServer::MakeOptions(TestRobotsDir(), TempDir("data-bad-chunked")));
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  timeval tv{30, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(s.port()));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  SendAll(fd, "POST /inverse-dynamics HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
              "Transfer-Encoding: chunked\r\n\r\n");
  std::string in;
  char buf[4096];
  while (in.find("}") == std::string::npos) {  // the whole problem document
    const ssize_t k = ::recv(fd, buf, sizeof buf, 0);
    ASSERT_GT(k, 0) << "no answer";
    in.append(buf, static_cast<std::size_t>(k));
  }
  EXPECT_EQ(in.rfind("HTTP/1.1 411", 0), 0u) << in;
  // The "body" the server did not read: a request that would be answered 200 if parsed.
  SendAll(fd, "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n");
  const auto t0 = std::chrono::steady_clock::now();
  std::string rest;
  for (ssize_t k; (k = ::recv(fd, buf, sizeof buf, 0)) > 0;) rest.append(buf, static_cast<std::size_t>(k));
  ::close(fd);
  EXPECT_EQ(rest.find("HTTP/1.1"), std::string::npos) << "a second answer on the connection: " << rest;
  // Closed, not kept open until the keep-alive timeout (5 s; the receive timeout is 30 s).
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));
}

// Names echoed from a request may carry any bytes: the JSON writer passes well-formed UTF-8 as
// is and turns every byte of a malformed sequence into U+FFFD, so the answer always parses.
TEST(BadInputWriter, InvalidUtf8BecomesReplacementCharacters) {
  auto json_of = [](std::string_view s) {
    Writer w(Format::kJson);
    w.String(s);
    return w.Take();
  };
  // Well-formed: 2-, 3- and 4-byte sequences, the extremes U+0080, U+FFFF, U+10FFFF.
  for (std::string ok : {"\xc3\xa9", "\xe3\x83\xad\xe3\x83\x9c", "\xf0\x9f\xa4\x96", "\xc2\x80", "\xef\xbf\xbf",
                         "\xf4\x8f\xbf\xbf"}) {
    EXPECT_EQ(json_of(ok), "\"" + ok + "\"");
    EXPECT_EQ(json::parse(json_of(ok)).get<std::string>(), ok);
  }
  // Malformed: lone continuation, overlong '/', a UTF-16 surrogate, above U+10FFFF, cut short,
  // and invalid lead bytes. Each bad byte is one U+FFFD; good bytes around it stay.
  const std::pair<std::string, std::string> bad[] = {
      {"\x80", "\\ufffd"},
      {"\xc0\xaf", "\\ufffd\\ufffd"},
      {"\xed\xa0\x80", "\\ufffd\\ufffd\\ufffd"},
      {"\xf4\x90\x80\x80", "\\ufffd\\ufffd\\ufffd\\ufffd"},
      {"a\xe3\x83", "a\\ufffd\\ufffd"},
      {"\xff\xfe" "b", "\\ufffd\\ufffdb"},
      {"\xc3\xa9\xc3", "\xc3\xa9\\ufffd"},
  };
  for (const auto& [in, out] : bad) {
    EXPECT_EQ(json_of(in), "\"" + out + "\"");
    EXPECT_NO_THROW(json::parse(json_of(in)));
  }
}

// The notation itself: repetition, hex, multipart framing.
TEST(BadInputTable, Notation) {
  EXPECT_EQ(Expand("a$(3*xy)$b"), "axyxyxyb");
  EXPECT_EQ(Expand("$(2*[)$$(2*])$"), "[[]]");
  EXPECT_EQ(Expand("no macro"), "no macro");
  EXPECT_THROW(Expand("$(x*y)$"), std::runtime_error);
  EXPECT_EQ(FromHex("a1 61 71"), std::string("\xa1\x61\x71"));
  const std::string m = Multipart("urdf=<robot/> ++ mesh;a.stl=solid");
  EXPECT_NE(m.find("name=\"urdf\"\r\n"), std::string::npos);
  EXPECT_NE(m.find("name=\"mesh\"; filename=\"a.stl\""), std::string::npos);
  EXPECT_EQ(m.substr(m.size() - 4 - std::string(kBoundary).size() - 2), std::string("--") + kBoundary + "--\r\n");
}

}  // namespace
}  // namespace chaindyn::api::test
