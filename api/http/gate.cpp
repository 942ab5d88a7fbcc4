// The poll() front and the worker pool of GatedServer (gate.hpp).
#include "api/http/gate.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <optional>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "api/route.hpp"

namespace chaindyn::api {

using Clock = std::chrono::steady_clock;

// A header larger than this is handed to httplib as it is, which refuses it (its lines are
// limited to 8 KiB); the front never buffers more per connection.
constexpr std::size_t kMaxHeaderBytes = 64 * 1024;

// A connection the server closes after an answer lingers (GatedServer::Linger): the front
// discards what the client still sends for at most this long and this many bytes.
constexpr auto kLingerTime = std::chrono::seconds(5);
constexpr std::size_t kLingerBytes = 64 * 1024 * 1024;

struct GatedServer::Connection {
  int fd = -1;
  std::string ip;
  // Both ends' addresses, asked of the kernel once per connection (httplib asks per request).
  std::string remote_ip, local_ip;
  int remote_port = -1, local_port = -1;
  std::string buf;               // received, not yet consumed by httplib
  std::size_t served = 0;        // requests answered on this connection
  Clock::time_point first_byte;  // the first byte of the next request is due by then
  Clock::time_point header;      // the whole header is due by then (set at the first byte)
  bool started = false;          // a byte of the next request has arrived
  std::string unsent;            // an answer served in the front that the socket did not take
  bool close_after = false;      // ... and the connection closes once it is sent
  bool lingering = false;        // write side shut down: what arrives is discarded (Linger)
  Clock::time_point linger_until;
  std::size_t lingered = 0;  // bytes discarded so far
  ~Connection() {
    if (fd >= 0) {
      ::shutdown(fd, SHUT_RDWR);
      ::close(fd);
    }
  }
  bool HeaderComplete() const {
    return buf.find("\r\n\r\n") != std::string::npos || buf.find("\n\n") != std::string::npos ||
           buf.size() >= kMaxHeaderBytes;
  }
};

namespace {

std::string PeerAddress(int fd) {
  sockaddr_storage a{};
  socklen_t len = sizeof a;
  if (::getpeername(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) return "";
  char text[INET6_ADDRSTRLEN] = "";
  if (a.ss_family == AF_INET) ::inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(&a)->sin_addr, text, sizeof text);
  if (a.ss_family == AF_INET6) ::inet_ntop(AF_INET6, &reinterpret_cast<sockaddr_in6*>(&a)->sin6_addr, text, sizeof text);
  return text;
}

void AddressOf(int fd, bool peer, std::string& ip, int& port) {
  sockaddr_storage a{};
  socklen_t len = sizeof a;
  const int rc = peer ? ::getpeername(fd, reinterpret_cast<sockaddr*>(&a), &len)
                      : ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  if (rc != 0) return;
  char text[INET6_ADDRSTRLEN] = "";
  if (a.ss_family == AF_INET) {
    const auto* in = reinterpret_cast<sockaddr_in*>(&a);
    ::inet_ntop(AF_INET, &in->sin_addr, text, sizeof text);
    port = ntohs(in->sin_port);
  } else if (a.ss_family == AF_INET6) {
    const auto* in = reinterpret_cast<sockaddr_in6*>(&a);
    ::inet_ntop(AF_INET6, &in->sin6_addr, text, sizeof text);
    port = ntohs(in->sin6_port);
  }
  ip = text;
}

// A last word to a connection the front gives up on; never blocks (the socket buffer of a
// fresh connection has room for it, and if not the client gets only the close).
void SayAndClose(GatedServer::Connection& c, const char* status) {
  const std::string text = std::string("HTTP/1.1 ") + status +
                           "\r\nContent-Length: 0\r\nConnection: close\r\n\r\n";
  [[maybe_unused]] auto n = ::send(c.fd, text.data(), text.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
}

int Milliseconds(Clock::duration d) {
  return static_cast<int>(std::clamp<long long>(std::chrono::duration_cast<std::chrono::milliseconds>(d).count(), 0, 60000));
}

thread_local bool t_body_too_slow = false;  // this thread's request body was cut (gate.hpp)
thread_local bool t_screened = false;       // the service screened this thread's request head
thread_local Clock::time_point t_request_start;

// Where the request at the start of `buf` ends by its framing, read as httplib reads it: the
// head's lines end in CRLF (httplib skips a line that does not, so one here makes the framing
// ambiguous), a blank line ends the head, and a body is Content-Length bytes, given once as
// digits. nullopt when the framing is not that plain (no complete head, Transfer-Encoding, a
// doubtful Content-Length, a bare LF, a line that is not "token: value"): such a connection
// never serves another request.
std::optional<std::size_t> RequestEnd(const std::string& buf) {
  std::size_t at = 0, length = 0;
  bool seen_length = false;
  for (bool first = true;; first = false) {
    const std::size_t lf = buf.find('\n', at);
    if (lf == std::string::npos || lf == at || buf[lf - 1] != '\r') return std::nullopt;
    const std::string_view line(buf.data() + at, lf - 1 - at);
    at = lf + 1;
    if (line.empty()) break;  // the blank line: end of the head
    if (first) continue;      // the request line
    const std::size_t colon = line.find(':');
    if (colon == std::string_view::npos || colon == 0) return std::nullopt;
    std::string name(line.substr(0, colon));
    for (char& ch : name) {
      // A name of token characters only (RFC 9110 5.6.2): httplib keeps "Content-Length " (a
      // space before the colon) as another header, and would leave that body unread.
      const auto b = static_cast<unsigned char>(ch);
      if (!std::isalnum(b) && !std::strchr("!#$%&'*+-.^_`|~", ch)) return std::nullopt;
      ch = static_cast<char>(std::tolower(b));
    }
    if (name == "transfer-encoding") return std::nullopt;
    if (name != "content-length") continue;
    std::string_view v = line.substr(colon + 1);
    while (!v.empty() && (v.front() == ' ' || v.front() == '\t')) v.remove_prefix(1);
    while (!v.empty() && (v.back() == ' ' || v.back() == '\t')) v.remove_suffix(1);
    if (seen_length || v.empty() || v.size() > 18 || v.find_first_not_of("0123456789") != std::string_view::npos)
      return std::nullopt;
    seen_length = true;
    length = std::stoull(std::string(v));
  }
  return at + length;
}

// httplib's stream over a connection: the front's buffer first, then the socket, with
// httplib's read and write timeouts per call. Bytes read beyond the request stay in the
// buffer for the next request on the connection (pipelining).
//
// Writes are gathered and sent when kWriteBatch bytes are pending, before any read (a client
// waiting for "100 Continue" must get it before it sends the body) and by Flush() after the
// request: httplib writes a response's header and body with separate calls, one send(2) each
// otherwise. A send is tried without waiting first; poll(2) only when the socket is full.
//
// The stream is made when the header is complete (it is in the buffer), so what it reads from
// the socket is the body. The body's progress deadline: byte k of it must have arrived by
//   start + body_timeout + k / min_rate,
// so a slow body (1 byte/s) holds its worker for ~body_timeout, whatever length it announces;
// a read that would wait past the deadline fails instead and the request is cut (408, closed).
class ConnectionStream : public httplib::Stream {
 public:
  static constexpr std::size_t kWriteBatch = 64 * 1024;

  // in_front: the request is wholly in the buffer and served by the front thread, which must
  // never wait: reads past the buffer fail, and what the socket does not take at once is left in
  // c.unsent (a worker sends it).
  ConnectionStream(GatedServer::Connection& c, const Limits& l, bool in_front = false)
      : c_(c), read_ms_(l.read_timeout_s * 1000), write_ms_(l.write_timeout_s * 1000),
        body_start_(Clock::now() + std::chrono::seconds(l.body_timeout_s)),
        min_rate_(static_cast<double>(std::max<std::size_t>(1, l.min_body_rate))), in_front_(in_front) {}
  ~ConnectionStream() override { c_.buf.erase(0, pos_); }
  bool is_readable() const override {
    return pos_ < c_.buf.size() || (!in_front_ && Flush() && WaitForBody());
  }
  bool is_writable() const override {
    return in_front_ || out_.size() < kWriteBatch || Wait(POLLOUT, write_ms_);
  }
  ssize_t read(char* ptr, size_t size) override {
    if (pos_ >= c_.buf.size()) {
      if (in_front_) return -1;
      c_.buf.erase(0, pos_);
      pos_ = 0;
      if (!Flush() || !WaitForBody()) return -1;
      char chunk[16384];
      const ssize_t n = ::recv(c_.fd, chunk, sizeof chunk, 0);
      if (n <= 0) return n;
      c_.buf.append(chunk, static_cast<std::size_t>(n));
      body_bytes_ += static_cast<std::size_t>(n);
    }
    const std::size_t n = std::min(size, c_.buf.size() - pos_);
    std::memcpy(ptr, c_.buf.data() + pos_, n);
    pos_ += n;
    consumed_ += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, size_t size) override {
    if (failed_) return -1;
    out_.append(ptr, size);
    if (out_.size() >= kWriteBatch && !Flush()) return -1;
    return static_cast<ssize_t>(size);
  }
  // Sends what is pending; false if the connection failed or the write timeout passed. In the
  // front: what the socket does not take now (and everything after it) goes to c.unsent.
  bool Flush() const {
    std::size_t sent = 0;
    if (in_front_ && !c_.unsent.empty()) sent = out_.size(), c_.unsent += out_;
    while (!failed_ && sent < out_.size()) {
      const ssize_t n = ::send(c_.fd, out_.data() + sent, out_.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n > 0) sent += static_cast<std::size_t>(n);
      else if (n < 0 && errno == EINTR) continue;
      else if (in_front_ && n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) c_.unsent.assign(out_, sent), sent = out_.size();
      else if (!(n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK) && Wait(POLLOUT, write_ms_))) failed_ = true;
    }
    out_.clear();
    return !failed_;
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    if (c_.remote_port < 0) AddressOf(c_.fd, true, c_.remote_ip, c_.remote_port);
    ip = c_.remote_ip, port = c_.remote_port;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    if (c_.local_port < 0) AddressOf(c_.fd, false, c_.local_ip, c_.local_port);
    ip = c_.local_ip, port = c_.local_port;
  }
  socket_t socket() const override { return c_.fd; }
  // Bytes httplib has read through this stream (its request line, head and body).
  std::size_t consumed() const { return consumed_; }

 private:
  // Waits for body bytes up to the read timeout and the progress deadline; false at either.
  bool WaitForBody() const {
    const auto due = body_start_ + std::chrono::microseconds(static_cast<long long>(body_bytes_ / min_rate_ * 1e6));
    const auto now = Clock::now();
    const int ms = std::min(read_ms_, Milliseconds(due - now));
    if (Wait(POLLIN, ms)) return true;
    if (Clock::now() >= due) t_body_too_slow = true;
    return false;
  }
  bool Wait(short events, int ms) const {
    pollfd p{c_.fd, events, 0};
    int rc;
    do rc = ::poll(&p, 1, ms);
    while (rc < 0 && errno == EINTR);
    return rc > 0 && (p.revents & (events | POLLHUP | POLLERR));
  }
  GatedServer::Connection& c_;
  std::size_t pos_ = 0;
  int read_ms_, write_ms_;
  mutable std::string out_;  // written by httplib, not yet sent
  mutable bool failed_ = false;
  Clock::time_point body_start_;  // the body's deadline before the rate floor: body_timeout
  double min_rate_;               // bytes/s
  std::size_t body_bytes_ = 0;    // read from the socket so far
  std::size_t consumed_ = 0;      // handed to httplib so far
  bool in_front_;
};

// A request the front thread answers itself, without the hand-over to a worker and back (two
// thread switches, most of a small request's cost on a busy core): its header and body are
// wholly buffered, the body is at most kFrontBodyBytes without Transfer-Encoding or Expect and
// names no "states" batch, and its route's row says the front may answer it
// (Route::front_may_answer: one state's dynamics, the health check).
// Anything else (batches, uploads, simulations, pictures, IK's iterations, stored results from
// disk) goes to a worker. A robot may still be large (an uploaded 500-joint chain's mass matrix
// is megabytes of JSON): an address with two requests that held the front over kFrontSlow has
// its requests served by workers for kFrontDemotion.
constexpr std::size_t kFrontBodyBytes = 8 * 1024;

// The routes whose row says so (Route::front_may_answer), matched by method and exact path: they
// have no path parameters.
bool CheapRoute(std::string_view method, std::string_view path) {
  static const std::vector<const Route*> cheap = [] {
    std::vector<const Route*> out;
    for (const Route& r : Routes())
      if (r.front_may_answer) out.push_back(&r);
    return out;
  }();
  if (const std::size_t q = path.find('?'); q != std::string_view::npos) path = path.substr(0, q);
  for (const Route* r : cheap)
    if (method == r->method && path == r->path) return true;
  return false;
}

constexpr auto kFrontSlow = std::chrono::milliseconds(2);
constexpr auto kFrontDemotion = std::chrono::seconds(10);

// Two slow requests of an address within kFrontDemotion: one may be a preemption of the front
// (wall clock; the thread's CPU clock is a system call costing more than the request here).
bool Demoted(GatedServer::Demotions& demoted, const std::string& ip, Clock::time_point now) {
  if (demoted.size() > 4096) std::erase_if(demoted, [&](const auto& e) { return e.second.until <= now; });
  const auto it = demoted.find(ip);
  return it != demoted.end() && it->second.strikes >= 2 && it->second.until > now;
}

void Strike(GatedServer::Demotions& demoted, const std::string& ip, Clock::time_point now) {
  GatedServer::Demotion& d = demoted[ip];
  if (d.until <= now) d.strikes = 0;
  ++d.strikes;
  d.until = now + kFrontDemotion;
}

bool ServedInFront(const std::string& buf, const GatedServer::FrontFilter& filter) {
  const std::size_t end = buf.find("\r\n\r\n");
  if (end == std::string::npos) return false;
  const std::string_view head(buf.data(), end + 2);
  const std::size_t eol = head.find("\r\n");
  const std::string_view line = head.substr(0, eol);
  const std::size_t sp1 = line.find(' '), sp2 = line.rfind(' ');
  if (sp1 == std::string_view::npos || sp2 <= sp1) return false;
  if (!CheapRoute(line.substr(0, sp1), line.substr(sp1 + 1, sp2 - sp1 - 1))) return false;
  std::size_t length = 0;
  bool seen_length = false;
  std::string_view content_type;
  for (std::size_t at = eol + 2; at < head.size();) {
    const std::size_t next = head.find("\r\n", at);
    const std::string_view h = head.substr(at, next - at);
    at = next + 2;
    const std::size_t colon = h.find(':');
    if (colon == std::string_view::npos) return false;
    std::string name(h.substr(0, colon));
    for (char& ch : name) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (name == "transfer-encoding" || name == "expect" || name == "content-encoding" || name == "range") return false;
    if (name == "content-type") {
      content_type = h.substr(colon + 1);
      while (!content_type.empty() && (content_type.front() == ' ' || content_type.front() == '\t'))
        content_type.remove_prefix(1);
    }
    if (name == "content-length") {
      if (seen_length) return false;  // two: httplib's screening decides (ScreenRequestHead)
      seen_length = true;
      std::string_view v = h.substr(colon + 1);
      while (!v.empty() && (v.front() == ' ' || v.front() == '\t')) v.remove_prefix(1);
      while (!v.empty() && (v.back() == ' ' || v.back() == '\t')) v.remove_suffix(1);
      if (v.empty() || v.size() > 6 || v.find_first_not_of("0123456789") != std::string_view::npos) return false;
      length = std::stoul(std::string(v));
    }
  }
  if (length > kFrontBodyBytes || buf.size() < end + 4 + length) return false;
  // The key is spelled out in JSON, CBOR and MessagePack alike.
  const std::string_view body(buf.data() + end + 4, length);
  if (body.find("states") != std::string_view::npos) return false;
  const std::string_view target = line.substr(sp1 + 1, sp2 - sp1 - 1);
  return !filter || filter(target.substr(0, target.find('?')), content_type, body);
}

}  // namespace

// httplib's task queue: it runs each accepted socket's task inline on the accept thread, where
// process_and_close_socket() only passes the socket to the front; shutdown() drains.
class GatedServer::Queue : public httplib::TaskQueue {
 public:
  explicit Queue(GatedServer& s) : s_(s) {}
  void enqueue(std::function<void()> fn) override { fn(); }
  void shutdown() override { s_.Shutdown(); }

