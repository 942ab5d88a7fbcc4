// BackgroundPool: tasks run off the caller's thread; a key queued or running is not queued
// twice, a full queue drops, a throwing task does not stop the pool, and the destructor drops
// what is queued but finishes what runs.
#include "api/http/background.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <stdexcept>
#include <thread>

namespace chaindyn::api {
namespace {

TEST(BackgroundPool, RunsTasksOffTheCallersThread) {
  BackgroundPool pool(2, 8);
  std::atomic<int> ran{0};
  std::thread::id where;
  ASSERT_TRUE(pool.Post("a", [&] {
    where = std::this_thread::get_id();
    ++ran;
  }));
  ASSERT_TRUE(pool.Post("b", [&] { ++ran; }));
  pool.WaitIdle();
  EXPECT_EQ(ran.load(), 2);
  EXPECT_NE(where, std::this_thread::get_id());
}

TEST(BackgroundPool, AKeyQueuedOrRunningIsDroppedAndAFullQueueDrops) {
  BackgroundPool pool(1, 2);
  std::promise<void> release;
  std::shared_future<void> go = release.get_future().share();
  std::promise<void> started;
  std::atomic<int> ran{0};
  ASSERT_TRUE(pool.Post("running", [&, go] {
    started.set_value();
    go.wait();
    ++ran;
  }));
  started.get_future().wait();
  EXPECT_FALSE(pool.Post("running", [&] { ++ran; }));  // running
  EXPECT_TRUE(pool.Post("q1", [&] { ++ran; }));
  EXPECT_FALSE(pool.Post("q1", [&] { ++ran; }));  // queued
  EXPECT_TRUE(pool.Post("q2", [&] { ++ran; }));
  EXPECT_FALSE(pool.Post("q3", [&] { ++ran; }));  // the queue holds 2
  release.set_value();
  pool.WaitIdle();
  EXPECT_EQ(ran.load(), 3);
  EXPECT_TRUE(pool.Post("running", [&] { ++ran; }));  // finished keys may come again
  pool.WaitIdle();
  EXPECT_EQ(ran.load(), 4);
}

TEST(BackgroundPool, AThrowingTaskDoesNotStopThePool) {
  BackgroundPool pool(1, 4);
  std::atomic<int> ran{0};
  ASSERT_TRUE(pool.Post("throws", [] { throw std::runtime_error("speculative work failed"); }));
  ASSERT_TRUE(pool.Post("after", [&] { ++ran; }));
  pool.WaitIdle();
  EXPECT_EQ(ran.load(), 1);
}

TEST(BackgroundPool, TheDestructorFinishesWhatRunsAndDropsWhatIsQueued) {
  std::atomic<int> finished{0}, queued_ran{0};
  {
    BackgroundPool pool(1, 4);
    std::promise<void> started;
    ASSERT_TRUE(pool.Post("slow", [&] {
      started.set_value();
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      ++finished;
    }));
    ASSERT_TRUE(pool.Post("queued", [&] { ++queued_ran; }));
    started.get_future().wait();
  }
  EXPECT_EQ(finished.load(), 1);
  EXPECT_EQ(queued_ran.load(), 0);
}

TEST(BackgroundPool, WithoutThreadsNothingIsQueued) {
  BackgroundPool pool(0, 4);
  EXPECT_FALSE(pool.Post("a", [] {}));
  pool.WaitIdle();
}

}  // namespace
}  // namespace chaindyn::api
