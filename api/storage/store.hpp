// chaindyn/api/storage/store.hpp — simulation results, kept until their documented expiry.
//
// Layout: <data>/simulations/<id>/meta.json      (robot, options, status, created, expires)
//                                 trajectory.bin (t, energy, q, qd, qdd, tau as doubles;
//                                                 then q_ref, qd_ref, error for controller runs)
//                                 answer.json.gz (the JSON answer of GET /simulations/{id},
//                                                 gzip'd: served from these bytes)
//                                 frames/<k>.png (rendered on first request; a cache:
//                                                 written without fsync, read only whole)
// A result is written into a temp folder (files fsynced) and renamed into place, so a
// reader sees it completely or not at all, and an acknowledged id survives a crash.
// Ids are 32 hex characters (128 random bits). Without a data dir results live in memory.
//
// Retention (docs/api.md, "Result retention"):
//  - every result gets `expires` = created + --result-ttl when it is saved (0 = never); the
//    client is told both (created_at, expires_at) and the result, its frames and its plot
//    stay fetchable until then: nothing unexpired is ever evicted;
//  - after `expires` a fetch answers 410 (expired) and a sweeper (every ttl/10, 1..60 s)
//    deletes the folder (rename to .trash-*, then remove), on whichever replica sees it
//    first: the expiry is in meta.json, so every replica agrees;
//  - the store is bounded by --max-result-bytes (trajectories + metadata + cached frames):
//    a Save that would exceed it, after dropping what has expired, is refused with
//    StorageFull (507 with Retry-After = seconds until the next expiry), never by evicting
//    a live result. Frames are not cached (but still served) while the store is full.
//  - Replicas sharing the folder count each other's results at every sweep: between two
//    sweeps they may together overshoot the cap by what the others wrote meanwhile.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "api/storage/jobs.hpp"
#include "api/limits.hpp"
#include "core/energy.hpp"
#include "core/types.hpp"