 private:
  GatedServer& s_;
};

GatedServer::GatedServer(const api::Options& options) : options_(options) {
  if (::pipe2(wake_, O_CLOEXEC | O_NONBLOCK) != 0) throw std::runtime_error("pipe2 failed");
  new_task_queue = [this] { return new Queue(*this); };
  front_ = std::thread([this] { FrontLoop(); });
  for (int i = 0; i < std::max(1, options_.threads); ++i) workers_.emplace_back([this] { WorkerLoop(); });
}

GatedServer::~GatedServer() {
  stop();
  Shutdown();
  // Workers still busy after the grace period are detached: the process is about to exit.
  for (auto& t : workers_)
    if (t.joinable()) drained_ ? t.join() : t.detach();
  ::close(wake_[0]);
  ::close(wake_[1]);
}

int GatedServer::Bind(const std::string& host, int port, int backlog) {
  const std::string where = host + ":" + std::to_string(port);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  const std::string service = std::to_string(port);
  if (const int rc = ::getaddrinfo(host.empty() ? nullptr : host.c_str(), service.c_str(), &hints, &found); rc != 0)
    throw std::runtime_error("cannot listen on " + where + ": " + ::gai_strerror(rc));
  std::string error = "no address";
  int fd = -1;
  for (addrinfo* a = found; a && fd < 0; a = a->ai_next) {
    fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      error = std::strerror(errno);
      continue;
    }
    const int on = 1, off = 0;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on);  // not SO_REUSEPORT (gate.hpp)
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &on, sizeof on);
    if (a->ai_family == AF_INET6) ::setsockopt(fd, IPPROTO_IPV6, IPV6_V6ONLY, &off, sizeof off);
    if (::bind(fd, a->ai_addr, a->ai_addrlen) != 0 || ::listen(fd, backlog) != 0) {
      error = errno == EADDRINUSE ? "the port is already in use (another server listens on it; replicas each need "
                                    "their own port, behind a proxy)"
                                  : std::strerror(errno);
      ::close(fd);
      fd = -1;
    }
  }
  ::freeaddrinfo(found);
  if (fd < 0) throw std::runtime_error("cannot listen on " + where + ": " + error);
  sockaddr_storage bound{};
  socklen_t len = sizeof bound;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &len);
  port = bound.ss_family == AF_INET6 ? ntohs(reinterpret_cast<sockaddr_in6*>(&bound)->sin6_port)
                                     : ntohs(reinterpret_cast<sockaddr_in*>(&bound)->sin_port);
  svr_sock_ = fd;  // listen_after_bind() accepts on it; stop() closes it
  return port;
}

