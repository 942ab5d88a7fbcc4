// The result store's retention contract (api/storage/store.hpp): a result is fetchable until the
// expiry it was given, never evicted before; expired results answer "expired" and are
// deleted by the sweep; the store is bounded and refuses (StorageFull) rather than evicts;
// replicas sharing the folder see each other's results and deletions; crash debris goes.
// A fake clock drives expiry; it starts at the real time so file mtimes agree with it.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>

#include "api/storage/atomic_file.hpp"
#include "api/storage/store.hpp"
#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

namespace fs = std::filesystem;

std::int64_t RealNow() {
  return std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

struct Clock {
  std::int64_t now = RealNow();
  std::function<std::int64_t()> fn() {
    return [this] { return now; };
  }
};

StoredSimulation Result(int rows, int n = 2) {
  StoredSimulation s;
  s.id = RandomHex(16);
  s.robot = "r";
  s.urdf = "<robot name=\"r\"/>";
  s.joints.assign(static_cast<std::size_t>(n), "j");
  s.dt = 1e-3;
  s.steps = rows - 1;
  s.integrator = "rk4";
  s.frame_count = 3;
  for (int r = 0; r < rows; ++r) {
    s.t.push_back(r * 1e-3);
    s.energy.push_back(1.0 + r);
  }
  s.q = MatrixXd::Random(rows, n);
  s.qd = MatrixXd::Random(rows, n);
  s.qdd = MatrixXd::Random(rows, n);
  s.tau = MatrixXd::Random(rows, n);
  return s;
}

// Bytes one result of `rows` takes on disk (trajectory + meta), measured by saving one.
std::uint64_t DiskBytes(int rows) {
  const fs::path dir = TempDir("store-size");
  ResultStore st(dir, StoreOptions{});
  StoredSimulation s = Result(rows);
  st.Save(s);
  return st.usage().bytes;
}

TEST(ResultStore, FetchableUntilItsExpiryThenExpiredThenDeleted) {
  Clock clock;
  const fs::path dir = TempDir("store-ttl");
  StoreOptions o;
  o.ttl_s = 100;
  o.now = clock.fn();
  ResultStore st(dir, o);
  st.Start();
  StoredSimulation s = Result(50);
  st.Save(s);
  EXPECT_EQ(s.created, clock.now);
  EXPECT_EQ(s.expires, clock.now + 100);

  clock.now = s.expires - 1;  // the last second it was promised
  ResultStore::Found f;
  SimulationPtr got = st.Load(s.id, &f);
  ASSERT_TRUE(got);
  EXPECT_EQ(f, ResultStore::Found::kYes);
  EXPECT_EQ(got->q, s.q);
  EXPECT_EQ(st.Sweep(), 0u);  // nothing is due
  EXPECT_TRUE(fs::exists(dir / "simulations" / s.id));

  // A second store (a restart, or another replica) reads it from disk with its expiry.
  {
    ResultStore other(dir, o);
    SimulationPtr again = other.Load(s.id, &f);
    ASSERT_TRUE(again);
    EXPECT_EQ(again->expires, s.expires);
    EXPECT_EQ(again->tau, s.tau);
  }

  clock.now = s.expires;
  std::int64_t at = 0;
  EXPECT_FALSE(st.Load(s.id, &f, &at));
  EXPECT_EQ(f, ResultStore::Found::kExpired);
  EXPECT_EQ(at, s.expires);
  EXPECT_EQ(st.Sweep(), 1u);
  EXPECT_FALSE(fs::exists(dir / "simulations" / s.id));
  EXPECT_FALSE(st.Load(s.id, &f));
  EXPECT_EQ(f, ResultStore::Found::kNo);
  EXPECT_EQ(st.usage().results, 0u);
  EXPECT_EQ(st.usage().bytes, 0u);
  EXPECT_EQ(st.usage().expired_total, 1u);
  for (const auto& e : fs::directory_iterator(dir / "simulations")) ADD_FAILURE() << "left behind: " << e.path();
}

TEST(ResultStore, FullStoreRefusesInsteadOfEvictingLiveResults) {
  Clock clock;
  const fs::path dir = TempDir("store-full");
  const std::uint64_t one = DiskBytes(200);
  StoreOptions o;
  o.ttl_s = 100;
  o.max_bytes = 2 * one + one / 2;  // room for two
  o.now = clock.fn();
  ResultStore st(dir, o);
  st.Start();
  StoredSimulation a = Result(200), b = Result(200), c = Result(200);
  st.Save(a);
  clock.now += 10;
  st.Save(b);
  clock.now += 10;
  try {
    st.Save(c);
    FAIL() << "a third result fitted into room for two";
  } catch (const StorageFull& e) {
    EXPECT_EQ(e.retry_after_s, a.expires - clock.now);  // until the first one expires: 80 s
    EXPECT_NE(std::string(e.what()).find("--max-result-bytes"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "simulations" / c.id));
  // Both live results are intact.
  EXPECT_TRUE(st.Load(a.id));
  EXPECT_TRUE(st.Load(b.id));
  EXPECT_EQ(st.usage().results, 2u);

  // Once the first has expired, the save sweeps it and fits.
  clock.now = a.expires;
  StoredSimulation c2 = Result(200);
  st.Save(c2);
  ResultStore::Found f;
  EXPECT_FALSE(st.Load(a.id, &f));
  EXPECT_NE(f, ResultStore::Found::kYes);
  EXPECT_TRUE(st.Load(b.id));
  EXPECT_TRUE(st.Load(c2.id));
  EXPECT_LE(st.usage().bytes, o.max_bytes);
}

// n bytes shaped as a whole PNG (signature, filler, the IEND chunk): what ReadFrame accepts.
std::string FakePng(std::size_t n, char fill) {
  const std::string signature("\x89PNG\r\n\x1a\n", 8), iend("\0\0\0\0IEND\xae\x42\x60\x82", 12);
  return signature + std::string(n - signature.size() - iend.size(), fill) + iend;
}

TEST(ResultStore, FramesCountTowardsTheBoundAndAreNotCachedWhenFull) {
  Clock clock;
  const fs::path dir = TempDir("store-frames");
  const std::uint64_t one = DiskBytes(100);
  StoreOptions o;
  o.max_bytes = one + 1500;
  o.now = clock.fn();
  ResultStore st(dir, o);
  StoredSimulation s = Result(100);
  st.Save(s);
  EXPECT_TRUE(st.WriteFrame(s.id, 0, FakePng(1000, 'x')));
  EXPECT_EQ(st.usage().bytes, one + 1000);
  EXPECT_FALSE(st.WriteFrame(s.id, 1, FakePng(1000, 'y')));  // would exceed the bound: served, not cached
  std::string png;
  EXPECT_TRUE(st.ReadFrame(s.id, 0, png));
  EXPECT_EQ(png, FakePng(1000, 'x'));
  EXPECT_FALSE(st.ReadFrame(s.id, 1, png));
  EXPECT_EQ(st.usage().bytes, one + 1000);
  // A rescan (as after a restart) counts the same bytes from the folder.
  ResultStore again(dir, o);
  again.Start();
  EXPECT_EQ(again.usage().results, 1u);
  EXPECT_EQ(again.usage().bytes, one + 1000);
}

TEST(ResultStore, ReplicasSeeEachOthersResultsAndDeletions) {
  Clock clock;
  const fs::path dir = TempDir("store-replicas");
  StoreOptions o;
  o.ttl_s = 50;
  o.now = clock.fn();
  ResultStore a(dir, o), b(dir, o);
  a.Start();
  b.Start();
  StoredSimulation s = Result(30);
  a.Save(s);
  EXPECT_EQ(b.usage().results, 0u);
  b.Sweep();
  EXPECT_EQ(b.usage().results, 1u);
  EXPECT_EQ(b.usage().bytes, a.usage().bytes);
  ASSERT_TRUE(b.Load(s.id));  // parsed and cached by b
  clock.now = s.expires;
  EXPECT_EQ(a.Sweep(), 1u);  // a deletes it ...
  ResultStore::Found f;
  EXPECT_FALSE(b.Load(s.id, &f));  // ... b knows it expired, even with a parsed copy cached
  EXPECT_EQ(f, ResultStore::Found::kExpired);
  EXPECT_EQ(b.Sweep(), 0u);  // nothing left for b to delete
  EXPECT_EQ(b.usage().results, 0u);
  EXPECT_EQ(b.usage().bytes, 0u);
}

TEST(ResultStore, ResultsWithoutAnExpiryGetOneFromTheirFileTimeAndDebrisIsRemoved) {
  Clock clock;
  const fs::path dir = TempDir("store-debris");
  StoreOptions o;
  o.ttl_s = 7200;
  o.now = clock.fn();
  StoredSimulation s = Result(10);
  {
    ResultStore st(dir, o);
    st.Save(s);
  }
  // A result written before results had an expiry (no "created"/"expires" in meta.json).
  const fs::path meta = dir / "simulations" / s.id / "meta.json";
  std::string text;
  ASSERT_TRUE(ReadFile(meta, text));
  auto m = nlohmann::json::parse(text);
  m.erase("created");
  m.erase("expires");
  std::ofstream(meta, std::ios::trunc) << m.dump();
  // Crash debris: an interrupted delete, an old and a fresh temp folder, a folder without meta.
  const fs::path sims = dir / "simulations";
  fs::create_directories(sims / ".trash-x" / "frames");
  fs::create_directories(sims / ".tmp-old");
  fs::create_directories(sims / ".tmp-fresh");
  const std::string orphan(32, 'a');
  fs::create_directories(sims / orphan / "frames");
  const auto two_hours_ago = fs::file_time_type::clock::now() - std::chrono::hours(2);
  fs::last_write_time(sims / ".tmp-old", two_hours_ago);
  fs::last_write_time(sims / ".trash-x" / "frames", two_hours_ago);
  fs::last_write_time(sims / ".trash-x", two_hours_ago);
  fs::last_write_time(sims / orphan, two_hours_ago);

  ResultStore st(dir, o);
  st.Start();
  EXPECT_FALSE(fs::exists(sims / ".trash-x"));
  EXPECT_FALSE(fs::exists(sims / ".tmp-old"));
  EXPECT_TRUE(fs::exists(sims / ".tmp-fresh"));  // maybe another replica's write in progress
  EXPECT_FALSE(fs::exists(sims / orphan));
  SimulationPtr got = st.Load(s.id);
  ASSERT_TRUE(got);
  EXPECT_NEAR(static_cast<double>(got->expires), static_cast<double>(clock.now + o.ttl_s), 5.0);
  clock.now += o.ttl_s + 5;
  EXPECT_EQ(st.Sweep(), 1u);
  EXPECT_FALSE(fs::exists(sims / s.id));
}

TEST(ResultStore, MemoryModeKeepsEveryLiveResultAndIsBounded) {
  Clock clock;
  StoreOptions o;
  o.ttl_s = 10;
  o.memory_cache = 1;  // the LRU of parsed disk results: must not evict memory-mode results
  o.now = clock.fn();
  {
    ResultStore st({}, o);
    std::vector<StoredSimulation> all;
    for (int i = 0; i < 20; ++i) {
      all.push_back(Result(20));
      st.Save(all.back());
    }
    for (const auto& s : all) EXPECT_TRUE(st.Load(s.id)) << s.id;
    clock.now += 10;
    EXPECT_EQ(st.Sweep(), 20u);
    EXPECT_EQ(st.usage().results, 0u);
    EXPECT_EQ(st.usage().bytes, 0u);
  }
  o.max_bytes = 1;  // nothing fits
  ResultStore tiny({}, o);
  StoredSimulation s = Result(5);
  EXPECT_THROW(tiny.Save(s), StorageFull);
  EXPECT_FALSE(tiny.Load(s.id));
}

TEST(ResultStore, ZeroTtlKeepsResultsForever) {
  Clock clock;
  StoreOptions o;
  o.ttl_s = 0;
  o.now = clock.fn();
  ResultStore st(TempDir("store-forever"), o);
  StoredSimulation s = Result(5);
  st.Save(s);
  EXPECT_EQ(s.expires, 0);
  clock.now += 100LL * 365 * 86400;
  EXPECT_EQ(st.Sweep(), 0u);
  EXPECT_TRUE(st.Load(s.id));
}

TEST(ResultStore, Rfc3339IsUtc) {
  EXPECT_EQ(Rfc3339(0), "1970-01-01T00:00:00Z");
  EXPECT_EQ(Rfc3339(1796342400), "2026-12-04T00:00:00Z");
}

}  // namespace
}  // namespace chaindyn::api::test
