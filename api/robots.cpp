// chaindyn/api/robots.cpp
#include "api/robots.hpp"

#include <cctype>
#include <cstring>

#include <algorithm>
#include <atomic>
#include <functional>
#include <set>
#include <system_error>

#include "api/atomic_file.hpp"
#include "api/problem.hpp"

namespace fs = std::filesystem;

namespace chaindyn::api {

const char* RobotSourceName(RobotSource s) {
  switch (s) {
    case RobotSource::kBundled: return "bundled";
    case RobotSource::kUploaded: return "uploaded";
    default: return "inline";
  }
}

bool ValidRobotName(const std::string& name) {
  if (name.empty() || name.size() > 64 || name[0] == '.') return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
           c == '.';
  });
}

namespace {
std::atomic<std::uint64_t> next_id{1};

// A relative path of safe components (no "..", no absolute path, no hidden names).
bool SafeRelativePath(const std::string& p) {
  if (p.empty() || p.size() > 255 || p[0] == '/' || p.find('\\') != std::string::npos) return false;
  std::size_t start = 0;
  while (start <= p.size()) {
    const std::size_t end = p.find('/', start);
    const std::string part = p.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (part.empty() || part[0] == '.') return false;
    for (char c : part)
      if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
            c == '.' || c == '+'))
        return false;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return true;
}
}  // namespace

RobotRegistry::RobotRegistry(const Options& options) : options_(options) {}

urdf::LoadOptions RobotRegistry::load_options() const {
  urdf::LoadOptions lo;
  lo.package_paths = options_.package_paths;
  if (!options_.robots_dir.empty()) lo.package_paths.push_back(options_.robots_dir);
  if (!options_.data_dir.empty()) lo.package_paths.push_back(uploads_dir());
  lo.max_bytes = options_.limits.max_urdf_bytes;
  return lo;
}

RobotPtr RobotRegistry::Make(const std::string& name, RobotSource source, urdf::Robot&& robot, const fs::path& file) {
  auto e = std::make_shared<RobotEntry>();
  e->name = name;
  e->source = source;
  e->robot = std::make_shared<const urdf::Robot>(std::move(robot));
  e->id = next_id.fetch_add(1);
  e->urdf_path = file;
  if (!file.empty()) {
    std::error_code ec;
    e->mtime = fs::last_write_time(file, ec);
  }
  return e;
}

std::vector<std::string> RobotRegistry::LoadBundled() {
  std::vector<std::string> problems;
  if (options_.robots_dir.empty()) return problems;
  std::vector<fs::path> files;
  std::error_code ec;
  auto add_urdfs = [&](const fs::path& dir) {
    std::error_code e2;
    for (const auto& f : fs::directory_iterator(dir, e2))
      if (f.is_regular_file() && f.path().extension() == ".urdf") files.push_back(f.path());
  };
  add_urdfs(options_.robots_dir);
  for (const auto& d : fs::directory_iterator(options_.robots_dir, ec)) {
    if (!d.is_directory() || d.path().filename().string()[0] == '.') continue;
    add_urdfs(d.path());
    if (fs::is_directory(d.path() / "urdf")) add_urdfs(d.path() / "urdf");
  }
  std::sort(files.begin(), files.end());
  const urdf::LoadOptions lo = load_options();
  for (const auto& f : files) {
    const std::string name = f.stem().string();
    if (!ValidRobotName(name) || bundled_.count(name)) continue;
    try {
      auto entry = Make(name, RobotSource::kBundled, urdf::LoadUrdfFile(f, lo), f);
      std::unique_lock lock(mutex_);
      bundled_[name] = entry;
    } catch (const std::exception& e) {
      problems.push_back(f.string() + ": " + e.what());
    }
  }
  return problems;
}

RobotPtr RobotRegistry::LoadUploaded(const std::string& name) {
  if (options_.data_dir.empty()) return nullptr;
  const fs::path file = uploads_dir() / name / "robot.urdf";
  std::error_code ec;
  const auto mtime = fs::last_write_time(file, ec);
  if (ec) return nullptr;
  try {
    return Make(name, RobotSource::kUploaded, urdf::LoadUrdfFile(file, load_options()), file);
  } catch (const std::exception&) {
    return nullptr;  // stored uploads were validated; a broken one is treated as absent
  }
  (void)mtime;
}

