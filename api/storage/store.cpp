// chaindyn/api/storage/store.cpp
#include "api/storage/store.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <ctime>
#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>

#include "api/storage/atomic_file.hpp"
#include "api/wire/gzip.hpp"

namespace fs = std::filesystem;

namespace chaindyn::api {

namespace {
constexpr char kMagic[8] = {'C', 'D', 'T', 'R', 'A', 'J', '1', '\0'};
// A temp folder older than this is debris of a crash (a live write takes seconds at most),
// and so is a result folder without meta.json.
constexpr std::int64_t kStaleTempS = 3600;

void Put(std::string& out, const double* p, std::size_t n) {
  out.append(reinterpret_cast<const char*>(p), n * sizeof(double));
}

std::int64_t UnixSeconds(fs::file_time_type t) {
  return std::chrono::duration_cast<std::chrono::seconds>(std::chrono::file_clock::to_sys(t).time_since_epoch())
      .count();
}

fs::file_time_type MTime(const fs::path& p) {
  std::error_code ec;
  const auto t = fs::last_write_time(p, ec);
  return ec ? fs::file_time_type::min() : t;
}

nlohmann::json WarningsJson(const std::vector<SimWarning>& ws) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& w : ws) a.push_back({{"kind", w.kind}, {"detail", w.detail}});
  return a;
}

nlohmann::json EventsJson(const std::vector<SimEvent>& es) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& e : es) a.push_back({e.step, e.t, e.joint, e.kind});
  return a;
}

nlohmann::json BalanceJson(const EnergyBalance& b) {
  return {b.start, b.end, b.work_applied, b.work_tip, b.loss_friction, b.loss_impacts, b.mismatch, b.scale};
}

// meta.json: everything of a result but its arrays.
nlohmann::json MetaJson(const StoredSimulation& s) {
  return {{"id", s.id},
          {"robot", s.robot},
          {"urdf", s.urdf},
          {"urdf_path", s.urdf_path},
          {"joints", s.joints},
          {"dt", s.dt},
          {"steps", s.steps},
          {"record_every", s.record_every},
          {"integrator", s.integrator},
          {"ok", s.ok},
          {"failed_step", s.failed_step},
          {"message", s.message},
          {"failed_quantity", s.failed_quantity},
          {"advice", s.advice},
          {"events_total", s.events_total},
          {"warnings", WarningsJson(s.warnings)},
          {"events", EventsJson(s.events)},
          {"joint_limits", s.joint_limits},
          {"restitution", s.restitution},
          {"dynamics", s.dynamics},
          {"status", s.status},
          {"energy_balance", BalanceJson(s.energy_balance)},
          {"controlled", s.controlled},
          {"render", s.render},
          {"fps", s.fps},
          {"width", s.width},
          {"height", s.height},
          {"camera", s.camera_json},
          {"frame_count", s.frame_count},
          {"created", s.created},
          {"created_ns", s.created_ns},
          {"expires", s.expires},
          {"answer_bytes", s.answer_bytes},
          {"answer_gzip_bytes", s.answer_gzip_bytes},
          {"owner", s.owner}};
}

// trajectory.bin: kMagic, rows and n (uint32 each), then t, energy (rows doubles each), q, qd,
// qdd, tau (rows x n, column-major) and, for controller runs, q_ref, qd_ref, error.
std::size_t TrajectoryBytes(std::size_t rows, std::size_t n, bool controlled) {
  return 16 + (2 + (controlled ? 7 : 4) * n) * rows * 8;
}

std::string TrajectoryBinary(const StoredSimulation& s) {
  const auto rows = static_cast<std::uint32_t>(s.t.size());
  const auto n = static_cast<std::uint32_t>(s.q.cols());
  std::string bin;
  bin.reserve(TrajectoryBytes(rows, n, s.controlled));
  bin.append(kMagic, 8);
  bin.append(reinterpret_cast<const char*>(&rows), 4);
  bin.append(reinterpret_cast<const char*>(&n), 4);
  Put(bin, s.t.data(), rows);
  Put(bin, s.energy.data(), rows);
  for (const MatrixXd* m : {&s.q, &s.qd, &s.qdd, &s.tau}) Put(bin, m->data(), static_cast<std::size_t>(m->size()));
  if (s.controlled)
    for (const MatrixXd* m : {&s.q_ref, &s.qd_ref, &s.error}) Put(bin, m->data(), static_cast<std::size_t>(m->size()));
  return bin;
}

