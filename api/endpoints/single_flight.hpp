// chaindyn/api/endpoints/single_flight.hpp — one computation per key at a time: callers asking for a key
// whose value is being made wait for that one result instead of making it again.
//
// Used for the frames of a stored simulation: two viewers fetching the same cold frame draw it
// once (a frame costs ~10 ms of CPU, the wait costs none). The value (or the exception) of the
// leader is handed to every caller that joined while it ran; the key is forgotten when the
// leader finishes, so a later caller starts afresh (the result is expected to be cached
// elsewhere, e.g. on disk, by then).
#pragma once

#include <functional>
#include <future>
#include <map>
#include <mutex>
#include <optional>
#include <string>

namespace chaindyn::api {

template <typename T>
class SingleFlight {
 public:
  // make() runs on the calling thread if no call for `key` is running; otherwise the caller
  // waits for the running one. Returns the value, or rethrows what make() threw.
  T Do(const std::string& key, const std::function<T()>& make) {
    std::promise<T> promise;
    std::shared_future<T> result;
    {
      std::lock_guard lock(mutex_);
      auto [it, leader] = running_.try_emplace(key);
      if (leader) {
        it->second = promise.get_future().share();
      } else {
        result = it->second;
        ++joined_;
      }
    }
    if (result.valid()) return result.get();
    return Lead(key, promise, make);
  }

  // As Do, but a caller that finds a call for `key` running gets nullopt at once instead of
  // waiting for it (work that is only worth doing if nobody is doing it).
  std::optional<T> TryDo(const std::string& key, const std::function<T()>& make) {
    std::promise<T> promise;
    {
      std::lock_guard lock(mutex_);
      auto [it, leader] = running_.try_emplace(key);
      if (!leader) return std::nullopt;
      it->second = promise.get_future().share();
    }
    return Lead(key, promise, make);
  }

  // How many calls waited for another's result (metrics and tests).
  long joined() const {
    std::lock_guard lock(mutex_);
    return joined_;
  }

 private:
  // The leader's part: make the value and hand it (or the exception) to every joiner.
  // The key is forgotten before the value is published: a joiner already holds the future,
  // a caller arriving after Finish starts afresh (and finds the leader's cached result).
  T Lead(const std::string& key, std::promise<T>& promise, const std::function<T()>& make) {
    try {
      T value = make();
      Finish(key);
      promise.set_value(value);
      return value;
    } catch (...) {
      Finish(key);
      promise.set_exception(std::current_exception());
      throw;
    }
  }

  void Finish(const std::string& key) {
    std::lock_guard lock(mutex_);
    running_.erase(key);
  }

  mutable std::mutex mutex_;
  std::map<std::string, std::shared_future<T>> running_;
  long joined_ = 0;
};

}  // namespace chaindyn::api