bool GatedServer::process_and_close_socket(socket_t sock) {
  auto c = std::make_unique<Connection>();
  c->fd = sock;
  c->ip = PeerAddress(sock);
  const int on = 1;
  ::setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, &on, sizeof on);
  if (stopping_) return false;  // ~Connection closes it
  Admit(std::move(c));
  return true;
}

void GatedServer::Linger(std::unique_ptr<Connection> c) {
  if (!c || c->fd < 0) return;
  ::shutdown(c->fd, SHUT_WR);  // the answer is followed by FIN
  c->lingering = true;
  c->linger_until = Clock::now() + kLingerTime;
  c->buf.clear();
  c->unsent.clear();
  {
    std::lock_guard lock(front_mutex_);
    incoming_.push_back(std::move(c));
  }
  const char b = 1;
  [[maybe_unused]] auto n = ::write(wake_[1], &b, 1);
}

void GatedServer::Admit(std::unique_ptr<Connection> c) {
  const auto now = Clock::now();
  c->started = !c->buf.empty();
  c->first_byte = now + std::chrono::seconds(keep_alive_timeout_sec_);
  c->header = now + std::chrono::seconds(options_.limits.header_timeout_s);
  {
    std::lock_guard lock(front_mutex_);
    incoming_.push_back(std::move(c));
  }
  const char b = 1;
  [[maybe_unused]] auto n = ::write(wake_[1], &b, 1);
}