// The arrays of trajectory.bin into s (s.controlled already read from meta.json); false if
// the file is not one (magic, or a size that does not match rows and n).
bool ReadTrajectory(const std::string& bin, StoredSimulation& s) {
  if (bin.size() < 16 || std::memcmp(bin.data(), kMagic, 8) != 0) return false;
  std::uint32_t rows, n;
  std::memcpy(&rows, bin.data() + 8, 4);
  std::memcpy(&n, bin.data() + 12, 4);
  if (bin.size() != TrajectoryBytes(rows, n, s.controlled)) return false;
  const char* p = bin.data() + 16;
  auto take = [&](double* dst, std::size_t count) {
    std::memcpy(dst, p, count * 8);
    p += count * 8;
  };
  s.t.resize(rows);
  s.energy.resize(rows);
  take(s.t.data(), rows);
  take(s.energy.data(), rows);
  std::vector<MatrixXd*> tables = {&s.q, &s.qd, &s.qdd, &s.tau};
  if (s.controlled) tables.insert(tables.end(), {&s.q_ref, &s.qd_ref, &s.error});
  for (MatrixXd* mat : tables) {
    mat->resize(rows, n);
    take(mat->data(), static_cast<std::size_t>(rows) * n);
  }
  return true;
}

// When a result was made and when it expires. Results written before results had an expiry
// have neither in meta.json: they count as made when meta.json was written and are kept for
// a TTL from then.
struct Stamps {
  std::int64_t created = 0, expires = 0, created_ns = 0;
};
Stamps ReadStamps(const nlohmann::json& m, const fs::path& meta_file, std::int64_t ttl_s) {
  Stamps st;
  if (m.contains("created") && m.contains("expires")) {
    st.created = m.at("created").get<std::int64_t>();
    st.expires = m.at("expires").get<std::int64_t>();
  } else {
    st.created = UnixSeconds(MTime(meta_file));
    st.expires = ttl_s > 0 ? st.created + ttl_s : 0;
  }
  st.created_ns = m.value("created_ns", st.created * std::int64_t{1000000000});
  return st;
}

// The fields of meta.json that describe the run (limits, warnings, events, energy account);
// results written before joint limits have string warnings and no events (and ran "ignore").
void ReadRunFields(const nlohmann::json& m, StoredSimulation& s) {
  for (const auto& w : m.at("warnings")) {
    if (w.is_string()) s.warnings.push_back({"robot", w.get<std::string>()});
    else s.warnings.push_back({w.at("kind").get<std::string>(), w.at("detail").get<std::string>()});
  }
  if (!m.contains("events")) return;
  for (const auto& e : m.at("events"))
    s.events.push_back({e.at(0).get<int>(), e.at(1).get<double>(), e.at(2).get<int>(), e.at(3).get<std::string>()});
  s.joint_limits = m.at("joint_limits").get<std::string>();
  s.restitution = m.at("restitution").get<double>();
  s.dynamics = m.at("dynamics").get<std::string>();
  s.status = m.at("status").get<std::string>();
  const auto& b = m.at("energy_balance");
  EnergyBalance& e = s.energy_balance;
  for (auto [k, p] : {std::pair{0, &e.start}, {1, &e.end}, {2, &e.work_applied}, {3, &e.work_tip},
                      {4, &e.loss_friction}, {5, &e.loss_impacts}, {6, &e.mismatch}, {7, &e.scale}})
    *p = b.at(k).get<double>();
  s.controlled = m.at("controlled").get<bool>();
}

