// chaindyn/api/store.cpp
#include "api/store.hpp"

#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>

#include "api/atomic_file.hpp"

namespace fs = std::filesystem;

namespace chaindyn::api {

namespace {
constexpr char kMagic[8] = {'C', 'D', 'T', 'R', 'A', 'J', '1', '\0'};

void Put(std::string& out, const double* p, std::size_t n) {
  out.append(reinterpret_cast<const char*>(p), n * sizeof(double));
}
}  // namespace

ResultStore::ResultStore(fs::path data_dir, std::size_t cache_size)
    : dir_(data_dir.empty() ? fs::path() : data_dir / "simulations"), cache_size_(cache_size) {}

bool ResultStore::ValidId(const std::string& id) {
  if (id.size() != 32) return false;
  for (char c : id)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  return true;
}

void ResultStore::Save(const StoredSimulation& s) {
  nlohmann::json meta = {{"id", s.id},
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
                         {"warnings", s.warnings},
                         {"render", s.render},
                         {"fps", s.fps},
                         {"width", s.width},
                         {"height", s.height},
                         {"camera", s.camera_json},
                         {"frame_count", s.frame_count}};
  const auto rows = static_cast<std::uint32_t>(s.t.size());
  const auto n = static_cast<std::uint32_t>(s.q.cols());
  std::string bin;
  bin.reserve(16 + (2 + 4 * static_cast<std::size_t>(n)) * rows * 8);
  bin.append(kMagic, 8);
  bin.append(reinterpret_cast<const char*>(&rows), 4);
  bin.append(reinterpret_cast<const char*>(&n), 4);
  Put(bin, s.t.data(), rows);
  Put(bin, s.energy.data(), rows);
  for (const MatrixXd* m : {&s.q, &s.qd, &s.qdd, &s.tau}) Put(bin, m->data(), static_cast<std::size_t>(m->size()));

  if (enabled()) {
    fs::create_directories(dir_);
    const fs::path tmp = dir_ / (".tmp-" + s.id);
    fs::create_directories(tmp / "frames");
    try {
      WriteFileSynced(tmp / "trajectory.bin", bin);
      WriteFileSynced(tmp / "meta.json", meta.dump());
      SyncDir(tmp);
      fs::rename(tmp, dir_ / s.id);
      SyncDir(dir_);
    } catch (...) {
      std::error_code ec;
      fs::remove_all(tmp, ec);
      throw;
    }
  }
  auto copy = std::make_shared<const StoredSimulation>(s);
  std::lock_guard lock(mutex_);
  cache_.push_front(copy);
  while (cache_.size() > cache_size_) cache_.pop_back();
}

SimulationPtr ResultStore::Load(const std::string& id) {
  if (!ValidId(id)) return nullptr;
  {
    std::lock_guard lock(mutex_);
    for (auto it = cache_.begin(); it != cache_.end(); ++it)
      if ((*it)->id == id) {
        cache_.splice(cache_.begin(), cache_, it);
        return cache_.front();
      }
  }
  if (!enabled()) return nullptr;
  std::string meta_text, bin;
  if (!ReadFile(dir_ / id / "meta.json", meta_text) || !ReadFile(dir_ / id / "trajectory.bin", bin)) return nullptr;
  auto s = std::make_shared<StoredSimulation>();
  try {
    const auto m = nlohmann::json::parse(meta_text);
    s->id = m.at("id").get<std::string>();
    s->robot = m.at("robot").get<std::string>();
    s->urdf = m.at("urdf").get<std::string>();
    s->urdf_path = m.at("urdf_path").get<std::string>();
    s->joints = m.at("joints").get<std::vector<std::string>>();
    s->dt = m.at("dt").get<double>();
    s->steps = m.at("steps").get<int>();
    s->record_every = m.at("record_every").get<int>();
    s->integrator = m.at("integrator").get<std::string>();
    s->ok = m.at("ok").get<bool>();
    s->failed_step = m.at("failed_step").get<int>();
    s->message = m.at("message").get<std::string>();
    s->warnings = m.at("warnings").get<std::vector<std::string>>();
    s->render = m.at("render").get<bool>();
    s->fps = m.at("fps").get<double>();
    s->width = m.at("width").get<int>();
    s->height = m.at("height").get<int>();
    s->camera_json = m.at("camera").get<std::string>();
    s->frame_count = m.at("frame_count").get<int>();
  } catch (const std::exception&) {
    return nullptr;
  }
  if (bin.size() < 16 || std::memcmp(bin.data(), kMagic, 8) != 0) return nullptr;
  std::uint32_t rows, n;
  std::memcpy(&rows, bin.data() + 8, 4);
  std::memcpy(&n, bin.data() + 12, 4);
  const std::size_t expect = 16 + (2 + 4 * static_cast<std::size_t>(n)) * rows * 8;
  if (bin.size() != expect) return nullptr;
  const char* p = bin.data() + 16;
  auto take = [&](double* dst, std::size_t count) {
    std::memcpy(dst, p, count * 8);
    p += count * 8;
  };
  s->t.resize(rows);
  s->energy.resize(rows);
  take(s->t.data(), rows);
  take(s->energy.data(), rows);
  for (MatrixXd* mat : {&s->q, &s->qd, &s->qdd, &s->tau}) {
    mat->resize(rows, n);
    take(mat->data(), static_cast<std::size_t>(rows) * n);
  }
  std::lock_guard lock(mutex_);
  cache_.push_front(s);
  while (cache_.size() > cache_size_) cache_.pop_back();
  return s;
}

fs::path ResultStore::FramePath(const std::string& id, int k) const {
  return dir_ / id / "frames" / (std::to_string(k) + ".png");
}

bool ResultStore::ReadFrame(const std::string& id, int k, std::string& png) const {
  return enabled() && ReadFile(FramePath(id, k), png);
}

void ResultStore::WriteFrame(const std::string& id, int k, const std::string& png) const {
  if (!enabled()) return;
  std::error_code ec;
  fs::create_directories(FramePath(id, k).parent_path(), ec);
  WriteFileAtomic(FramePath(id, k), png);
}

}  // namespace chaindyn::api
