// chaindyn/api/http/background.hpp — a few threads for work nobody waits for (the frames drawn ahead
// of a viewer), with a bounded queue of keyed tasks.
//
// Post() never blocks: a task whose key is queued or running already, or one that finds the
// queue full, is dropped (the work is speculative: dropping it only costs the speed-up it
// would have bought). The destructor drops what is queued and joins the threads after their
// running tasks finish, so a task may use whatever outlives the pool. A task's exception is
// swallowed: nobody waits for its outcome.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace chaindyn::api {

class BackgroundPool {
 public:
  BackgroundPool(int threads, std::size_t max_queued);
  ~BackgroundPool();
  BackgroundPool(const BackgroundPool&) = delete;
  BackgroundPool& operator=(const BackgroundPool&) = delete;

  // Queues `task` under `key`; false when dropped (key queued or running, or the queue full).
  bool Post(const std::string& key, std::function<void()> task);
  // Blocks until nothing is queued or running (tests).
  void WaitIdle();

  std::size_t threads() const { return threads_.size(); }

 private:
  void Loop();

  struct Task {
    std::string key;
    std::function<void()> run;
  };
  const std::size_t max_queued_;
  std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::deque<Task> queue_;
  std::set<std::string> keys_;  // queued or running
  int running_ = 0;
  bool stop_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace chaindyn::api