namespace chaindyn::api {

// A warning of a run: kind ("energy_drift", "limits_capped", "diverged", "robot", ...) and text.
struct SimWarning {
  std::string kind, detail;
};
// A limit event: the first step of a run of steps at a limit (core/simulate.hpp LimitEvent).
struct SimEvent {
  int step = 0;
  double t = 0;
  int joint = 0;     // index into joints
  std::string kind;  // position_limit | effort_limit | velocity_limit
};

struct StoredSimulation {
  std::string id;
  std::string robot;                 // robot name ("inline" for an inline URDF)
  std::string urdf;                  // the URDF it ran on (frames can be drawn after a delete)
  std::string urdf_path;             // file of a bundled/uploaded robot (mesh paths resolve there)
  std::vector<std::string> joints;   // joint names
  double dt = 0;
  int steps = 0;                     // steps requested
  int record_every = 1;
  std::string integrator;
  std::string joint_limits = "ignore";  // enforce | ignore (results stored before limits: ignore)
  double restitution = 0;
  std::string dynamics = "aba";         // aba | newton_euler
  bool ok = true;
  std::string status = "done";          // how the run ended (core SimulationStatusName)
  int failed_step = -1;
  std::string message;
  std::string failed_quantity, advice;  // diverged: what blew up, what would help (core SimulationResult)
  int events_total = 0;                 // limit events before any merging or cap (listed or not)
  std::vector<SimWarning> warnings;
  std::vector<SimEvent> events;
  EnergyBalance energy_balance;
  bool controlled = false;              // a controller run: q_ref, qd_ref, error are filled
  // frames: drawn at fps (requested, or 30 by default); `render` = rendering was requested
  bool render = false;
  double fps = 30;
  int width = 640, height = 480;
  std::string camera_json;           // the request's camera object, verbatim JSON ("" = auto)
  int frame_count = 0;
  // retention, Unix seconds (set by ResultStore::Save); expires == 0: kept forever
  std::int64_t created = 0;
  std::int64_t expires = 0;
  std::int64_t created_ns = 0;       // for newest-first listing (set by Save)
  // answer.json.gz: the JSON answer's size and its gzip'd size (set by Save; 0: none stored,
  // e.g. results saved before answers were kept, or memory mode)
  std::uint64_t answer_bytes = 0, answer_gzip_bytes = 0;
  // The client it is attributed to ("key:NAME" or "addr:ADDRESS"; set by the caller of Save,
  // kept in meta.json), whose share of --max-client-result-bytes it counts in.
  std::string owner;
  // trajectory: rows = records
  std::vector<double> t, energy;
  MatrixXd q, qd, qdd, tau;
  MatrixXd q_ref, qd_ref, error;  // controller runs only (else 0 x 0)
};
using SimulationPtr = std::shared_ptr<const StoredSimulation>;

struct StoreOptions {
  std::int64_t ttl_s = Limits{}.result_ttl_s;            // --result-ttl: seconds a result is kept (0 = forever)
  std::uint64_t max_bytes = Limits{}.max_result_bytes;   // --max-result-bytes: bound of the whole store (0 = none)
  std::uint64_t max_client_bytes = Limits{}.max_client_result_bytes;  // --max-client-result-bytes: one owner's (0 = none)
  std::size_t memory_cache = Limits{}.result_cache;      // --result-cache: results of the data dir kept parsed (LRU)
  int max_jobs = Limits{}.max_jobs;                      // --max-jobs: simulation job workers
  std::size_t max_queued_jobs = Limits{}.max_queued_jobs; // --max-queued-jobs: jobs waiting beyond them
  std::size_t max_client_queued_jobs = 0;                 // --max-client-queued-jobs (0: max_queued_jobs / 4, >= 1)
  double job_lease_s = Limits{}.job_lease_s;             // --job-lease: a job without heartbeat this long failed
  // The clock (Unix seconds); tests replace it.
  std::function<std::int64_t()> now;
};

// Save refused because the store is full of results that have not expired yet.
class StorageFull : public std::runtime_error {
 public:
  StorageFull(const std::string& what, std::int64_t retry_after_s)
      : std::runtime_error(what), retry_after_s(retry_after_s) {}
  std::int64_t retry_after_s;  // until the next result expires (0: none will)
};

// The whole JSON answer of a result, made by the API (api/endpoints/results.cpp) once its
// stamps are set, and stored with it.
using AnswerFn = std::function<std::string(const StoredSimulation&)>;

// A result's stored answer: answer.json.gz, `bytes` once inflated, `gzip_bytes` as stored.
struct StoredAnswer {
  std::filesystem::path gzip_file;
  std::uint64_t bytes = 0, gzip_bytes = 0;
  std::string owner;  // the result's (StoredSimulation::owner)
};

// Save refused because the result's owner holds its share of the store already.
class ClientShareFull : public std::runtime_error {
 public:
  ClientShareFull(const std::string& what, std::string owner, std::uint64_t used, std::uint64_t asked,
                  std::uint64_t cap)
      : std::runtime_error(what), owner(std::move(owner)), used(used), asked(asked), cap(cap) {}
  std::string owner;
  std::uint64_t used, asked, cap;  // bytes the owner holds, this result's bytes, the share
};

// "2026-12-13T08:00:00Z" (UTC).
std::string Rfc3339(std::int64_t unix_seconds);

class ResultStore {
 public:
  ResultStore(std::filesystem::path data_dir, StoreOptions options);
  ~ResultStore();  // stops the sweeper
  ResultStore(const ResultStore&) = delete;
  ResultStore& operator=(const ResultStore&) = delete;

  bool enabled() const { return !dir_.empty(); }  // false: results are kept in memory only
  const StoreOptions& options() const { return options_; }

  // Reads what the data dir holds (results written before a restart or by other replicas),
  // removes crash debris an hour old, and starts the background sweeper.
  void Start();

  // Stamps sim.created / sim.expires, checks the bound and writes atomically. Throws
  // StorageFull (bound reached by unexpired results) or std::runtime_error (disk full, ...).
  // With `answer` (and a data dir) the answer it makes is stored gzip'd beside the result
  // (counted in the bound) and, with `answer_text`, handed back (for the POST's own reply).
  void Save(StoredSimulation& sim, const AnswerFn& answer = {}, std::string* answer_text = nullptr);

  enum class Found { kYes, kExpired, kNo };
  // From memory or disk. nullptr with `found` = kExpired (and `expired_at`) for a result
  // past its expiry that is not deleted yet, kNo for an unknown id.
  SimulationPtr Load(const std::string& id, Found* found = nullptr, std::int64_t* expired_at = nullptr);
  static bool ValidId(const std::string& id);
  // The stored answer of a live result this process knows (its index), or nullopt: none stored,
  // unknown here, or expired (Load then tells which).
  std::optional<StoredAnswer> Answer(const std::string& id);

  // Bytes of live results `owner` holds (its share of --max-client-result-bytes in use).
  std::uint64_t OwnerBytes(const std::string& owner) const;
  // Throws ClientShareFull if `owner` cannot store `asked` more bytes.
  void CheckShare(const std::string& owner, std::uint64_t asked) const;

