// Simulation jobs through the real server: "async": true, GET while running and when done,
// GET /simulations (newest first, pages), DELETE (cancel / delete, then 404), ?fields=, the
// queue bound (429), and a job whose server was killed (-9) reads failed on another replica.
#include "api/storage/jobs.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <fstream>
#include <functional>

#include "test_server.hpp"

namespace chaindyn::api::test {
namespace {

using nlohmann::json;

json Swing(int steps) {
  return {{"robot", "planar2r"}, {"q0", {0.8, -0.4}}, {"qd0", {0.0, 0.5}}, {"dt", 1e-4},     {"steps", steps},
          {"integrator", "rk4"}, {"gravity", {0, -9.81, 0}}, {"joint_limits", "ignore"}};
}

json Send(httplib::Client& c, const std::string& method, const std::string& path, const json& body, int expect,
          httplib::Headers* headers = nullptr) {
  httplib::Result r = method == "POST"     ? c.Post(path, body.dump(), "application/json")
                      : method == "DELETE" ? c.Delete(path)
                                           : c.Get(path);
  EXPECT_TRUE(r) << method << " " << path;
  if (!r) return json();
  EXPECT_EQ(r->status, expect) << method << " " << path << ": " << r->body.substr(0, 400);
  if (headers) *headers = r->headers;
  return r->body.empty() ? json() : json::parse(r->body);
}

// Polls GET /simulations/{id} until `done(answer)` or ~timeout.
json Until(httplib::Client& c, const std::string& id, const std::function<bool(const json&)>& done, double timeout_s) {
  json a;
  for (int i = 0; i < static_cast<int>(timeout_s * 100); ++i) {
    a = Send(c, "GET", "/simulations/" + id, {}, 200);
    if (done(a)) return a;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return a;
}

Limits JobLimits(int max_jobs, std::size_t queued, double lease_s) {
  Limits l;
  l.max_jobs = max_jobs;
  l.max_queued_jobs = queued;
  l.job_lease_s = lease_s;
  return l;
}

// Waits up to timeout_s for `cond`, polling every millisecond.
bool WaitFor(const std::function<bool()>& cond, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!cond()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

// The pool itself (no server): with one worker, every submitted job starts at once, also
// while the heartbeat thread waits for its next beat, and a cancelled job frees the worker
// for the next one. The lease (60 s: a beat every 5 s) is far longer than the waits here,
// so no job can be started by a wake-up meant for the heartbeat.
TEST(JobQueue, EveryJobStartsAtOnceAndACancelledJobFreesTheWorker) {
  JobOptions o;
  o.max_jobs = 1;
  o.max_queued = 4;
  o.lease_s = 60;
  JobQueue jobs({}, o);
  for (int round = 0; round < 20; ++round) {
    const std::string id = "job" + std::to_string(round);
    JobInfo info;
    info.id = id;
    std::atomic<bool> started{false}, saw_cancel{false};
    ASSERT_TRUE(jobs.Submit(info, [&](JobControl& control) {
      started = true;
      while (!control.cancelled) std::this_thread::sleep_for(std::chrono::microseconds(100));
      saw_cancel = true;
      throw JobCancelled();
    }));
    ASSERT_TRUE(WaitFor([&] { return started.load(); }, 2)) << "round " << round << ": the job stayed queued";
    EXPECT_EQ(jobs.Find(id)->status, "running");
    EXPECT_TRUE(jobs.Remove(id));
    EXPECT_FALSE(jobs.Find(id));
    ASSERT_TRUE(WaitFor([&] { return saw_cancel.load(); }, 2)) << "round " << round;
  }
}

TEST(Jobs, AsyncAnswers202ThenTheSameResultAsASynchronousRun) {
  TestServer server(TestRobotsDir(), TempDir("data-jobs"), JobLimits(2, 8, 10));
  auto c = server.Client();
  json body = Swing(3000);
  const json sync = Send(c, "POST", "/simulate", body, 200);
  EXPECT_EQ(sync["status"], "done");
  body["async"] = true;
  httplib::Headers h;
  const json queued = Send(c, "POST", "/simulate", body, 202, &h);
  ASSERT_TRUE(queued["id"].is_string());
  const std::string id = queued["id"];
  EXPECT_EQ(queued["status"], "queued");
  EXPECT_EQ(queued["url"], "/simulations/" + id);
  auto loc = h.find("Location");
  ASSERT_NE(loc, h.end());
  EXPECT_EQ(loc->second, "/simulations/" + id);
  const json done = Until(c, id, [](const json& a) { return a["status"] == "done"; }, 30);
  ASSERT_EQ(done["status"], "done") << done.dump().substr(0, 300);
  EXPECT_EQ(done["q"], sync["q"]);  // the same integration, bit for bit
  EXPECT_EQ(done["energy"], sync["energy"]);
  // ?fields=t,q: only those arrays.
  const json some = Send(c, "GET", "/simulations/" + id + "?fields=t,q", {}, 200);
  EXPECT_EQ(some["t"], sync["t"]);
  EXPECT_EQ(some["q"], sync["q"]);
  EXPECT_FALSE(some.contains("qd"));
  EXPECT_FALSE(some.contains("tau"));
  EXPECT_FALSE(some.contains("energy"));
  const json bad = Send(c, "GET", "/simulations/" + id + "?fields=t,velocity", {}, 400);
  EXPECT_NE(bad["detail"].get<std::string>().find("velocity"), std::string::npos);
}

// One worker: the job runs and reports progress, DELETE cancels it, and the worker takes the
// next job at once.
TEST(Jobs, RunningJobReportsProgressAndDeleteCancelsIt) {
  TestServer server(TestRobotsDir(), TempDir("data-jobs"), JobLimits(1, 8, 10));
  auto c = server.Client();
  json body = Swing(1000000);  // seconds of work: cancelled long before it ends
  body["async"] = true;
  const std::string id = Send(c, "POST", "/simulate", body, 202)["id"];
  const json running =
      Until(c, id, [](const json& a) { return a["status"] == "running" && a["progress"].get<double>() > 0; }, 20);
  ASSERT_EQ(running["status"], "running");
  const double p = running["progress"].get<double>();
  EXPECT_GT(p, 0);
  EXPECT_LT(p, 1);
  EXPECT_EQ(running["robot"], "planar2r");
  EXPECT_EQ(running["steps"], 1000000);
  Send(c, "DELETE", "/simulations/" + id, {}, 204);
  Send(c, "GET", "/simulations/" + id, {}, 404);
  Send(c, "DELETE", "/simulations/" + id, {}, 404);
  // The worker is free again: the next job runs to the end.
  body["steps"] = 100;
  const std::string next = Send(c, "POST", "/simulate", body, 202)["id"];
  EXPECT_EQ(Until(c, next, [](const json& a) { return a["status"] == "done"; }, 20)["status"], "done");
  // A deleted result is gone for good.
  Send(c, "DELETE", "/simulations/" + next, {}, 204);
  Send(c, "GET", "/simulations/" + next, {}, 404);
}

TEST(Jobs, QueueBoundAnswers429) {
  TestServer server(TestRobotsDir(), TempDir("data-jobs"), JobLimits(1, 1, 10));
  auto c = server.Client();
  json body = Swing(1000000);
  body["async"] = true;
  const std::string a = Send(c, "POST", "/simulate", body, 202)["id"];
  ASSERT_EQ(Until(c, a, [](const json& x) { return x["status"] == "running"; }, 20)["status"], "running");
  const std::string b = Send(c, "POST", "/simulate", body, 202)["id"];  // waits in the queue
  EXPECT_EQ(Send(c, "GET", "/simulations/" + b, {}, 200)["status"], "queued");
  httplib::Headers h;
  const json full = Send(c, "POST", "/simulate", body, 429, &h);
  EXPECT_NE(full["detail"].get<std::string>().find("--max-jobs"), std::string::npos);
  EXPECT_NE(h.find("Retry-After"), h.end());
  Send(c, "DELETE", "/simulations/" + b, {}, 204);
  Send(c, "DELETE", "/simulations/" + a, {}, 204);
}

// One client fills only its share of the queue (--max-client-queued-jobs), and a free worker
// takes the next client's job before the first client's next one (round robin between clients).
TEST(Jobs, EachClientHasAShareOfTheQueueAndTheirJobsAlternate) {
  const auto dir = TempDir("data-jobs-fair");
  std::ofstream(dir / "keys.txt") << "alice-key-0001 alice\nbob-key-00002 bob\n";
  Options o = TestServer::MakeOptions(TestRobotsDir(), dir / "data", JobLimits(1, 8, 10));
  o.limits.max_client_queued_jobs = 2;
  o.api_keys_file = dir / "keys.txt";
  TestServer server(o);
  auto alice = server.Client(), bob = server.Client();
  alice.set_default_headers({{"X-API-Key", "alice-key-0001"}});
  bob.set_default_headers({{"X-API-Key", "bob-key-00002"}});
  json body = Swing(1000000);
  body["async"] = true;
  const std::string a1 = Send(alice, "POST", "/simulate", body, 202)["id"];
  ASSERT_EQ(Until(
                alice, a1, [](const json& x) { return x["status"] == "running"; }, 20)["status"],
            "running");
  const std::string a2 = Send(alice, "POST", "/simulate", body, 202)["id"];
  const std::string a3 = Send(alice, "POST", "/simulate", body, 202)["id"];
  const json full = Send(alice, "POST", "/simulate", body, 429);  // its third waiting job
  EXPECT_NE(full["detail"].get<std::string>().find("--max-client-queued-jobs"), std::string::npos) << full.dump();
  EXPECT_EQ(full["limit"]["name"], "max-client-queued-jobs");
  const std::string b1 = Send(bob, "POST", "/simulate", body, 202)["id"];  // the queue has room for others
  Send(alice, "DELETE", "/simulations/" + a1, {}, 204);
  // The worker is free: Bob's job runs next, though Alice's two were queued before it.
  EXPECT_EQ(Until(
                bob, b1, [](const json& x) { return x["status"] == "running"; }, 20)["status"],
            "running");
  EXPECT_EQ(Send(alice, "GET", "/simulations/" + a2, {}, 200)["status"], "queued");
  EXPECT_EQ(Send(alice, "GET", "/simulations/" + a3, {}, 200)["status"], "queued");
  Send(bob, "DELETE", "/simulations/" + b1, {}, 204);
  EXPECT_EQ(Until(
                alice, a2, [](const json& x) { return x["status"] == "running"; }, 20)["status"],
            "running");
  Send(alice, "DELETE", "/simulations/" + a3, {}, 204);
  Send(alice, "DELETE", "/simulations/" + a2, {}, 204);
}

TEST(Jobs, ListingIsNewestFirstWithPages) {
  TestServer server(TestRobotsDir(), TempDir("data-jobs"), JobLimits(2, 8, 10));
  auto c = server.Client();
  std::vector<std::string> ids;
  for (int i = 0; i < 5; ++i) ids.push_back(Send(c, "POST", "/simulate", Swing(10 + i), 200)["id"]);
  const json all = Send(c, "GET", "/simulations", {}, 200);
  ASSERT_EQ(all["simulations"].size(), 5u);
  for (int i = 0; i < 5; ++i) {
    const json& e = all["simulations"][static_cast<std::size_t>(i)];
    EXPECT_EQ(e["id"], ids[static_cast<std::size_t>(4 - i)]);  // newest first
    EXPECT_EQ(e["url"], "/simulations/" + ids[static_cast<std::size_t>(4 - i)]);
    EXPECT_EQ(e["status"], "done");
    EXPECT_EQ(e["robot"], "planar2r");
    EXPECT_EQ(e["steps"], 14 - i);
    EXPECT_TRUE(e["created_at"].is_string());
    EXPECT_TRUE(e["expires_at"].is_string());
  }
  EXPECT_TRUE(all["next"].is_null());
  const json page1 = Send(c, "GET", "/simulations?limit=2", {}, 200);
  ASSERT_EQ(page1["simulations"].size(), 2u);
  EXPECT_EQ(page1["simulations"][1]["id"], ids[3]);
  const json page2 = Send(c, "GET", page1["next"].get<std::string>(), {}, 200);
  ASSERT_EQ(page2["simulations"].size(), 2u);
  EXPECT_EQ(page2["simulations"][0]["id"], ids[2]);
  EXPECT_EQ(page2["simulations"][1]["id"], ids[1]);
  const json page3 = Send(c, "GET", "/simulations?limit=2&after=" + ids[1], {}, 200);
  ASSERT_EQ(page3["simulations"].size(), 1u);
  EXPECT_EQ(page3["simulations"][0]["id"], ids[0]);
  EXPECT_TRUE(page3["next"].is_null());
  Send(c, "GET", "/simulations?limit=0", {}, 400);
  Send(c, "GET", "/simulations?after=0123456789abcdef0123456789abcdef", {}, 400);
  Send(c, "DELETE", "/simulations/" + ids[4], {}, 204);
  EXPECT_EQ(Send(c, "GET", "/simulations", {}, 200)["simulations"].size(), 4u);
}

// A server (a child process) runs a job and is killed with SIGKILL; another server on the
// same data dir reads the job `failed` once its lease has expired.
TEST(Jobs, JobOfAKilledReplicaEndsFailed) {
  const std::filesystem::path data = TempDir("data-jobs-kill");
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(fds[0]);
    TestServer doomed(TestRobotsDir(), data, JobLimits(1, 8, 0.5));
    auto c = doomed.Client();
    json body = Swing(1000000);
    body["async"] = true;
    auto r = c.Post("/simulate", body.dump(), "application/json");
    const std::string id = r && r->status == 202 ? json::parse(r->body)["id"].get<std::string>() : std::string(32, 'x');
    if (write(fds[1], id.data(), id.size()) != static_cast<ssize_t>(id.size())) _exit(2);
    for (;;) pause();
  }
  close(fds[1]);
  char buf[32];
  ASSERT_EQ(read(fds[0], buf, sizeof buf), 32);
  close(fds[0]);
  const std::string id(buf, 32);
  ASSERT_NE(id, std::string(32, 'x'));
  TestServer survivor(TestRobotsDir(), data, JobLimits(1, 8, 0.5));
  auto c = survivor.Client();
  const json running = Until(c, id, [](const json& a) { return a["status"] == "running"; }, 20);
  EXPECT_EQ(running["status"], "running");  // the other replica's heartbeat keeps it so
  kill(child, SIGKILL);
  int st = 0;
  waitpid(child, &st, 0);
  const json failed = Until(c, id, [](const json& a) { return a["status"] == "failed"; }, 10);
  ASSERT_EQ(failed["status"], "failed") << failed.dump();
  EXPECT_NE(failed["reason"].get<std::string>().find("heartbeat"), std::string::npos);
  bool listed = false;
  const json list = Send(c, "GET", "/simulations", {}, 200);
  for (const auto& e : list["simulations"])
    if (e["id"] == id) listed = e["status"] == "failed";
  EXPECT_TRUE(listed) << list.dump();
  Send(c, "DELETE", "/simulations/" + id, {}, 204);
  Send(c, "GET", "/simulations/" + id, {}, 404);
}

}  // namespace
}  // namespace chaindyn::api::test
