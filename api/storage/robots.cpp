// chaindyn/api/storage/robots.cpp
#include "api/storage/robots.hpp"

#include <strings.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstring>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <system_error>

#include "api/storage/atomic_file.hpp"
#include "api/wire/problem.hpp"
#include "core/urdf/mesh_uri.hpp"
#include "meshconv/client.hpp"
#include "render/mesh_cache.hpp"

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
// Beside robot.urdf: one line "URI<TAB>stored path" per <mesh filename> an uploaded part provides.
constexpr const char* kMeshPartsFile = "mesh-parts.tsv";
// An uploaded archive's files are stored under this folder of the robot's.
constexpr const char* kArchiveFolder = "archive/";
// Beside robot.urdf: one line "stored path<TAB>reason" per visual mesh the converter refused at
// upload (the robot is kept and draws it as a placeholder).
constexpr const char* kMeshFailuresFile = "mesh-failures.tsv";
// Beside robot.urdf: the client the upload is attributed to (a hidden name: no part can have it).
constexpr const char* kOwnerFile = ".owner";

std::string LowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (auto& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return ext;
}

bool IsMeshExtension(const std::string& ext) {
  return ext == ".dae" || ext == ".obj" || ext == ".stl" || ext == ".ply";
}

// Where a part is stored inside the robot's folder: its name with the scheme taken off
// ("package://pkg/m/a.dae" and "package:///pkg/m/a.dae" -> "pkg/m/a.dae", "file://m/a.stl" ->
// "m/a.stl", "./m/a.stl" -> "m/a.stl"); SafeRelativePath then checks what is left.
std::string StoredPartPath(std::string name) {
  for (const char* scheme : {"package://", "file://"})
    if (name.rfind(scheme, 0) == 0) {
      name.erase(0, std::strlen(scheme));
      if (!name.empty() && name[0] == '/' && scheme[0] == 'p') name.erase(0, 1);
      break;
    }
  while (name.rfind("./", 0) == 0) name.erase(0, 2);
  return name;
}

// Sets each part's stored path and returns the parts table: the URDF's mesh URIs mapped to the
// parts that provide them (core/urdf/mesh_uri.hpp MatchMeshParts). Throws UrdfError.
std::string MapUploadedParts(const std::string& urdf_text, std::vector<UploadFile>& files) {
  std::vector<std::string> part_names;
  for (auto& f : files) {
    f.stored = StoredPartPath(f.path);
    part_names.push_back(f.path);
  }
  const std::map<std::string, std::string> match = urdf::MatchMeshParts(urdf::MeshUris(urdf_text), part_names);
  std::string table;
  for (const auto& [uri, part] : match) {
    if (uri.find_first_of("\t\n\r") != std::string::npos) continue;  // cannot be a table line
    for (const auto& f : files)
      if (f.path == part) {
        table += uri + '\t' + f.stored + '\n';
        break;
      }
  }
  return table;
}

// Converts every mesh of an upload in the confined converter (meshconv/client.hpp), once: into
// the renderer's converted-file cache under the name the robot's folder will have (`final`; the
// rename into place keeps each file's identity), so drawing it reads that conversion
// (render/mesh_cache.hpp ConvertIntoCache). A mesh a <visual> names (`visual`: stored paths) that
// the converter refuses is no refusal of the robot, whose dynamics are fine: it is written to
// kMeshFailuresFile in `dir` and drawn as a placeholder. Any other file it refuses is a 422
// naming it. `meshes`: stored path -> the name the client gave the file.
void ConvertUploadedMeshes(const fs::path& dir, const fs::path& final,
                           const std::vector<std::pair<fs::path, std::string>>& meshes,
                           const std::set<std::string>& visual) {
  std::string failures;
  for (const auto& [m, given] : meshes) {
    CheckThreadDeadline();  // the request's --compute-timeout, between files
    const meshconv::ConvertResult r = render::ConvertIntoCache(dir / m, final / m);
    if (r.ok) continue;
    std::string reason = r.reason.empty() ? r.error : r.reason;
    if (!visual.count(m.generic_string()))
      throw ApiError(422, "mesh-conversion-failed", "mesh conversion failed", "file \"" + given + "\": " + reason);
    for (char& c : reason)
      if (c == '\t' || c == '\n' || c == '\r') c = ' ';
    failures += m.generic_string() + '\t' + reason + '\n';
  }
  if (!failures.empty()) WriteFileSynced(dir / kMeshFailuresFile, failures);
}