RobotPtr RobotRegistry::Find(const std::string& name) {
  {
    std::shared_lock lock(mutex_);
    auto b = bundled_.find(name);
    if (b != bundled_.end()) return b->second;
  }
  if (!ValidRobotName(name) || options_.data_dir.empty()) return nullptr;
  RobotPtr cached;
  {
    std::shared_lock lock(mutex_);
    auto u = uploaded_.find(name);
    if (u != uploaded_.end()) cached = u->second;
  }
  // Another replica may have deleted or replaced it: the file on disk decides.
  std::error_code ec;
  const auto mtime = fs::last_write_time(uploads_dir() / name / "robot.urdf", ec);
  if (ec) {
    if (cached) {
      std::unique_lock lock(mutex_);
      uploaded_.erase(name);
    }
    return nullptr;
  }
  if (cached && cached->mtime == mtime) return cached;
  RobotPtr fresh = LoadUploaded(name);
  std::unique_lock lock(mutex_);
  if (fresh) uploaded_[name] = fresh;
  else uploaded_.erase(name);
  return fresh;
}

std::vector<RobotPtr> RobotRegistry::List() {
  std::vector<RobotPtr> out;
  {
    std::shared_lock lock(mutex_);
    for (const auto& [n, e] : bundled_) out.push_back(e);
  }
  if (options_.data_dir.empty()) return out;
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& d : fs::directory_iterator(uploads_dir(), ec))
    if (d.is_directory() && ValidRobotName(d.path().filename().string())) names.push_back(d.path().filename().string());
  std::sort(names.begin(), names.end());
  for (const auto& n : names) {
    {
      std::shared_lock lock(mutex_);
      if (bundled_.count(n)) continue;
    }
    if (RobotPtr r = Find(n)) out.push_back(r);
  }
  return out;
}

RobotPtr RobotRegistry::Inline(const std::string& urdf_text, const fs::path& base_dir) {
  const fs::path base = !base_dir.empty()              ? base_dir
                        : options_.robots_dir.empty() ? fs::current_path()
                                                      : options_.robots_dir;
  const std::string key = base.string() + '\0' + urdf_text;
  {
    std::lock_guard lock(inline_mutex_);
    for (auto it = inline_.begin(); it != inline_.end(); ++it) {
      if (it->first == key) {
        inline_.splice(inline_.begin(), inline_, it);
        return inline_.front().second;
      }
    }
  }
  RobotPtr e = Make("inline", RobotSource::kInline, urdf::LoadUrdfString(urdf_text, base, load_options()), {});
  std::lock_guard lock(inline_mutex_);
  inline_.emplace_front(key, e);
  while (inline_.size() > options_.limits.inline_robot_cache) inline_.pop_back();
  return e;
}