void GatedServer::FrontLoop() {
  std::vector<std::unique_ptr<Connection>> conns;
  std::vector<pollfd> fds;
  const std::size_t cap = options_.limits.max_client_connections;
  const std::size_t worker_cap = WorkersPerAddress(options_);
  Demotions demoted;
  while (!stopping_) {
    std::map<std::string, std::size_t> per_address;
    for (const auto& c : conns)
      if (!c->lingering) ++per_address[c->ip];
    {
      std::lock_guard lock(front_mutex_);
      for (auto& c : incoming_) {
        if (!c->lingering && c->served == 0 && ++per_address[c->ip] > cap) {
          SayAndClose(*c, "429 Too Many Requests");  // too many connections waiting for a header
          continue;
        }
        conns.push_back(std::move(c));
      }
      incoming_.clear();
    }
    // Complete headers go to a worker; expired ones are cut off.
    const auto now = Clock::now();
    auto next = now + std::chrono::seconds(60);
    bool again = false;  // a buffered request waits for the front's next round
    std::size_t lingering = 0;
    for (auto& c : conns) {
      if (c->lingering) {
        if (now >= c->linger_until) {
          c.reset();
        } else {
          ++lingering;
          next = std::min(next, c->linger_until);
        }
        continue;
      }
      if (FrontsNext(*c, demoted)) {
        if (!AnswerInFront(*c, demoted)) {
          Linger(std::move(c));
          continue;
        }
        // A pipelined request the front answers too: on the next round (one request per
        // connection per round), which then polls without waiting.
        if (FrontsNext(*c, demoted)) {
          again = true;
          continue;
        }
      }
      // An answer the socket did not take, or a request the front does not serve: a worker's.
      if (!c->unsent.empty() || c->HeaderComplete()) {
        // An address may keep at most --max-client-workers workers busy (slow readers of big
        // answers would otherwise hold them all); its next request waits here, unread.
        std::unique_lock lock(pool_mutex_);
        if (busy_by_address_[c->ip] >= worker_cap) continue;
        ++busy_by_address_[c->ip];
        ready_.push_back(std::move(c));
        lock.unlock();
        pool_cv_.notify_one();
        continue;
      }
      const auto due = c->started ? c->header : std::min(c->first_byte, c->header);
      if (now >= due && !c->HeaderComplete()) {
        if (c->started) SayAndClose(*c, "408 Request Timeout");
        c.reset();
        continue;
      }
      next = std::min(next, due);
    }
    std::erase(conns, nullptr);
    waiting_ = conns.size() - lingering;
    fds.assign(1, pollfd{wake_[0], POLLIN, 0});
    for (const auto& c : conns)
      fds.push_back(pollfd{c->fd, static_cast<short>(c->HeaderComplete() || !c->unsent.empty() ? 0 : POLLIN), 0});
    if (::poll(fds.data(), fds.size(), again ? 0 : Milliseconds(next - now) + 1) < 0 && errno != EINTR) break;
    char drain[256];
    while (::read(wake_[0], drain, sizeof drain) > 0) {
    }
    for (std::size_t i = 1; i < fds.size(); ++i) {
      if (!fds[i].revents) continue;
      Connection& c = *conns[i - 1];
      char chunk[16384];
      if (c.lingering) {  // discarded; closed at the client's end, an error or kLingerBytes
        const ssize_t n = ::recv(c.fd, chunk, sizeof chunk, MSG_DONTWAIT);
        if (n > 0) c.lingered += static_cast<std::size_t>(n);
        if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR) || c.lingered > kLingerBytes) conns[i - 1].reset();
        continue;
      }
      const ssize_t n = ::recv(c.fd, chunk, std::min(sizeof chunk, kMaxHeaderBytes - c.buf.size()), MSG_DONTWAIT);
      if (n > 0) {
        c.buf.append(chunk, static_cast<std::size_t>(n));
        c.started = true;
      } else if (n == 0 || (errno != EAGAIN && errno != EINTR)) {
        conns[i - 1].reset();  // the client closed
      }
    }
    std::erase(conns, nullptr);
  }
  waiting_ = 0;  // stopping: connections without a complete request close unanswered
}