// meta.json into s (throws nlohmann's exceptions on a field missing or of the wrong type).
void ReadMeta(const nlohmann::json& m, const fs::path& meta_file, std::int64_t ttl_s, StoredSimulation& s) {
  s.id = m.at("id").get<std::string>();
  s.robot = m.at("robot").get<std::string>();
  s.urdf = m.at("urdf").get<std::string>();
  s.urdf_path = m.at("urdf_path").get<std::string>();
  s.joints = m.at("joints").get<std::vector<std::string>>();
  s.dt = m.at("dt").get<double>();
  s.steps = m.at("steps").get<int>();
  s.record_every = m.at("record_every").get<int>();
  s.integrator = m.at("integrator").get<std::string>();
  s.ok = m.at("ok").get<bool>();
  s.failed_step = m.at("failed_step").get<int>();
  s.message = m.at("message").get<std::string>();
  s.failed_quantity = m.value("failed_quantity", std::string());
  s.advice = m.value("advice", std::string());
  ReadRunFields(m, s);
  s.events_total = m.value("events_total", static_cast<int>(s.events.size()));
  s.render = m.at("render").get<bool>();
  s.fps = m.at("fps").get<double>();
  s.width = m.at("width").get<int>();
  s.height = m.at("height").get<int>();
  s.camera_json = m.at("camera").get<std::string>();
  s.frame_count = m.at("frame_count").get<int>();
  const Stamps st = ReadStamps(m, meta_file, ttl_s);
  s.created = st.created;
  s.expires = st.expires;
  s.created_ns = st.created_ns;
  s.answer_bytes = m.value("answer_bytes", std::uint64_t{0});
  s.answer_gzip_bytes = m.value("answer_gzip_bytes", std::uint64_t{0});
  s.owner = m.value("owner", std::string());
}

// The result in `folder` (meta.json + trajectory.bin), or nullptr if either is missing or not
// one of ours, or it names another id; `bytes` = the two files' sizes.
std::shared_ptr<StoredSimulation> ReadResultFolder(const fs::path& folder, const std::string& id, std::int64_t ttl_s,
                                                   std::uint64_t& bytes) {
  std::string meta_text, bin;
  if (!ReadFile(folder / "meta.json", meta_text) || !ReadFile(folder / "trajectory.bin", bin)) return nullptr;
  auto s = std::make_shared<StoredSimulation>();
  try {
    ReadMeta(nlohmann::json::parse(meta_text), folder / "meta.json", ttl_s, *s);
  } catch (const std::exception&) {
    return nullptr;
  }
  if (s->id != id || !ReadTrajectory(bin, *s)) return nullptr;
  bytes = meta_text.size() + bin.size() + s->answer_gzip_bytes;
  return s;
}

// true if a result that expires at `expires` is past it at `now`; then f = kExpired and
// *expired_at = expires.
bool PastExpiry(std::int64_t expires, std::int64_t now, ResultStore::Found& f, std::int64_t* expired_at) {
  if (expires == 0 || now < expires) return false;
  f = ResultStore::Found::kExpired;
  if (expired_at) *expired_at = expires;
  return true;
}

// The bytes a result takes in memory (memory mode), roughly: its arrays and texts.
std::uint64_t MemoryBytes(const StoredSimulation& s) {
  return sizeof(StoredSimulation) + s.urdf.size() + (s.t.size() + s.energy.size()) * 8 +
         static_cast<std::uint64_t>(s.q.size() + s.qd.size() + s.qdd.size() + s.tau.size() + s.q_ref.size() +
                                    s.qd_ref.size() + s.error.size()) * 8;
}
}  // namespace

ResultStore::ResultStore(fs::path data_dir, StoreOptions options)
    : dir_(data_dir.empty() ? fs::path() : data_dir / "simulations"), options_(std::move(options)) {
  if (!options_.now)
    options_.now = [] {
      return std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch())
          .count();
    };
  JobOptions jo;
  jo.max_jobs = options_.max_jobs;
  jo.max_queued = options_.max_queued_jobs;
  jo.max_client_queued = options_.max_client_queued_jobs > 0 ? options_.max_client_queued_jobs
                                                             : std::max<std::size_t>(1, options_.max_queued_jobs / 4);
  jo.lease_s = options_.job_lease_s;
  jo.ttl_s = options_.ttl_s;
  jo.now = options_.now;
  jobs_ = std::make_unique<JobQueue>(data_dir.empty() ? fs::path() : data_dir / "jobs", std::move(jo));
}

