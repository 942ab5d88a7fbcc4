#include "api/http/background.hpp"

#include <utility>

namespace chaindyn::api {

BackgroundPool::BackgroundPool(int threads, std::size_t max_queued) : max_queued_(max_queued) {
  for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { Loop(); });
}

BackgroundPool::~BackgroundPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
    queue_.clear();
  }
  wake_.notify_all();
  for (std::thread& t : threads_) t.join();
}

bool BackgroundPool::Post(const std::string& key, std::function<void()> task) {
  {
    std::lock_guard lock(mutex_);
    if (stop_ || threads_.empty() || queue_.size() >= max_queued_ || !keys_.insert(key).second) return false;
    queue_.push_back({key, std::move(task)});
  }
  wake_.notify_one();
  return true;
}

void BackgroundPool::WaitIdle() {
  std::unique_lock lock(mutex_);
  idle_.wait(lock, [this] { return (queue_.empty() && running_ == 0) || stop_; });
}

void BackgroundPool::Loop() {
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return stop_ || !queue_.empty(); });
    if (stop_) return;
    Task task = std::move(queue_.front());
    queue_.pop_front();
    ++running_;
    lock.unlock();
    try {
      task.run();
    } catch (...) {
      // speculative work: its failure is the foreground's to meet and report
    }
    task.run = nullptr;  // what the task holds is released outside the lock
    lock.lock();
    --running_;
    keys_.erase(task.key);
    if (queue_.empty() && running_ == 0) idle_.notify_all();
  }
}

}  // namespace chaindyn::api