  // Deletes expired results and counts what other replicas wrote; returns results deleted.
  std::size_t Sweep();

  struct Usage {
    std::size_t results = 0;
    std::uint64_t bytes = 0;
    std::uint64_t expired_total = 0;  // deleted by this process's sweeps
  };
  Usage usage() const;

  // Deletes a result (and its frames); false if there was none.
  bool Delete(const std::string& id);

  // One line of GET /simulations: a stored result (status "done", or "failed" with its reason
  // when the run stopped early) or a job.
  struct Listed {
    std::string id, robot, status, reason;
    std::int64_t created = 0, expires = 0, created_ns = 0;
    int steps = 0;
    double progress = 0;
    std::string owner;
  };
  // Results and jobs, newest first.
  std::vector<Listed> List();

  // The simulation jobs (async runs), saving into this store.
  JobQueue& jobs() { return *jobs_; }

  std::filesystem::path FramePath(const std::string& id, int k) const;
  // The cached frame k, false if absent or not a whole PNG (cut by a crash: drawn again).
  bool ReadFrame(const std::string& id, int k, std::string& png) const;
  // Caches a rendered frame (skipped while the store is at its bound): replaced atomically for
  // readers but not fsynced, since a lost frame is drawn again. True when cached; false when
  // skipped (no data dir, the result deleted meanwhile, the store full). Throws on I/O errors.
  bool WriteFrame(const std::string& id, int k, const std::string& png);

 private:
  struct Entry {
    std::int64_t expires = 0;
    std::uint64_t bytes = 0;
    std::uint64_t seq = 0;                         // when it was added (see Sweep)
    std::filesystem::file_time_type frames_mtime;  // frames/ as last counted
    std::string robot;                             // for the listing
    int steps = 0;
    std::int64_t created = 0, created_ns = 0;
    std::uint64_t answer_bytes = 0, answer_gzip_bytes = 0;
    std::string owner;
    // a run that stopped early (ok false): the step and the reason (core SimulationStatusName),
    // so the listing reads "failed"; failed_step -1: it ran to the end
    int failed_step = -1;
    std::string reason;
  };
  struct Seen;
  std::uint64_t OwnerBytesLocked(const std::string& owner) const;              // under mutex_
  void CheckShareLocked(const std::string& owner, std::uint64_t asked) const;  // under mutex_  // a result folder as a rescan found it (store.cpp)
  std::int64_t Now() const;
  bool Expired(std::int64_t expires, std::int64_t now) const { return expires != 0 && now >= expires; }
  void Remember(const std::string& id, Entry e);  // under mutex_
  void Forget(const std::string& id);             // under mutex_
  void Cache(SimulationPtr s);                    // under mutex_: into the LRU cache, most recent first
  bool RemoveFolder(const std::string& id);       // no lock; false if it was gone
  void SweeperLoop();
  // Save's stages: the bytes reserved in the index (or StorageFull), the folder written.
  void Reserve(const StoredSimulation& s, std::uint64_t need);
  void WriteFolder(const std::string& id, const std::string& meta_text, const std::string& bin,
                   const std::string& answer_gz);
  // Load's first stage: what this process holds parsed.
  SimulationPtr Cached(const std::string& id, std::int64_t now, Found& f, std::int64_t* expired_at);
  // Sweep's stages: expired results out of the index, the folder listed, the index reconciled.
  std::vector<std::string> ForgetExpired(std::int64_t now, std::uint64_t& scan_seq);
  bool ScanFolder(std::int64_t now, std::vector<Seen>& seen, std::size_t& removed);
  std::optional<Entry> ReadEntry(const std::filesystem::path& folder, std::int64_t now) const;
  void Reconcile(const std::vector<Seen>& seen, std::uint64_t scan_seq);

  std::filesystem::path dir_;
  StoreOptions options_;
  mutable std::mutex mutex_;
  std::map<std::string, Entry> index_;            // every live result known (disk or memory)
  std::uint64_t bytes_ = 0;                       // sum of index_ bytes
  std::uint64_t seq_ = 0;
  std::uint64_t expired_total_ = 0;
  std::map<std::string, SimulationPtr> memory_;   // memory mode: all results
  std::list<SimulationPtr> cache_;                // disk mode: most recently used first

  std::mutex sweeper_mutex_;
  std::condition_variable sweeper_cv_;
  bool stopping_ = false;
  std::thread sweeper_;
  std::unique_ptr<JobQueue> jobs_;  // last: destroyed (workers joined) before what they use
};

}  // namespace chaindyn::api