ResultStore::~ResultStore() {
  jobs_.reset();  // cancels and joins the jobs, which save into this store
  {
    std::lock_guard lock(sweeper_mutex_);
    stopping_ = true;
  }
  sweeper_cv_.notify_all();
  if (sweeper_.joinable()) sweeper_.join();
}

std::int64_t ResultStore::Now() const { return options_.now(); }

void ResultStore::Start() {
  Sweep();  // the index of what is on disk, and the debris of a crash removed
  if (sweeper_.joinable()) return;
  sweeper_ = std::thread([this] { SweeperLoop(); });
}

void ResultStore::SweeperLoop() {
  const auto period = std::chrono::seconds(std::clamp<std::int64_t>(options_.ttl_s / 10, 1, 60));
  std::unique_lock lock(sweeper_mutex_);
  while (!stopping_) {
    if (sweeper_cv_.wait_for(lock, period, [this] { return stopping_; })) break;
    lock.unlock();
    try {
      Sweep();
    } catch (const std::exception&) {
      // A sweep that fails (e.g. the data dir is unreadable for a moment) is retried next period.
    }
    lock.lock();
  }
}

bool ResultStore::ValidId(const std::string& id) {
  if (id.size() != 32) return false;
  for (char c : id)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  return true;
}

void ResultStore::Remember(const std::string& id, Entry e) {
  auto [it, inserted] = index_.try_emplace(id, e);
  if (!inserted) {
    bytes_ -= it->second.bytes;
    it->second = e;
  }
  bytes_ += e.bytes;
}

void ResultStore::Forget(const std::string& id) {
  if (auto it = index_.find(id); it != index_.end()) {
    bytes_ -= it->second.bytes;
    index_.erase(it);
  }
  memory_.erase(id);
  cache_.remove_if([&](const SimulationPtr& s) { return s->id == id; });
}

bool ResultStore::RemoveFolder(const std::string& id) {
  // Rename first: readers on other replicas see the whole result or nothing.
  std::error_code ec;
  const fs::path trash = dir_ / (".trash-" + id + "-" + RandomHex(4));
  fs::rename(dir_ / id, trash, ec);
  if (ec) return false;  // gone already (another replica's sweep)
  fs::remove_all(trash, ec);
  return true;
}

// ---- Save: stamp, encode (meta.json + trajectory.bin), reserve the bytes, write ----------

void ResultStore::Save(StoredSimulation& s, const AnswerFn& answer, std::string* answer_text) {
  s.created = Now();
  s.created_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                     std::chrono::system_clock::now().time_since_epoch()).count();
  s.expires = options_.ttl_s > 0 ? s.created + options_.ttl_s : 0;
  s.answer_bytes = s.answer_gzip_bytes = 0;
  std::string meta_text, bin, answer_gz;
  std::uint64_t need = 0;
  if (enabled()) {
    if (answer) {
      // Level 1: ~3x smaller than the JSON at a fraction of level 6's time; every GET of a gzip
      // client then sends these bytes as they are.
      std::string text = answer(s);
      answer_gz = Gzip(text, 1);
      s.answer_bytes = text.size();
      s.answer_gzip_bytes = answer_gz.size();
      if (answer_text) *answer_text = std::move(text);
    }
    // Names from the URDF (joint names) may hold bytes that are not UTF-8: U+FFFD, not a throw.
    meta_text = MetaJson(s).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    bin = TrajectoryBinary(s);
    need = bin.size() + meta_text.size() + answer_gz.size();
  } else {
    need = MemoryBytes(s);
  }
  Reserve(s, need);
  auto copy = std::make_shared<const StoredSimulation>(s);
  if (!enabled()) {
    std::lock_guard lock(mutex_);
    memory_[s.id] = copy;
    return;
  }
  WriteFolder(s.id, meta_text, bin, answer_gz);
  std::lock_guard lock(mutex_);
  if (auto it = index_.find(s.id); it != index_.end()) it->second.frames_mtime = MTime(dir_ / s.id / "frames");
  Cache(copy);
}

