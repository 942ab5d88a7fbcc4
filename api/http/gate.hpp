// chaindyn/api/http/gate.hpp — the HTTP server: cpp-httplib's parser and router behind a poll()
// front, so that idle, slow-sending (slowloris) and keep-alive connections hold no worker.
//
// httplib 0.11 gives every accepted connection a pool thread until it closes: N idle sockets
// hold N workers. Here httplib's accept loop hands each socket to one front thread, which
// poll()s all waiting connections and reads their bytes into a per-connection buffer. Only
// once a complete request header ("\r\n\r\n") is buffered does a worker take the connection
// and run httplib's request processing on a stream that replays the buffer, then reads the
// socket. After the answer a keep-alive connection goes back to the front.
//
// Small requests skip the hand-over: a single-state dynamics query or the health check whose
// header and body (<= 8 KiB) are wholly buffered is answered by the front thread itself, which
// never waits on the socket (what the socket does not take at once, a worker sends). The
// hand-over and the return cost two thread switches, most of such a request's CPU time on a
// busy core (docs/load.md: 46,000 against 30,000 req/s on one core). An address whose request
// held the front over 2 ms twice within 10 s is served by workers for the next 10 s.
//
// Deadlines in the front: a new or kept-alive connection must send its first byte within
// --keep-alive-timeout and its whole header within --header-timeout (408 and close
// otherwise); an address may have at most --max-client-connections connections waiting for
// their header (more get 429 and close), and at most --max-client-workers requests in a
// worker (its further requests wait in the front, unread). A body must arrive within
// --body-timeout plus its bytes / --min-body-rate (408 and close otherwise), so slow bodies hold
// a worker for a bounded time. Stop(): accepting ends, waiting connections close,
// requests in a worker get up to --shutdown-grace to finish.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <unordered_map>
#include <vector>

#include "api/http/http.hpp"
#include "api/limits.hpp"

namespace chaindyn::api {

// The workers one address may keep busy: --max-client-workers, or a quarter of --threads
// (at least 1) when it is 0, so that one client never holds them all.
std::size_t WorkersPerAddress(const api::Options& options);

class GatedServer : public httplib::Server {
 public:
  explicit GatedServer(const api::Options& options);
  ~GatedServer() override;
  GatedServer(const GatedServer&) = delete;
  GatedServer& operator=(const GatedServer&) = delete;

  // Binds host:port (port 0: any free port) with a listen backlog of `backlog`; returns the
  // port. The socket is made here, not by httplib: httplib 0.11 binds with SO_REUSEPORT, so a
  // second server on a port another process already serves would start without error and the
  // kernel would split the connections between them. Here the port must be free (SO_REUSEADDR
  // only, for TIME_WAIT leftovers): otherwise std::runtime_error "host:port is already in use".
  // httplib 0.11 would also listen with a backlog of 5 (compiled into Debian's library): a burst
  // of connects overflows it, and the connects past it wait for SYN or SYN-ACK retries (1 s,
  // 3 s, ...) before the front even sees them.
  int Bind(const std::string& host, int port, int backlog = 4096);

  // After listen_after_bind() returned: true if every request in flight finished within the
  // grace period, false if some were still running (the caller then exits without them).
  bool drained() const { return drained_; }
  // Whether a small, wholly buffered request on a cheap route (gate.cpp, ServedInFront) is
  // cheap enough for the front thread, from its path, Content-Type and body, decided before it
  // is answered: the service looks at the robot it names (a 500-joint robot's mass matrix takes
  // ~40 ms, which would stall every connection behind it). Unset: every such request is. Set
  // before listen; called on the front thread.
  using FrontFilter = std::function<bool(std::string_view path, std::string_view content_type, std::string_view body)>;
  void set_front_filter(FrontFilter f) { front_filter_ = std::move(f); }
  // Connections waiting in the front for a header (for tests and metrics).
  std::size_t waiting() const { return waiting_.load(); }
  // True while this thread answers a request whose body was cut for arriving too slowly
  // (--body-timeout, --min-body-rate): httplib then answers 400, which the service's error
  // handler turns into 408. Valid on a worker thread from the body read to the answer.
  static bool BodyTooSlow();
  // The service's screening of a request head (its pre-routing handler) calls NoteScreened();
  // an answer httplib gives before it (414 long URI, 416 unparsable Range, 400 on a malformed
  // request line or header) leaves Screened() false on this thread: the connection then closes
  // after the answer (lingering, below), so that no byte after the head (an unread body) is ever
  // parsed as a request. RequestStart(): when this thread began the request (its log duration).
  static void NoteScreened();
  static bool Screened();
  static std::chrono::steady_clock::time_point RequestStart();
  // Requests the front thread answered itself (gate.cpp, ServedInFront), for tests and metrics.
  std::uint64_t served_in_front() const { return served_in_front_.load(std::memory_order_relaxed); }
  // Workers inside a request (for tests and metrics).
  std::size_t busy() const {
    std::lock_guard lock(pool_mutex_);
    return busy_;
  }