// The stored paths of a parts table ("URI<TAB>stored path" lines).
std::set<std::string> StoredPaths(const std::string& table) {
  std::set<std::string> out;
  std::istringstream in(table);
  std::string line;
  while (std::getline(in, line))
    if (const std::size_t tab = line.find('\t'); tab != std::string::npos) out.insert(line.substr(tab + 1));
  return out;
}

// Appends `more` to the robot's load warnings (structured and as sentences).
void AddWarnings(urdf::Robot& robot, const std::vector<urdf::Warning>& more) {
  for (const auto& w : more) {
    robot.load_warnings.push_back(w);
    robot.warnings.push_back(w.detail);
  }
}

// kMeshFailuresFile of an uploaded robot's folder as warnings, one per visual mesh URI.
std::vector<urdf::Warning> MeshFailures(const fs::path& dir, const urdf::Robot& robot) {
  std::vector<urdf::Warning> out;
  std::ifstream in(dir / kMeshFailuresFile);
  std::string line;
  std::set<std::string> seen;
  while (std::getline(in, line)) {
    const std::size_t tab = line.find('\t');
    if (tab == std::string::npos) continue;
    std::error_code ec;
    const fs::path file = fs::weakly_canonical(dir / line.substr(0, tab), ec);
    for (const auto& v : robot.visuals)
      if (!v.mesh_path.empty() && v.mesh_path == file && seen.insert(v.mesh_uri).second)
        out.push_back({v.link, "mesh_failed",
                       "link '" + v.link + "': mesh '" + v.mesh_uri + "' cannot be converted (" + line.substr(tab + 1) +
                           "); drawn as a placeholder"});
  }
  return out;
}
}  // namespace

RobotRegistry::RobotRegistry(const Options& options) : options_(options) {}

// The package roots of bundled and inline robots: --package-path, then --robots. Never the
// uploads folder: one upload's files are not another robot's packages.
urdf::LoadOptions RobotRegistry::load_options() const {
  urdf::LoadOptions lo;
  lo.package_paths = options_.package_paths;
  if (!options_.robots_dir.empty()) lo.package_paths.push_back(options_.robots_dir);
  lo.max_bytes = options_.limits.max_urdf_bytes;
  // The routes take fixed-base coordinates (q of the joints alone): a robot whose URDF floats
  // it is served bolted to the world at the identity, and says so (Make).
  lo.base = urdf::BaseMode::kFixed;
  return lo;
}

// An uploaded robot is self-contained: its meshes are the files it was uploaded with (the parts
// table; relative URIs inside its folder), no package root of the server, so a mesh the upload
// lacks is a mesh_missing warning whatever the server has installed.
urdf::LoadOptions RobotRegistry::UploadLoadOptions(const fs::path& dir, bool strict) const {
  urdf::LoadOptions lo = load_options();
  lo.package_paths.clear();
  lo.strict = strict;
  std::ifstream in(dir / kMeshPartsFile);
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t tab = line.find('\t');
    if (tab != std::string::npos) lo.mesh_files[line.substr(0, tab)] = dir / line.substr(tab + 1);
  }
  return lo;
}