// Takes `need` bytes of the bound for s (its index entry) before anything is written, so
// that concurrent saves cannot both take the last bytes; sweeps the expired results once if
// the bound is reached, and never evicts a live one.
void ResultStore::Reserve(const StoredSimulation& s, std::uint64_t need) {
  auto take = [&] {
    std::lock_guard lock(mutex_);
    CheckShareLocked(s.owner, need);
    if (options_.max_bytes != 0 && bytes_ + need > options_.max_bytes) return false;
    Remember(s.id, Entry{s.expires, need, ++seq_, {}, s.robot, s.steps, s.created, s.created_ns, s.answer_bytes,
                         s.answer_gzip_bytes, s.owner, s.ok ? -1 : s.failed_step, s.ok ? "" : s.status});
    return true;
  };
  if (take()) return;
  Sweep();
  if (take()) return;
  const std::int64_t now = Now();
  std::int64_t next = 0;  // the next expiry: Retry-After
  std::uint64_t used = 0;
  {
    std::lock_guard lock(mutex_);
    used = bytes_;
    for (const auto& [id, e] : index_)
      if (e.expires != 0 && (next == 0 || e.expires < next)) next = e.expires;
  }
  throw StorageFull("the result store holds " + std::to_string(used) + " bytes of results that have not expired; " +
                        "this one needs " + std::to_string(need) + " more, over the bound of " +
                        std::to_string(options_.max_bytes) + " bytes (--max-result-bytes; results expire " +
                        (options_.ttl_s > 0 ? std::to_string(options_.ttl_s) + " s after they are made (--result-ttl))"
                                            : "never (--result-ttl 0))"),
                    next == 0 ? 0 : std::max<std::int64_t>(1, next - now));
}

std::uint64_t ResultStore::OwnerBytesLocked(const std::string& owner) const {
  std::uint64_t sum = 0;
  const std::int64_t now = Now();
  for (const auto& [id, e] : index_)
    if (e.owner == owner && !Expired(e.expires, now)) sum += e.bytes;
  return sum;
}

std::uint64_t ResultStore::OwnerBytes(const std::string& owner) const {
  std::lock_guard lock(mutex_);
  return OwnerBytesLocked(owner);
}

void ResultStore::CheckShareLocked(const std::string& owner, std::uint64_t asked) const {
  const std::uint64_t cap = options_.max_client_bytes;
  if (cap == 0) return;
  const std::uint64_t used = OwnerBytesLocked(owner);
  if (used + asked <= cap) return;
  throw ClientShareFull("client " + owner + " holds " + std::to_string(used) + " bytes of results; this one needs " +
                            std::to_string(asked) + " more, over its share of " + std::to_string(cap) +
                            " bytes (--max-client-result-bytes; DELETE /simulations/{id} frees a result, and results "
                            "expire " +
                            (options_.ttl_s > 0 ? std::to_string(options_.ttl_s) + " s after they are made)" : "never)"),
                        owner, used, asked, cap);
}

void ResultStore::CheckShare(const std::string& owner, std::uint64_t asked) const {
  std::lock_guard lock(mutex_);
  CheckShareLocked(owner, asked);
}

// <dir>/.tmp-<id>/{trajectory.bin, answer.json.gz, meta.json, frames/}, fsynced, renamed to <dir>/<id>.
// On failure the temp folder and the reservation are dropped and the error rethrown.
void ResultStore::WriteFolder(const std::string& id, const std::string& meta_text, const std::string& bin,
                              const std::string& answer_gz) {
  const fs::path tmp = dir_ / (".tmp-" + id);
  try {
    fs::create_directories(tmp / "frames");
    WriteFileSynced(tmp / "trajectory.bin", bin);
    if (!answer_gz.empty()) WriteFileSynced(tmp / "answer.json.gz", answer_gz);
    WriteFileSynced(tmp / "meta.json", meta_text);
    SyncDir(tmp);
    fs::rename(tmp, dir_ / id);
    SyncDir(dir_);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    std::lock_guard lock(mutex_);
    Forget(id);
    throw;
  }
}

