// chaindyn/api/storage/jobs.cpp
#include "api/storage/jobs.hpp"

#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>

#include "api/storage/atomic_file.hpp"

namespace fs = std::filesystem;

namespace chaindyn::api {

namespace {

nlohmann::json ToJson(const JobInfo& j) {
  return {{"id", j.id},           {"robot", j.robot},           {"status", j.status},
          {"reason", j.reason},   {"progress", j.progress},     {"steps", j.steps},
          {"created", j.created}, {"created_ns", j.created_ns}, {"expires", j.expires},
          {"owner", j.owner}};
}

bool Active(const std::string& status) { return status == "queued" || status == "running"; }

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

JobQueue::JobQueue(fs::path dir, JobOptions options) : dir_(std::move(dir)), options_(std::move(options)) {
  if (!options_.now)
    options_.now = [] {
      return std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch())
          .count();
    };
  if (!dir_.empty()) {
    std::error_code ec;
    fs::create_directories(dir_, ec);
  }
  for (int i = 0; i < std::max(1, options_.max_jobs); ++i) workers_.emplace_back([this] { Worker(); });
  heartbeat_ = std::thread([this] { Heartbeat(); });
}

JobQueue::~JobQueue() {
  std::vector<std::shared_ptr<Job>> left;
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    for (auto& [id, job] : local_) {
      job->control->cancelled = true;
      left.push_back(job);
    }
    queue_.clear();
  }
  work_cv_.notify_all();
  beat_cv_.notify_all();
  for (auto& w : workers_) w.join();
  heartbeat_.join();
  for (auto& job : left) {
    JobInfo info = job->info;
    info.status = "cancelled";
    info.reason = "the server stopped before the job ended";
    try {
      Write(info);
    } catch (const std::exception&) {
      // A record that cannot be written reads `failed` once its lease expires.
    }
  }
}

bool JobQueue::Submit(JobInfo info, std::function<void(JobControl&)> work, bool* client_full) {
  if (client_full) *client_full = false;
  info.status = "queued";
  info.progress = 0;
  info.created = Now();
  info.created_ns = NowNs();
  info.expires = options_.ttl_s > 0 ? info.created + options_.ttl_s : 0;
  auto job = std::make_shared<Job>();
  job->info = info;
  job->work = std::move(work);
  {
    std::lock_guard lock(mutex_);
    // local_ holds the running and the waiting jobs: room for max_jobs + max_queued of them.
    if (stopping_ || local_.size() >= static_cast<std::size_t>(std::max(1, options_.max_jobs)) + options_.max_queued)
      return false;
    const auto waiting =
        std::count_if(queue_.begin(), queue_.end(), [&](const auto& j) { return j->info.owner == info.owner; });
    if (static_cast<std::size_t>(waiting) >= options_.max_client_queued) {
      if (client_full) *client_full = true;
      return false;
    }
    Write(info);  // before it is visible: a GET on another replica finds it at once
    queue_.push_back(job);
    local_[info.id] = job;
  }
  work_cv_.notify_one();
  return true;
}

void JobQueue::Worker() {
  for (;;) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock lock(mutex_);
      work_cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      // The oldest job (queue_ is oldest first) of the owner with the fewest running, among
      // those the owner whose last job started longest ago (round robin between owners).
      auto rank = [&](const std::shared_ptr<Job>& j) {
        const auto r = running_.find(j->info.owner);
        const auto l = last_start_.find(j->info.owner);
        return std::pair(r == running_.end() ? 0 : r->second, l == last_start_.end() ? 0 : l->second);
      };
      auto pick = queue_.begin();
      for (auto it = queue_.begin(); it != queue_.end(); ++it)
        if (rank(*it) < rank(*pick)) pick = it;
      job = *pick;
      queue_.erase(pick);
      ++running_[job->info.owner];
      if (last_start_.size() > 4096) last_start_.clear();  // forgets the order, never a job
      last_start_[job->info.owner] = ++starts_;
      job->info.status = "running";
      try {
        Write(job->info);  // under the lock: a DELETE meanwhile cannot be undone by this write
      } catch (const std::exception&) {
        // The heartbeat retries the record.
      }
    }
    Run(job);
  }
}

void JobQueue::Run(const std::shared_ptr<Job>& job) {
  std::string failure;
  bool cancelled = false;
  try {
    job->work(*job->control);
  } catch (const JobCancelled&) {
    cancelled = true;
  } catch (const std::exception& e) {
    failure = e.what();
  }
  std::lock_guard lock(mutex_);
  if (--running_[job->info.owner] <= 0) running_.erase(job->info.owner);
  const bool removed = !local_.count(job->info.id);  // DELETE came first: nothing to record
  local_.erase(job->info.id);
  if (removed) return;
  std::error_code ec;
  if (failure.empty() && !cancelled) {
    if (!dir_.empty()) fs::remove(dir_ / (job->info.id + ".json"), ec);  // the result answers now
    return;
  }
  JobInfo info = job->info;
  info.status = cancelled ? "cancelled" : "failed";
  info.reason = cancelled ? "the server stopped before the job ended" : failure;
  info.progress = job->control->progress;
  try {
    Write(info);
  } catch (const std::exception&) {
  }
  if (dir_.empty()) ended_[info.id] = info;
}