RobotPtr RobotRegistry::Make(const std::string& name, RobotSource source, urdf::Robot&& robot, const fs::path& file) {
  if (robot.floating_in_urdf && !robot.model.floating)
    AddWarnings(robot, {{robot.model.base_name, "served_fixed_base",
                         "the URDF's floating joint from '" + robot.dropped_world_link +
                             "' makes this a floating robot; the routes serve it with its root link bolted to the "
                             "world at the identity (q, qd and tau over the joints alone)"}});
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
  // As an upload of the folder as a package archive: the packages under --robots (and
  // --package-path) resolve package:// URIs, and every mesh goes through the confined converter
  // now (once: a later start finds its conversion in the cache); a robot with a mesh the
  // converter refuses is reported and kept, the mesh drawn as a placeholder, as such an upload is.
  const urdf::LoadOptions lo = load_options();
  for (const auto& f : files) {
    const std::string name = f.stem().string();
    if (!ValidRobotName(name) || bundled_.count(name)) continue;
    try {
      urdf::Robot robot = urdf::LoadUrdfFile(f, lo);
      std::vector<urdf::Warning> failures;
      for (const fs::path& mesh : robot.meshes) {
        const meshconv::ConvertResult r = render::EnsureConverted(mesh);
        if (r.ok) continue;
        const std::string rel = mesh.lexically_relative(options_.robots_dir).generic_string();
        problems.push_back(f.string() + ": mesh '" + rel + "' cannot be converted: " + r.reason +
                           " (the robot is kept; the mesh is drawn as a placeholder)");
        for (const auto& v : robot.visuals)
          if (v.mesh_path == mesh) {
            failures.push_back({v.link, "mesh_failed",
                                "link '" + v.link + "': mesh '" + v.mesh_uri + "' cannot be converted (" + r.reason +
                                    "); drawn as a placeholder"});
            break;
          }
      }
      AddWarnings(robot, failures);
      auto entry = Make(name, RobotSource::kBundled, std::move(robot), f);
      std::unique_lock lock(mutex_);
      bundled_[name] = entry;
    } catch (const std::exception& e) { problems.push_back(f.string() + ": not loaded: " + e.what()); }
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
    urdf::Robot robot = urdf::LoadUrdfFile(file, UploadLoadOptions(file.parent_path(), false));
    AddWarnings(robot, MeshFailures(file.parent_path(), robot));
    return Make(name, RobotSource::kUploaded, std::move(robot), file);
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

std::string RobotRegistry::SameNameIgnoringCase(const std::string& name) {
  auto same = [&](const std::string& other) {
    return other != name && other.size() == name.size() && strncasecmp(other.c_str(), name.c_str(), name.size()) == 0;
  };
  {
    std::shared_lock lock(mutex_);
    for (const auto& [n, e] : bundled_)
      if (same(n)) return n;
  }
  std::error_code ec;
  for (const auto& d : fs::directory_iterator(uploads_dir(), ec)) {
    const std::string n = d.path().filename().string();
    if (ValidRobotName(n) && same(n) && fs::exists(d.path() / "robot.urdf")) return n;
  }
  return {};
}

void RobotRegistry::CheckUpload(const std::string& name, const std::string& urdf_text) {
  if (!ValidRobotName(name))
    throw Invalid("", "robot name \"" + name + "\" must be 1-64 characters of A-Z a-z 0-9 _ - . (query ?name=)");
  if (options_.data_dir.empty()) throw ApiError(503, "no-data-dir", "uploads disabled", "the server has no --data dir");
  {
    std::shared_lock lock(mutex_);
    if (bundled_.count(name))
      throw ApiError(409, "conflict", "conflict", "\"" + name + "\" is a bundled robot and cannot be replaced");
  }
  // Names are unique case-insensitively: "UR5" beside the bundled "ur5" would be one robot to a
  // reader (and one file on a case-insensitive file system).
  const std::string existing = SameNameIgnoringCase(name);
  if (!existing.empty())
    throw ApiError(409, "conflict", "conflict",
                   "robot \"" + existing + "\" exists; names are unique regardless of case, so \"" + name +
                       "\" cannot be uploaded beside it");
  if (urdf_text.size() > options_.limits.max_urdf_bytes)
    throw LimitExceeded("", "the URDF has " + std::to_string(urdf_text.size()) + " bytes, more than the limit",
                        "max-urdf-bytes", static_cast<double>(options_.limits.max_urdf_bytes));
}

RobotRegistry::Holdings RobotRegistry::OwnerHoldings(const std::string& owner) {
  Holdings h;
  if (!options_.data_dir.empty()) {
    std::error_code ec;
    for (const auto& d : fs::directory_iterator(uploads_dir(), ec)) {
      if (!d.is_directory() || !ValidRobotName(d.path().filename().string())) continue;
      std::string who;
      if (!ReadFile(d.path() / kOwnerFile, who) || who != owner) continue;
      ++h.robots;
      h.bytes += FolderBytes(d.path());
    }
  }
  std::lock_guard lock(share_mutex_);
  if (auto it = in_progress_.find(owner); it != in_progress_.end()) {
    h.robots += it->second.robots;
    h.bytes += it->second.bytes;
  }
  return h;
}

void RobotRegistry::ReserveShare(const std::string& owner, std::uint64_t bytes) {
  const Limits& l = options_.limits;
  // One check and reservation at a time, so that two uploads of one client cannot both take
  // the last room (the folder scan is short: a client holds at most --max-robots robots).
  static std::mutex check_mutex;
  std::lock_guard check(check_mutex);
  const Holdings h = OwnerHoldings(owner);
  if (l.max_robots != 0 && h.robots + 1 > l.max_robots) {
    ApiError e(429, "too-many-robots", "too many robots",
               "client " + owner + " has " + std::to_string(h.robots) + " uploaded robots, its share is " +
                   std::to_string(l.max_robots) + " (--max-robots): DELETE /robots/{name} one first");
    e.limit_name = "max-robots";
    e.limit_value = static_cast<double>(l.max_robots);
    e.share = {owner, h.robots, 1, l.max_robots};
    throw e;
  }
  if (l.max_robot_store_bytes != 0 && h.bytes + bytes > l.max_robot_store_bytes) {
    ApiError e(507, "client-robot-store-full", "client's share of the robot store full",
               "client " + owner + " holds " + std::to_string(h.bytes) + " bytes of uploads; this one has " +
                   std::to_string(bytes) + ", over its share of " + std::to_string(l.max_robot_store_bytes) +
                   " bytes (--max-robot-store-bytes): DELETE /robots/{name} frees one");
    e.limit_name = "max-robot-store-bytes";
    e.limit_value = static_cast<double>(l.max_robot_store_bytes);
    e.share = {owner, h.bytes, bytes, l.max_robot_store_bytes};
    throw e;
  }
  std::lock_guard lock(share_mutex_);
  Holdings& p = in_progress_[owner];
  ++p.robots;
  p.bytes += bytes;
}

void RobotRegistry::ReleaseShare(const std::string& owner, std::uint64_t bytes) {
  std::lock_guard lock(share_mutex_);
  auto it = in_progress_.find(owner);
  if (it == in_progress_.end()) return;
  --it->second.robots;
  it->second.bytes -= bytes;
  if (it->second.robots == 0) in_progress_.erase(it);
}

RobotPtr RobotRegistry::Upload(const std::string& name, const std::string& urdf_text,
                               std::vector<UploadFile> files, bool strict, const std::string& owner) {
  CheckUpload(name, urdf_text);
  const std::string parts_table = MapUploadedParts(urdf_text, files);
  for (const auto& f : files)
    if (!SafeRelativePath(f.stored) || f.stored == "robot.urdf" || f.stored == kMeshPartsFile ||
        f.stored == kMeshFailuresFile || f.stored.rfind(kArchiveFolder, 0) == 0)
      throw Invalid("", "file name \"" + f.path + "\" is not a safe relative path (nor a mesh URI the URDF names)");
  // A file that is also a folder of another ("meshes" and "meshes/a.stl", "robot.urdf/x") cannot
  // be written: a 400, not a filesystem error and a 500 (found by fuzz/fuzz_api_request).
  std::set<std::string> names{"robot.urdf", kMeshPartsFile};
  for (const auto& f : files)
    if (!names.insert(f.stored).second) throw Invalid("", "two files are stored as \"" + f.stored + "\"");
  for (const auto& f : files)
    for (std::size_t slash = f.stored.find('/'); slash != std::string::npos; slash = f.stored.find('/', slash + 1))
      if (names.count(f.stored.substr(0, slash)))
        throw Invalid("", "file names \"" + f.stored.substr(0, slash) + "\" and \"" + f.stored +
                              "\" conflict: a file cannot also be a folder");
  for (const auto& f : files) {
    const std::string ext = LowerExtension(f.stored);
    if (!IsMeshExtension(ext) && ext != ".mtl" && ext != ".png" && ext != ".jpg" && ext != ".jpeg")
      throw ApiError(415, "unsupported-mesh", "unsupported mesh format",
                     "file \"" + f.path + "\": uploads carry DAE, OBJ (with its MTL), STL or PLY meshes " +
                         "(and .mtl, .png, .jpg files beside them)");
  }
  return Store(name, urdf_text, files, strict, owner, [&](const fs::path& tmp) {
    WriteFileSynced(tmp / kMeshPartsFile, parts_table);
    // Every mesh goes through the confined converter now: a visual mesh it cannot convert (a
    // crash, an out-of-memory, a timeout, a corrupt file) becomes a placeholder and a warning;
    // any other file it cannot convert is refused with the upload.
    std::vector<std::pair<fs::path, std::string>> meshes;
    for (const auto& f : files)
      if (IsMeshExtension(LowerExtension(f.stored))) meshes.emplace_back(f.stored, f.path);
    ConvertUploadedMeshes(tmp, uploads_dir() / name, meshes, StoredPaths(parts_table));
  });
}

RobotPtr RobotRegistry::UploadArchive(const std::string& name, const std::string& urdf_in_archive,
                                      std::vector<ArchiveFile> entries, bool strict, const std::string& owner) {
  const ArchiveFile* urdf_entry = nullptr;
  for (const auto& e : entries)
    if (e.path == urdf_in_archive) urdf_entry = &e;
  if (!urdf_entry)
    throw Invalid("", "the archive has no file \"" + urdf_in_archive + "\" (?urdf= names the URDF inside the archive)");
  const std::string urdf_text = urdf_entry->content;
  CheckUpload(name, urdf_text);
  std::vector<UploadFile> files;
  for (auto& e : entries) files.push_back({e.path, std::move(e.content), std::string(kArchiveFolder) + e.path});
  return Store(name, urdf_text, files, strict, owner, [&](const fs::path& tmp) {
    // The packages of the archive are its only package root: the URDF loads from its place in
    // the archive, and each mesh it resolves is kept as a parts-table row, so robot.urdf beside
    // the table loads the same files.
    urdf::LoadOptions lo = load_options();
    lo.strict = strict;
    lo.package_paths = {tmp / kArchiveFolder};
    const urdf::Robot robot = urdf::LoadUrdfFile(tmp / kArchiveFolder / urdf_in_archive, lo);
    const fs::path base = fs::canonical(tmp);
    std::map<std::string, std::string> table;
    std::vector<std::pair<fs::path, std::string>> meshes;
    for (const auto& v : robot.visuals) {
      if (v.mesh_path.empty() || table.count(v.mesh_uri)) continue;
      const fs::path rel = v.mesh_path.lexically_relative(base);
      if (rel.empty() || *rel.begin() == "..") continue;  // outside the archive: resolves as usual
      if (v.mesh_uri.find_first_of("\t\n\r") != std::string::npos) continue;
      table[v.mesh_uri] = rel.generic_string();
      const std::string in_archive = rel.generic_string().substr(std::strlen(kArchiveFolder));
      if (std::none_of(meshes.begin(), meshes.end(), [&](const auto& m) { return m.first == rel; }))
        meshes.emplace_back(rel, in_archive);
    }
    // Collision meshes resolve through the same table (their hulls are made when a contact
    // simulation first needs them), but are not drawn, so they are not converted here.
    for (const auto& c : robot.collisions) {
      if (c.mesh_path.empty() || table.count(c.mesh_uri)) continue;
      const fs::path rel = c.mesh_path.lexically_relative(base);
      if (rel.empty() || *rel.begin() == "..") continue;
      if (c.mesh_uri.find_first_of("\t\n\r") != std::string::npos) continue;
      table[c.mesh_uri] = rel.generic_string();
    }
    std::string text;
    for (const auto& [uri, rel] : table) text += uri + '\t' + rel + '\n';
    WriteFileSynced(tmp / kMeshPartsFile, text);
    ConvertUploadedMeshes(tmp, uploads_dir() / name, meshes, StoredPaths(text));  // the visual meshes
  });
}

RobotPtr RobotRegistry::Store(const std::string& name, const std::string& urdf_text,
                              const std::vector<UploadFile>& files, bool strict, const std::string& owner,
                              const std::function<void(const fs::path&)>& prepare) {
  const fs::path root = uploads_dir();
  std::error_code ec;
  fs::create_directories(root, ec);
  if (fs::exists(root / name / "robot.urdf", ec))
    throw ApiError(409, "conflict", "conflict", "a robot called \"" + name + "\" exists; DELETE it first");
  std::uint64_t bytes = urdf_text.size();
  for (const auto& f : files) bytes += f.content.size();
  ReserveShare(owner, bytes);
  struct Release {
    RobotRegistry& r;
    const std::string& owner;
    std::uint64_t bytes;
    ~Release() { r.ReleaseShare(owner, bytes); }
  } release{*this, owner, bytes};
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
      const fs::path p = tmp / f.stored;
      fs::create_directories(p.parent_path());
      WriteFileSynced(p, f.content);
      SyncDir(p.parent_path());
    }
    WriteFileSynced(tmp / "robot.urdf", urdf_text);
    WriteFileSynced(tmp / kOwnerFile, owner);
    prepare(tmp);
    SyncDir(tmp);
    // Validate before it becomes visible (mesh paths are re-resolved after the rename).
    (void)urdf::LoadUrdfFile(tmp / "robot.urdf", UploadLoadOptions(tmp, strict));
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

std::string RobotRegistry::OwnerOf(const std::string& name) const {
  std::string who;
  if (!ValidRobotName(name) || options_.data_dir.empty() || !ReadFile(uploads_dir() / name / kOwnerFile, who))
    return {};
  return who;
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
  const fs::path folder = fs::weakly_canonical(uploads_dir() / name, ec);  // as its meshes were read
  fs::rename(uploads_dir() / name, trash, ec);
  if (ec) throw NotFound("no uploaded robot called \"" + name + "\"");
  SyncDir(uploads_dir());
  fs::remove_all(trash, ec);
  render::PruneMeshCache(folder);  // its converted meshes go with it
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

CoupledData& ThreadCoupledData(const RobotEntry& robot) {
  struct Slot {
    std::uint64_t id;
    std::shared_ptr<const urdf::Robot> keep;  // the CoupledData is sized for this model
    std::unique_ptr<CoupledData> data;
  };
  static thread_local std::vector<Slot> slots;
  for (std::size_t i = 0; i < slots.size(); ++i) {
    if (slots[i].id == robot.id) {
      if (i != 0) std::swap(slots[i], slots[0]);
      return *slots[0].data;
    }
  }
  if (slots.size() >= 8) slots.pop_back();
  slots.insert(slots.begin(),
               Slot{robot.id, robot.robot, std::make_unique<CoupledData>(robot.robot->model, robot.robot->coupling)});
  return *slots[0].data;
}

}  // namespace chaindyn::api