void ResultStore::Cache(SimulationPtr s) {
  cache_.push_front(std::move(s));
  while (cache_.size() > options_.memory_cache) cache_.pop_back();
}

// ---- Load: memory, else the folder (meta.json + trajectory.bin), then remembered ---------

SimulationPtr ResultStore::Load(const std::string& id, Found* found, std::int64_t* expired_at) {
  Found dummy;
  Found& f = found ? *found : dummy;
  f = Found::kNo;
  if (!ValidId(id)) return nullptr;
  const std::int64_t now = Now();
  if (SimulationPtr s = Cached(id, now, f, expired_at); s || f == Found::kExpired || !enabled()) return s;
  std::uint64_t bytes = 0;
  std::shared_ptr<StoredSimulation> s = ReadResultFolder(dir_ / id, id, options_.ttl_s, bytes);
  if (!s || PastExpiry(s->expires, now, f, expired_at)) return nullptr;
  std::lock_guard lock(mutex_);
  if (!index_.count(id))
    Remember(id, Entry{s->expires, bytes, ++seq_, {}, s->robot, s->steps, s->created, s->created_ns, s->answer_bytes,
                       s->answer_gzip_bytes, s->owner, s->ok ? -1 : s->failed_step, s->ok ? "" : s->status});
  Cache(s);
  f = Found::kYes;
  return s;
}

std::optional<StoredAnswer> ResultStore::Answer(const std::string& id) {
  if (!enabled() || !ValidId(id)) return std::nullopt;
  const std::int64_t now = Now();
  std::lock_guard lock(mutex_);
  auto it = index_.find(id);
  if (it == index_.end() || Expired(it->second.expires, now) || it->second.answer_gzip_bytes == 0)
    return std::nullopt;
  return StoredAnswer{dir_ / id / "answer.json.gz", it->second.answer_bytes, it->second.answer_gzip_bytes,
                      it->second.owner};
}

// The result if this process holds it parsed (memory mode, or the LRU cache); nullptr with
// f = kExpired if the index knows it as expired.
SimulationPtr ResultStore::Cached(const std::string& id, std::int64_t now, Found& f, std::int64_t* expired_at) {
  std::lock_guard lock(mutex_);
  if (auto it = index_.find(id); it != index_.end() && PastExpiry(it->second.expires, now, f, expired_at))
    return nullptr;
  if (auto it = memory_.find(id); it != memory_.end()) {
    f = Found::kYes;
    return it->second;
  }
  for (auto it = cache_.begin(); it != cache_.end(); ++it)
    if ((*it)->id == id) {
      cache_.splice(cache_.begin(), cache_, it);
      f = Found::kYes;
      return cache_.front();
    }
  return nullptr;
}

// ---- Sweep: expired results out, then the folder rescanned against the index ------------

// What a rescan found in one result folder: its entry (bytes recounted if its frames changed),
// and whether the index knew it when the scan began.
struct ResultStore::Seen {
  std::string id;
  bool known;
  Entry entry;
};

std::size_t ResultStore::Sweep() {
  const std::int64_t now = Now();
  std::uint64_t scan_seq = 0;
  const std::vector<std::string> doomed = ForgetExpired(now, scan_seq);
  if (!enabled()) return doomed.size();
  std::size_t removed = 0;  // by this process (another replica may have been first)
  for (const auto& id : doomed) removed += RemoveFolder(id) ? 1 : 0;
  {
    std::lock_guard lock(mutex_);
    expired_total_ += removed;
  }
  std::vector<Seen> seen;
  if (!ScanFolder(now, seen, removed)) return removed;  // not listable: the index stays as it is
  Reconcile(seen, scan_seq);
  return removed;
}