RobotPtr RobotRegistry::Upload(const std::string& name, const std::string& urdf_text,
                               const std::vector<UploadFile>& files) {
  if (!ValidRobotName(name))
    throw Invalid("", "robot name \"" + name + "\" must be 1-64 characters of A-Z a-z 0-9 _ - . (query ?name=)");
  if (options_.data_dir.empty()) throw ApiError(503, "no-data-dir", "uploads disabled", "the server has no --data dir");
  {
    std::shared_lock lock(mutex_);
    if (bundled_.count(name))
      throw ApiError(409, "conflict", "conflict", "\"" + name + "\" is a bundled robot and cannot be replaced");
  }
  if (urdf_text.size() > options_.limits.max_urdf_bytes)
    throw LimitExceeded("", "the URDF has " + std::to_string(urdf_text.size()) + " bytes, more than the limit",
                        "max-urdf-bytes", static_cast<double>(options_.limits.max_urdf_bytes));
  for (const auto& f : files)
    if (!SafeRelativePath(f.path) || f.path == "robot.urdf")
      throw Invalid("", "file name \"" + f.path + "\" is not a safe relative path");
  // A file that is also a folder of another ("meshes" and "meshes/a.stl", "robot.urdf/x") cannot
  // be written: a 400, not a filesystem error and a 500 (found by fuzz/fuzz_api_request).
  std::set<std::string> names{"robot.urdf"};
  for (const auto& f : files) names.insert(f.path);
  for (const auto& f : files)
    for (std::size_t slash = f.path.find('/'); slash != std::string::npos; slash = f.path.find('/', slash + 1))
      if (names.count(f.path.substr(0, slash)))
        throw Invalid("", "file names \"" + f.path.substr(0, slash) + "\" and \"" + f.path +
                              "\" conflict: a file cannot also be a folder");
  // Uploaded meshes are untrusted input to assimp: only binary/ASCII STL and OBJ without
  // `mtllib`. assimp 5.2.5's COLLADA importer crashes or exhausts memory on small hostile files,
  // and its OBJ importer opens any file an `mtllib` line names (docs/fuzzing.md, findings 5-7).
  // The bundled robots' COLLADA meshes are trusted and still load.
  for (const auto& f : files) {
    std::string ext = fs::path(f.path).extension().string();
    for (auto& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (ext != ".stl" && ext != ".obj")
      throw ApiError(415, "unsupported-mesh", "unsupported mesh format",
                     "file \"" + f.path + "\": uploads carry STL or OBJ meshes only (COLLADA and other " +
                         "formats are accepted for bundled robots only: assimp's importers are not safe on untrusted files)");
    if (ext == ".obj") {
      for (std::size_t pos = f.content.find("mtllib"); pos != std::string::npos; pos = f.content.find("mtllib", pos + 1)) {
        std::size_t b = pos;
        while (b > 0 && (f.content[b - 1] == ' ' || f.content[b - 1] == '\t')) --b;
        if (b == 0 || f.content[b - 1] == '\n' || f.content[b - 1] == '\r')
          throw ApiError(415, "unsupported-mesh", "unsupported mesh feature",
                         "file \"" + f.path + "\": OBJ 'mtllib' is not accepted in uploads (assimp would open the file it names)");
      }
    }
  }
  const fs::path root = uploads_dir();
  std::error_code ec;
  fs::create_directories(root, ec);
  if (fs::exists(root / name / "robot.urdf", ec))
    throw ApiError(409, "conflict", "conflict", "a robot called \"" + name + "\" exists; DELETE it first");
  // Written into a temp folder (every file fsynced), validated, then renamed into place: a
  // crash (kill -9, power loss) at any point leaves the robot complete or absent, never half
  // written; the temp folder it leaves is never listed and is swept at start-up once it is an
  // hour old (server/main.cpp). A full disk is a 507, any other write failure a 503, and the
  // temp folder is removed (tests/deploy/faults.sh cases 1 and 2).
  const fs::path tmp = root / (".tmp-" + RandomHex(8) + "-" + name);
  // The detail names the errno, not the server's paths.
  auto storage_failure = [&](int error) {
    fs::remove_all(tmp, ec);
    throw StorageError(error, "the upload");
  };
  try {
    fs::create_directories(tmp);
    for (const auto& f : files) {
      const fs::path p = tmp / f.path;
      fs::create_directories(p.parent_path());
      WriteFileSynced(p, f.content);
      SyncDir(p.parent_path());
    }
    WriteFileSynced(tmp / "robot.urdf", urdf_text);
    SyncDir(tmp);
    // Validate before it becomes visible (mesh paths are re-resolved after the rename).
    (void)urdf::LoadUrdfFile(tmp / "robot.urdf", load_options());
    fs::rename(tmp, root / name, ec);
    // rename(2) onto a non-empty folder: another upload of the same name won the race.
    if (ec == std::errc::directory_not_empty || ec == std::errc::file_exists)
      throw ApiError(409, "conflict", "conflict", "a robot called \"" + name + "\" exists; DELETE it first");
    if (ec) throw fs::filesystem_error("cannot rename the upload into place", tmp, root / name, ec);
    SyncDir(root);
  } catch (const FileError& e) {
    storage_failure(e.error());
  } catch (const fs::filesystem_error& e) {
    storage_failure(e.code().value());
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  RobotPtr r = LoadUploaded(name);
  if (!r) throw std::runtime_error("uploaded robot could not be reloaded");
  std::unique_lock lock(mutex_);
  uploaded_[name] = r;
  return r;
}

void RobotRegistry::Delete(const std::string& name) {
  {
    std::shared_lock lock(mutex_);
    if (bundled_.count(name))
      throw ApiError(409, "conflict", "conflict", "\"" + name + "\" is a bundled robot and cannot be deleted");
  }
  if (!ValidRobotName(name) || options_.data_dir.empty() || !fs::exists(uploads_dir() / name))
    throw NotFound("no uploaded robot called \"" + name + "\"");
  const fs::path trash = uploads_dir() / (".trash-" + RandomHex(8));
  std::error_code ec;
  fs::rename(uploads_dir() / name, trash, ec);
  if (ec) throw NotFound("no uploaded robot called \"" + name + "\"");
  SyncDir(uploads_dir());
  fs::remove_all(trash, ec);
  std::unique_lock lock(mutex_);
  uploaded_.erase(name);
}

Data& ThreadData(const RobotEntry& robot) {
  struct Slot {
    std::uint64_t id;
    std::shared_ptr<const urdf::Robot> keep;  // the Data is sized for this model
    std::unique_ptr<Data> data;
  };
  static thread_local std::vector<Slot> slots;
  for (std::size_t i = 0; i < slots.size(); ++i) {
    if (slots[i].id == robot.id) {
      if (i != 0) std::swap(slots[i], slots[0]);
      return *slots[0].data;
    }
  }
  if (slots.size() >= 8) slots.pop_back();
  slots.insert(slots.begin(), Slot{robot.id, robot.robot, std::make_unique<Data>(robot.robot->model)});
  return *slots[0].data;
}

}  // namespace chaindyn::api