void GatedServer::WorkerLoop() {
  for (;;) {
    std::unique_ptr<Connection> c;
    {
      std::unique_lock lock(pool_mutex_);
      pool_cv_.wait(lock, [&] { return !ready_.empty() || pool_exit_; });
      if (ready_.empty()) return;
      c = std::move(ready_.front());
      ready_.pop_front();
      ++busy_;
    }
    const std::string ip = c->ip;
    std::unique_ptr<Connection> next = Serve(std::move(c));
    {
      std::lock_guard lock(pool_mutex_);
      --busy_;
      if (--busy_by_address_[ip] == 0) busy_by_address_.erase(ip);
    }
    idle_cv_.notify_all();
    // One wake of the front either way: the connection returns (Admit wakes it), or the front
    // may hold a request of this address waiting for this worker. The count above is lowered
    // first, so the woken front sees the free worker.
    if (next) {
      Admit(std::move(next));
    } else {
      const char b = 1;
      [[maybe_unused]] auto n = ::write(wake_[1], &b, 1);
    }
  }
}

// A request whose bytes are all buffered (ServedInFront), on the front thread; true if the
// connection stays open. Never waits on the socket (ConnectionStream in_front).
bool GatedServer::ServeInFront(Connection& c) {
  const bool last = stopping_ || c.served + 1 >= keep_alive_max_count_;
  bool closed = false;
  bool ok = false;
  t_body_too_slow = false;
  t_screened = false;
  t_request_start = Clock::now();
  const std::optional<std::size_t> end = RequestEnd(c.buf);
  {
    ConnectionStream stream(c, options_.limits, /*in_front=*/true);
    ok = process_request(stream, last, closed, nullptr);
    ok = stream.Flush() && ok && t_screened && end && stream.consumed() == *end;
  }
  ++c.served;
  served_in_front_.fetch_add(1, std::memory_order_relaxed);
  return ok && !closed && !last && !stopping_;
}