// Takes the expired results out of the index (memory mode: that deletes them, and counts them
// in expired_total_); scan_seq = the last seq given out, for Reconcile.
std::vector<std::string> ResultStore::ForgetExpired(std::int64_t now, std::uint64_t& scan_seq) {
  std::vector<std::string> doomed;
  std::lock_guard lock(mutex_);
  for (const auto& [id, e] : index_)
    if (Expired(e.expires, now)) doomed.push_back(id);
  for (const auto& id : doomed) Forget(id);
  scan_seq = seq_;
  if (!enabled()) expired_total_ += doomed.size();
  return doomed;
}

// Lists the folder: results of other replicas (and of before a restart), frames added since
// the last count, expired results nobody indexed (deleted here, counted in `removed`), and the
// debris of crashes. false if the folder could not be listed.
bool ResultStore::ScanFolder(std::int64_t now, std::vector<Seen>& seen, std::size_t& removed) {
  std::map<std::string, Entry> known;
  {
    std::lock_guard lock(mutex_);
    known = index_;
  }
  // Debris of crashes: .tmp-* (a write cut short) and .trash-* (a delete cut short) once they
  // are an hour old; younger ones may be another replica's write or delete in progress.
  SweepStaleTemps(dir_, std::chrono::seconds(kStaleTempS), 0);
  std::error_code ec;
  for (fs::directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!ValidId(name)) continue;
    const fs::path frames = it->path() / "frames";
    if (auto k = known.find(name); k != known.end()) {
      Entry e = k->second;
      const auto mt = MTime(frames);
      if (mt != e.frames_mtime) {
        e.bytes = FolderBytes(it->path());
        e.frames_mtime = mt;
      }
      seen.push_back({name, true, e});
      continue;
    }
    std::optional<Entry> e = ReadEntry(it->path(), now);
    if (!e) continue;
    if (Expired(e->expires, now)) {
      if (RemoveFolder(name)) {
        ++removed;
        std::lock_guard lock(mutex_);
        ++expired_total_;
      }
      continue;
    }
    e->frames_mtime = MTime(frames);
    e->bytes = FolderBytes(it->path());
    seen.push_back({name, false, *e});
  }
  return !ec;
}

// The index entry of a result folder the index does not know, from its meta.json (the result
// itself is parsed only when it is loaded; bytes and frames_mtime are left to the caller).
// nullopt: no meta.json (a folder without one is removed once it is an hour old, a crash's
// debris) or one that does not parse (not ours to judge: Load refuses it, an operator may
// look at it).
std::optional<ResultStore::Entry> ResultStore::ReadEntry(const fs::path& folder, std::int64_t now) const {
  std::string meta_text;
  if (!ReadFile(folder / "meta.json", meta_text)) {
    if (now - UnixSeconds(MTime(folder)) > kStaleTempS) {
      std::error_code ec;
      fs::remove_all(folder, ec);
    }
    return std::nullopt;
  }
  Entry e;
  try {
    const auto m = nlohmann::json::parse(meta_text);
    const Stamps st = ReadStamps(m, folder / "meta.json", options_.ttl_s);
    e.expires = st.expires;
    e.created = st.created;
    e.created_ns = st.created_ns;
    e.robot = m.value("robot", std::string());
    e.steps = m.value("steps", 0);
    e.answer_bytes = m.value("answer_bytes", std::uint64_t{0});
    e.answer_gzip_bytes = m.value("answer_gzip_bytes", std::uint64_t{0});
    e.owner = m.value("owner", std::string());
    if (!m.value("ok", true)) {
      e.failed_step = m.value("failed_step", 0);
      e.reason = m.value("status", std::string("failed"));
    }
  } catch (const std::exception&) {
    return std::nullopt;
  }
  return e;
}

