// api/endpoints/single_flight.hpp: one computation per key; joiners get the leader's value or exception.
#include "api/endpoints/single_flight.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

namespace chaindyn::api {
namespace {

// A gate the leader's computation waits at, so the joiners arrive while it runs.
struct Gate {
  std::mutex m;
  std::condition_variable cv;
  bool open = false;
  void Wait() {
    std::unique_lock lock(m);
    cv.wait(lock, [&] { return open; });
  }
  void Open() {
    std::lock_guard lock(m);
    open = true;
    cv.notify_all();
  }
};

TEST(SingleFlight, JoinersGetTheLeadersValueAndMakeRunsOnce) {
  SingleFlight<std::string> flights;
  Gate gate;
  std::atomic<int> made{0};
  std::vector<std::string> got(6);
  std::vector<std::thread> threads;
  threads.emplace_back([&] {
    got[0] = flights.Do("k", [&] {
      ++made;
      gate.Wait();
      return std::string("frame");
    });
  });
  while (made.load() == 0) std::this_thread::yield();  // the leader is inside make()
  for (int i = 1; i < 6; ++i)
    threads.emplace_back([&, i] { got[i] = flights.Do("k", [&] { ++made; return std::string("again"); }); });
  while (flights.joined() < 5) std::this_thread::yield();
  gate.Open();
  for (auto& t : threads) t.join();
  EXPECT_EQ(made.load(), 1);
  for (const auto& g : got) EXPECT_EQ(g, "frame");
  // The key is forgotten once the leader finished: the next call makes it afresh.
  EXPECT_EQ(flights.Do("k", [] { return std::string("later"); }), "later");
}

TEST(SingleFlight, TheLeadersExceptionReachesEveryJoiner) {
  SingleFlight<int> flights;
  Gate gate;
  std::atomic<bool> inside{false};
  std::atomic<int> thrown{0};
  std::vector<std::thread> threads;
  auto call = [&] {
    try {
      flights.Do("k", [&]() -> int {
        inside = true;
        gate.Wait();
        throw std::runtime_error("robot gone");
      });
    } catch (const std::runtime_error& e) {
      if (std::string(e.what()) == "robot gone") ++thrown;
    }
  };
  threads.emplace_back(call);
  while (!inside.load()) std::this_thread::yield();
  for (int i = 0; i < 3; ++i) threads.emplace_back(call);
  while (flights.joined() < 3) std::this_thread::yield();
  gate.Open();
  for (auto& t : threads) t.join();
  EXPECT_EQ(thrown.load(), 4);
  EXPECT_EQ(flights.Do("k", [] { return 7; }), 7);
}

TEST(SingleFlight, DifferentKeysDoNotWaitForEachOther) {
  SingleFlight<int> flights;
  Gate gate;
  std::atomic<bool> inside{false};
  std::thread leader([&] { flights.Do("a", [&] { inside = true; gate.Wait(); return 1; }); });
  while (!inside.load()) std::this_thread::yield();
  EXPECT_EQ(flights.Do("b", [] { return 2; }), 2);  // would hang if "b" waited for "a"
  EXPECT_EQ(flights.joined(), 0);
  gate.Open();
  leader.join();
}

// TryDo: with a call for the key running it returns nullopt at once (and joins nothing);
// otherwise it leads like Do, and a Do meanwhile joins it.
TEST(SingleFlight, TryDoGivesUpOnARunningKeyAndLeadsOtherwise) {
  SingleFlight<int> flights;
  Gate gate;
  std::atomic<bool> inside{false};
  std::atomic<int> made{0};
  std::thread leader([&] {
    flights.Do("a", [&] {
      inside = true;
      gate.Wait();
      return 1;
    });
  });
  while (!inside.load()) std::this_thread::yield();
  EXPECT_EQ(flights.TryDo("a", [&] { return ++made; }), std::nullopt);  // would hang if it waited
  EXPECT_EQ(made.load(), 0);
  EXPECT_EQ(flights.joined(), 0);
  gate.Open();
  leader.join();

  Gate second;
  inside = false;
  std::optional<int> tried;
  std::thread trier([&] {
    tried = flights.TryDo("a", [&] {
      inside = true;
      second.Wait();
      return 7;
    });
  });
  while (!inside.load()) std::this_thread::yield();
  std::thread joiner([&] { EXPECT_EQ(flights.Do("a", [] { return 8; }), 7); });
  while (flights.joined() == 0) std::this_thread::yield();
  second.Open();
  trier.join();
  joiner.join();
  EXPECT_EQ(tried, std::optional<int>(7));
}

}  // namespace
}  // namespace chaindyn::api
