// chaindyn/api/gate.hpp — the HTTP server: cpp-httplib's parser and router behind a poll()
// front, so that idle, slow-sending (slowloris) and keep-alive connections hold no worker.
//
// httplib 0.11 gives every accepted connection a pool thread until it closes: N idle sockets
// hold N workers. Here httplib's accept loop hands each socket to one front thread, which
// poll()s all waiting connections and reads their bytes into a per-connection buffer. Only
// once a complete request header ("\r\n\r\n") is buffered does a worker take the connection
// and run httplib's request processing on a stream that replays the buffer, then reads the
// socket. After the answer a keep-alive connection goes back to the front.
//
// Deadlines in the front: a new or kept-alive connection must send its first byte within
// --keep-alive-timeout and its whole header within --header-timeout (408 and close
// otherwise); an address may have at most --max-client-connections connections waiting for
// their header (more get 429 and close), and at most --max-client-workers requests in a
// worker (its further requests wait in the front, unread). Stop(): accepting ends, waiting connections close,
// requests in a worker get up to --shutdown-grace to finish.
#pragma once

#include "api/http.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "api/limits.hpp"

namespace chaindyn::api {

class GatedServer : public httplib::Server {
 public:
  explicit GatedServer(const api::Options& options);
  ~GatedServer() override;
  GatedServer(const GatedServer&) = delete;
  GatedServer& operator=(const GatedServer&) = delete;

  // After listen_after_bind() returned: true if every request in flight finished within the
  // grace period, false if some were still running (the caller then exits without them).
  bool drained() const { return drained_; }
  // Connections waiting in the front for a header (for tests and metrics).
  std::size_t waiting() const { return waiting_.load(); }

  struct Connection;

 private:
  class Queue;
  // Called by httplib's accept loop (through Queue, on the accept thread) for each new socket.
  bool process_and_close_socket(socket_t sock) override;
  void FrontLoop();
  void Admit(std::unique_ptr<Connection> c);        // a connection enters (or returns to) the front
  void Serve(std::unique_ptr<Connection> c);        // a worker: one request, httplib's processing
  void WorkerLoop();
  void Shutdown();                                  // from Queue::shutdown(): end front, drain workers

  const api::Options options_;
  std::atomic<bool> stopping_{false};
  std::atomic<std::size_t> waiting_{0};
  bool drained_ = true;
  int wake_[2] = {-1, -1};  // self-pipe: new or returning connections, stop

  std::mutex front_mutex_;
  std::vector<std::unique_ptr<Connection>> incoming_;  // handed to the front thread
  std::thread front_;

  std::mutex pool_mutex_;
  std::condition_variable pool_cv_, idle_cv_;
  std::deque<std::unique_ptr<Connection>> ready_;  // complete header, waiting for a worker
  std::size_t busy_ = 0;
  std::map<std::string, std::size_t> busy_by_address_;  // workers busy per client address
  bool pool_exit_ = false;
  std::once_flag shutdown_once_;
  std::vector<std::thread> workers_;
};

}  // namespace chaindyn::api