// Brings the index in line with the scan: new results in, byte counts updated, and out what
// left the folder (another replica's sweep or delete) unless it was saved after the scan began.
void ResultStore::Reconcile(const std::vector<Seen>& seen, std::uint64_t scan_seq) {
  std::lock_guard lock(mutex_);
  std::map<std::string, bool> present;
  for (const auto& s : seen) {
    present[s.id] = true;
    auto it = index_.find(s.id);
    if (it == index_.end()) {
      if (!s.known) {
        Entry e = s.entry;
        e.seq = ++seq_;
        Remember(s.id, e);
      }
    } else {
      bytes_ = bytes_ - it->second.bytes + s.entry.bytes;
      it->second.bytes = s.entry.bytes;
      it->second.frames_mtime = s.entry.frames_mtime;
    }
  }
  std::vector<std::string> gone;
  for (const auto& [id, e] : index_)
    if (e.seq <= scan_seq && !present.count(id)) gone.push_back(id);
  for (const auto& id : gone) Forget(id);
}

ResultStore::Usage ResultStore::usage() const {
  std::lock_guard lock(mutex_);
  return Usage{index_.size(), bytes_, expired_total_};
}

std::string Rfc3339(std::int64_t unix_seconds) {
  const std::time_t t = static_cast<std::time_t>(unix_seconds);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

bool ResultStore::Delete(const std::string& id) {
  if (!ValidId(id)) return false;
  bool had = false;
  {
    std::lock_guard lock(mutex_);
    had = index_.count(id) > 0 || memory_.count(id) > 0;
    Forget(id);
  }
  if (enabled()) had = RemoveFolder(id) || had;
  return had;
}

std::vector<ResultStore::Listed> ResultStore::List() {
  std::map<std::string, Listed> all;
  for (const JobInfo& j : jobs_->List())
    all[j.id] = Listed{j.id, j.robot, j.status, j.reason, j.created, j.expires, j.created_ns, j.steps, j.progress, j.owner};
  const std::int64_t now = Now();
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, e] : index_)
      if (!Expired(e.expires, now)) {
        // A run that stopped early is "failed" at the step it reached (progress = its share).
        if (e.failed_step >= 0)
          all[id] = Listed{id, e.robot, "failed", e.reason, e.created, e.expires, e.created_ns, e.steps,
                           e.steps > 0 ? static_cast<double>(e.failed_step) / e.steps : 0.0, e.owner};
        else
          all[id] = Listed{id, e.robot, "done", "", e.created, e.expires, e.created_ns, e.steps, 1.0, e.owner};
      }
  }
  std::vector<Listed> out;
  for (auto& [id, l] : all) out.push_back(std::move(l));
  std::sort(out.begin(), out.end(), [](const Listed& a, const Listed& b) {
    return a.created_ns != b.created_ns ? a.created_ns > b.created_ns : a.id > b.id;
  });
  return out;
}

fs::path ResultStore::FramePath(const std::string& id, int k) const {
  return dir_ / id / "frames" / (std::to_string(k) + ".png");
}

namespace {
// A PNG from its signature to its IEND chunk (length 0, type, CRC): what a whole file holds.
bool WholePng(const std::string& png) {
  static constexpr char kSignature[] = "\x89PNG\r\n\x1a\n";
  static constexpr char kIend[] = "\0\0\0\0IEND\xae\x42\x60\x82";
  const std::string_view v(png);
  return v.size() >= 8 + 12 && v.substr(0, 8) == std::string_view(kSignature, 8) &&
         v.substr(v.size() - 12) == std::string_view(kIend, 12);
}
}  // namespace

bool ResultStore::ReadFrame(const std::string& id, int k, std::string& png) const {
  return enabled() && ReadFile(FramePath(id, k), png) && WholePng(png);
}

bool ResultStore::WriteFrame(const std::string& id, int k, const std::string& png) {
  if (!enabled()) return false;
  {
    std::lock_guard lock(mutex_);
    auto it = index_.find(id);
    if (it == index_.end()) return false;  // deleted meanwhile
    if (options_.max_bytes != 0 && bytes_ + png.size() > options_.max_bytes) return false;  // full: serve, do not cache
    it->second.bytes += png.size();
    bytes_ += png.size();
  }
  // No create_directories: a result deleted meanwhile must not come back as an empty folder.
  WriteFileReplace(FramePath(id, k), png);
  return true;
}

}  // namespace chaindyn::api
