// chaindyn/api/storage/jobs.hpp — simulation jobs ("async": true on POST /simulate): a bounded
// worker pool and the job records every replica can read.
//
// Layout: <data>/jobs/<id>.json  {id, robot, status, progress, steps, reason, created,
//                                 created_ns, expires}  (written atomically)
// A job is `queued` (waiting for a worker), `running`, then its result is saved into the
// ResultStore under the same id and the record is removed (the result answers from then on);
// `failed` (with a reason) and `cancelled` records stay until they expire like a result.
//
// Leases: the replica that owns a job rewrites its record every lease/4 (progress, mtime).
// A queued or running record whose mtime is older than the lease belongs to a replica that
// died: every replica reports it `failed`, reason "... no heartbeat ...", and rewrites it so.
// Without a data dir the records live in memory only.
//
// Pool: --max-jobs workers; up to --max-queued-jobs jobs wait beyond them, at most
// --max-client-queued-jobs of one owner; Submit refuses more (the caller answers 429). A free
// worker takes the oldest waiting job of the owner with the fewest jobs running, so one client's
// queue of long jobs does not stand in front of another's. The destructor cancels what is queued or running (records
// `cancelled`, reason "the server stopped") and joins the workers.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace chaindyn::api {

struct JobInfo {
  std::string id;
  std::string robot;
  std::string status = "queued";  // queued | running | done | failed | cancelled
  std::string reason;             // failed / cancelled: why
  double progress = 0;            // 0..1 (simulated time / requested time)
  int steps = 0;
  std::int64_t created = 0, expires = 0;  // Unix seconds (expires 0: never)
  std::int64_t created_ns = 0;            // for newest-first ordering
  std::string owner;                      // the client that submitted it (Call::client), in the record
};

// What a running job sees: its progress to report and whether it was cancelled.
struct JobControl {
  std::atomic<double> progress{0};
  std::atomic<bool> cancelled{false};
};

// Thrown by a job's work when it notices JobControl::cancelled.
class JobCancelled : public std::runtime_error {
 public:
  JobCancelled() : std::runtime_error("cancelled") {}
};

struct JobOptions {
  int max_jobs = 2;            // workers
  std::size_t max_queued = 64; // waiting beyond the workers
  std::size_t max_client_queued = 16;  // waiting jobs of one owner (JobInfo::owner)
  double lease_s = 10;         // a record not rewritten for this long belongs to a dead replica
  std::int64_t ttl_s = 86400;  // failed/cancelled records are kept this long (0 = forever)
  std::function<std::int64_t()> now;  // Unix seconds
};

class JobQueue {
 public:
  // `dir`: the jobs folder (empty: in memory only).
  JobQueue(std::filesystem::path dir, JobOptions options);
  ~JobQueue();
  JobQueue(const JobQueue&) = delete;
  JobQueue& operator=(const JobQueue&) = delete;

  const JobOptions& options() const { return options_; }

  // Queues `work` as job `info.id` (status queued, created stamped). false: the queue is
  // full, or (with *client_full set) info.owner's share of it is. `work` runs on a worker; it
  // saves the result itself and throws to fail the job (the exception's what() is the reason;
  // JobCancelled when it saw the cancel flag).
  bool Submit(JobInfo info, std::function<void(JobControl&)> work, bool* client_full = nullptr);

  // The job's record: this replica's, else the data dir's (a stale lease reads `failed`).
  std::optional<JobInfo> Find(const std::string& id);
  // Cancels a queued or running job and removes its record; true if there was one.
  bool Remove(const std::string& id);
  // Every job record (this replica's and the data dir's), in no particular order.
  std::vector<JobInfo> List();
  // Removes expired failed/cancelled records.
  void Sweep();

 private:
  struct Job {
    JobInfo info;
    std::function<void(JobControl&)> work;
    std::shared_ptr<JobControl> control = std::make_shared<JobControl>();
  };
  std::int64_t Now() const { return options_.now(); }
  void Worker();
  void Heartbeat();
  void Run(const std::shared_ptr<Job>& job);
  void Write(const JobInfo& info) const;  // the record file (no-op in memory mode)
  std::optional<JobInfo> ReadRecord(const std::filesystem::path& file) const;

  std::filesystem::path dir_;
  JobOptions options_;
  std::mutex mutex_;
  // Two condition variables, one per kind of waiter: a Submit's notify_one must wake a worker,
  // and on a shared one it could wake the heartbeat instead (which waits on stopping_ only).
  std::condition_variable work_cv_;   // workers: a job is queued, or stopping_
  std::condition_variable beat_cv_;   // heartbeat: stopping_
  bool stopping_ = false;
  std::deque<std::shared_ptr<Job>> queue_;
  std::map<std::string, std::shared_ptr<Job>> local_;  // queued and running jobs of this replica
  std::map<std::string, int> running_;                 // running jobs by owner
  std::map<std::string, std::uint64_t> last_start_;    // by owner: starts_ when its last job started
  std::uint64_t starts_ = 0;
  std::map<std::string, JobInfo> ended_;               // memory mode: failed/cancelled records
  std::vector<std::thread> workers_;
  std::thread heartbeat_;
};

}  // namespace chaindyn::api