  struct Connection;
  struct Demotion {
    int strikes = 0;  // requests that held the front too long, the last before `until`
    std::chrono::steady_clock::time_point until;
  };
  using Demotions = std::unordered_map<std::string, Demotion>;  // by address

 private:
  class Queue;
  // Called by httplib's accept loop (through Queue, on the accept thread) for each new socket.
  //
  // Overriding a private virtual is sound here because of how Debian's cpp-httplib 0.11.4 is
  // built, checked against /usr/include/httplib.h and libcpp-httplib.so.0.11.4:
  // - C++ lets a derived class override a virtual whatever its access; `override` makes the
  //   compiler check the signature against the header's `virtual bool
  //   process_and_close_socket(socket_t)` (SSLServer overrides it the same way).
  // - The library is compiled (the header only declares), so what matters is that its code
  //   calls through the vtable: Server's vtable is {~Server, ~Server (deleting), is_valid,
  //   process_and_close_socket}, and the task listen_internal() enqueues for each accepted
  //   socket is a lambda whose body loads this->vptr and tail-jumps through slot 3 (offset
  //   0x18), never a direct call (objdump -d of the .so: no call site names the function).
  //   Our class is compiled from the same header with the same -D flags (pkg-config's), so
  //   its vtable has the same layout.
  // - listen_internal() ignores the return value and does nothing with the socket after the
  //   task: closing it is ours (~Connection). Before the task it sets SO_RCVTIMEO/SO_SNDTIMEO
  //   from the read/write timeouts; the front reads with MSG_DONTWAIT, so they bound only the
  //   workers' blocking calls.
  // - What we call instead, `process_request(strm, close, closed, nullptr)`, is protected and
  //   is exactly what the library's own process_and_close_socket calls per request (with a
  //   null setup callback), on any Stream: ours replays the front's buffer, then the socket.
  // If another httplib build stopped dispatching through this slot, connections would bypass
  // the front: tests/api/gate_test.cpp (Gate.*: waiting() counts, 408, 429) then fails.
  bool process_and_close_socket(socket_t sock) override;
  void FrontLoop();
  void Admit(std::unique_ptr<Connection> c);        // a connection enters (or returns to) the front
  // A connection the server closes after an answer: its write side shut down, then the front
  // reads and discards what the client still sends (an unread body) for at most kLingerTime and
  // kLingerBytes before closing. Closing with unread bytes in the socket makes the kernel send a
  // reset, which can destroy the answer before the client reads it (an early 413).
  void Linger(std::unique_ptr<Connection> c);
  // A worker: one request, httplib's processing (or the rest of an answer the front could not
  // send at once); returns the connection if it stays open.
  std::unique_ptr<Connection> Serve(std::unique_ptr<Connection> c);
  bool ServeInFront(Connection& c);  // the front thread: a small request, all buffered (gate.cpp)
  bool FrontsNext(const Connection& c, Demotions& demoted) const;
  bool AnswerInFront(Connection& c, Demotions& demoted);
  void WorkerLoop();
  void Shutdown();                                  // from Queue::shutdown(): end front, drain workers

  const api::Options options_;
  FrontFilter front_filter_;
  std::atomic<bool> stopping_{false};
  std::atomic<std::size_t> waiting_{0};
  std::atomic<std::uint64_t> served_in_front_{0};
  bool drained_ = true;
  int wake_[2] = {-1, -1};  // self-pipe: new or returning connections, stop

  std::mutex front_mutex_;
  std::vector<std::unique_ptr<Connection>> incoming_;  // handed to the front thread
  std::thread front_;

  mutable std::mutex pool_mutex_;
  std::condition_variable pool_cv_, idle_cv_;
  std::deque<std::unique_ptr<Connection>> ready_;  // complete header, waiting for a worker
  std::size_t busy_ = 0;
  std::map<std::string, std::size_t> busy_by_address_;  // workers busy per client address
  bool pool_exit_ = false;
  std::once_flag shutdown_once_;
  std::vector<std::thread> workers_;
};

}  // namespace chaindyn::api