void JobQueue::Heartbeat() {
  const auto period = std::chrono::duration<double>(std::clamp(options_.lease_s / 4, 0.05, 5.0));
  std::unique_lock lock(mutex_);
  auto last_sweep = std::chrono::steady_clock::now();
  while (!stopping_) {
    if (beat_cv_.wait_for(lock, period, [this] { return stopping_; })) break;
    // Under the lock: a job that ends or is deleted meanwhile is not written back.
    for (auto& [id, job] : local_) {
      JobInfo info = job->info;
      info.progress = job->control->progress;
      try {
        Write(info);
      } catch (const std::exception&) {
        // Retried next beat; the lease covers a few missed beats.
      }
    }
    lock.unlock();
    if (std::chrono::steady_clock::now() - last_sweep > std::chrono::seconds(60)) {
      Sweep();
      last_sweep = std::chrono::steady_clock::now();
    }
    lock.lock();
  }
}

void JobQueue::Write(const JobInfo& info) const {
  if (dir_.empty()) return;
  WriteFileAtomic(dir_ / (info.id + ".json"), ToJson(info).dump());
}

std::optional<JobInfo> JobQueue::ReadRecord(const fs::path& file) const {
  std::string text;
  if (!ReadFile(file, text)) return std::nullopt;
  JobInfo j;
  try {
    const auto m = nlohmann::json::parse(text);
    j.id = m.at("id").get<std::string>();
    j.robot = m.at("robot").get<std::string>();
    j.status = m.at("status").get<std::string>();
    j.reason = m.at("reason").get<std::string>();
    j.progress = m.at("progress").get<double>();
    j.steps = m.at("steps").get<int>();
    j.created = m.at("created").get<std::int64_t>();
    j.created_ns = m.at("created_ns").get<std::int64_t>();
    j.expires = m.at("expires").get<std::int64_t>();
    j.owner = m.value("owner", std::string());  // records written before owners were kept have none
  } catch (const std::exception&) {
    return std::nullopt;  // a record being replaced is renamed into place, so this is not ours
  }
  if (Active(j.status)) {
    std::error_code ec;
    const auto mtime = fs::last_write_time(file, ec);
    const double age = ec ? 0 : std::chrono::duration<double>(fs::file_time_type::clock::now() - mtime).count();
    if (age > options_.lease_s) {
      j.status = "failed";
      j.reason = "the server running this job stopped: no heartbeat for " + std::to_string(static_cast<long>(age)) +
                 " s, more than the lease of " + std::to_string(options_.lease_s) +
                 " s (--job-lease); submit it again";
      try {
        Write(j);
      } catch (const std::exception&) {
      }
    }
  }
  return j;
}

std::optional<JobInfo> JobQueue::Find(const std::string& id) {
  {
    std::lock_guard lock(mutex_);
    if (auto it = local_.find(id); it != local_.end()) {
      JobInfo info = it->second->info;
      info.progress = it->second->control->progress;
      return info;
    }
    if (auto it = ended_.find(id); it != ended_.end()) return it->second;
  }
  if (dir_.empty()) return std::nullopt;
  return ReadRecord(dir_ / (id + ".json"));
}

bool JobQueue::Remove(const std::string& id) {
  bool had = false;
  std::lock_guard lock(mutex_);
  {
    if (auto it = local_.find(id); it != local_.end()) {
      it->second->control->cancelled = true;
      local_.erase(it);
      queue_.erase(std::remove_if(queue_.begin(), queue_.end(), [&](const auto& j) { return j->info.id == id; }),
                   queue_.end());
      had = true;
    }
    had = ended_.erase(id) > 0 || had;
  }
  if (!dir_.empty()) {
    std::error_code ec;
    had = fs::remove(dir_ / (id + ".json"), ec) || had;
  }
  return had;
}

std::vector<JobInfo> JobQueue::List() {
  std::map<std::string, JobInfo> all;
  if (!dir_.empty()) {
    std::error_code ec;
    for (fs::directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec)) {
      const fs::path& p = it->path();
      if (p.extension() != ".json" || p.filename().string().rfind(".", 0) == 0) continue;
      if (auto j = ReadRecord(p)) all[j->id] = *j;
    }
  }
  std::lock_guard lock(mutex_);
  for (const auto& [id, info] : ended_) all[id] = info;
  for (const auto& [id, job] : local_) {
    JobInfo info = job->info;
    info.progress = job->control->progress;
    all[id] = info;
  }
  std::vector<JobInfo> out;
  for (auto& [id, info] : all) out.push_back(std::move(info));
  return out;
}

void JobQueue::Sweep() {
  const std::int64_t now = Now();
  auto expired = [&](const JobInfo& j) { return !Active(j.status) && j.expires != 0 && now >= j.expires; };
  {
    std::lock_guard lock(mutex_);
    std::erase_if(ended_, [&](const auto& kv) { return expired(kv.second); });
  }
  if (dir_.empty()) return;
  SweepStaleTemps(dir_, std::chrono::seconds(3600), 0);
  std::error_code ec;
  for (fs::directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec))
    if (it->path().extension() == ".json")
      if (auto j = ReadRecord(it->path()); j && expired(*j)) fs::remove(it->path(), ec);
}

}  // namespace chaindyn::api