// The front answers the connection's next request itself (ServedInFront, not demoted).
bool GatedServer::FrontsNext(const Connection& c, Demotions& demoted) const {
  return c.unsent.empty() && c.HeaderComplete() && ServedInFront(c.buf, front_filter_) &&
         !Demoted(demoted, c.ip, Clock::now());
}

// ServeInFront, a strike for its address if it was slow, and the connection re-armed for its
// next request; false if it is to close now.
bool GatedServer::AnswerInFront(Connection& c, Demotions& demoted) {
  const auto start = Clock::now();
  const bool keep = ServeInFront(c);
  const auto now = Clock::now();
  if (now - start > kFrontSlow) Strike(demoted, c.ip, now);
  if (!keep && c.unsent.empty()) return false;
  c.close_after = !keep;
  c.started = !c.buf.empty();
  c.first_byte = now + std::chrono::seconds(keep_alive_timeout_sec_);
  c.header = now + std::chrono::seconds(options_.limits.header_timeout_s);
  return true;
}

std::unique_ptr<GatedServer::Connection> GatedServer::Serve(std::unique_ptr<Connection> c) {
  if (!c->unsent.empty()) {  // the rest of an answer served in the front, with the write timeout
    ConnectionStream stream(*c, options_.limits);
    const bool sent = stream.write(c->unsent.data(), c->unsent.size()) >= 0 && stream.Flush();
    c->unsent.clear();
    if (sent && !c->close_after && !stopping_) return c;
    Linger(std::move(c));
    return nullptr;
  }
  const bool last = stopping_ || c->served + 1 >= keep_alive_max_count_;
  bool closed = false;
  bool ok = false;
  t_body_too_slow = false;
  t_screened = false;
  t_request_start = Clock::now();
  const std::optional<std::size_t> end = RequestEnd(c->buf);  // the head is buffered (HeaderComplete)
  std::size_t consumed = 0;
  {
    ConnectionStream stream(*c, options_.limits);
    ok = process_request(stream, last, closed, nullptr);
    ok = stream.Flush() && ok;
    consumed = stream.consumed();
  }
  ++c->served;
  // The connection serves its next request only if this one's bytes were all read, no more and
  // no less, as its framing says: an answer httplib gave before the service's screening (414,
  // 416, 400), a body a route left unread (a GET's) or a body cut for arriving too slowly leave
  // bytes that must never be parsed as a request. Such connections close after the answer.
  if (ok && !closed && !last && !stopping_ && !t_body_too_slow && t_screened && end && consumed == *end) return c;
  Linger(std::move(c));
  return nullptr;
}

bool GatedServer::BodyTooSlow() { return t_body_too_slow; }
void GatedServer::NoteScreened() { t_screened = true; }
bool GatedServer::Screened() { return t_screened; }
Clock::time_point GatedServer::RequestStart() { return t_request_start; }

std::size_t WorkersPerAddress(const api::Options& o) {
  if (o.limits.max_client_workers > 0) return o.limits.max_client_workers;
  return static_cast<std::size_t>(std::max(1, o.threads / 4));
}

void GatedServer::Shutdown() {
  std::call_once(shutdown_once_, [this] {
    stopping_ = true;
    const char b = 1;
    [[maybe_unused]] auto n = ::write(wake_[1], &b, 1);
    if (front_.joinable()) front_.join();
    {
      std::unique_lock lock(pool_mutex_);
      const auto grace = std::chrono::duration<double>(options_.shutdown_grace_s);
      drained_ = idle_cv_.wait_for(lock, grace, [&] { return ready_.empty() && busy_ == 0; });
      pool_exit_ = true;
    }
    pool_cv_.notify_all();
  });
}

}  // namespace chaindyn::api
