#include "render/mesh_cache.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <system_error>

#include "meshconv/format.hpp"

namespace chaindyn::render {
namespace fs = std::filesystem;

namespace {

// The identity of the file now: a replaced, rewritten or created file gets a new stamp.
std::string FileStamp(const fs::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "";
  return std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino) + ":" + std::to_string(st.st_size) + ":" +
         std::to_string(st.st_mtim.tv_sec) + "." + std::to_string(st.st_mtim.tv_nsec);
}

// 64-bit FNV-1a: names the cache files; the .key file beside each settles collisions.
std::uint64_t Fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

std::string ReadFile(const fs::path& path, std::uintmax_t max_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  std::string bytes;
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    bytes.append(buf, static_cast<std::size_t>(in.gcount()));
    if (bytes.size() > max_bytes) return "";
  }
  return bytes;
}

// Writes `bytes` to `path` whole: a temporary file renamed over it.
bool WriteFileAtomically(const fs::path& path, const std::string& bytes) {
  const fs::path tmp = path.string() + ".tmp" + std::to_string(::getpid()) + "." + std::to_string(Fnv1a(bytes) & 0xffff);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()))) return false;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) fs::remove(tmp, ec);
  return !ec;
}

meshconv::ConvertLimits ConverterLimits(const MeshLimits& limits) {
  meshconv::ConvertLimits c = limits.convert;
  c.max_input_bytes = limits.max_file_bytes;
  c.max_triangles = limits.max_triangles;
  return c;
}

std::uint64_t OutputCap(const MeshLimits& limits) {
  return 40 + 32ull * 4096 + (24ull * 3 + 12) * limits.max_triangles;  // .cdm bytes of max_triangles
}

// Mesh (renderer's view) of a validated TriMesh.
std::shared_ptr<Mesh> ToMesh(meshconv::TriMesh&& tm, const fs::path& source) {
  auto mesh = std::make_shared<Mesh>();
  mesh->path = source;
  for (auto& sm : tm.submeshes) {
    MeshPart part;
    part.positions = std::move(sm.positions);
    part.normals = std::move(sm.normals);
    part.indices = std::move(sm.indices);
    part.color = urdf::Color{sm.color[0], sm.color[1], sm.color[2], sm.opacity};
    part.has_color = sm.has_color;
    mesh->triangles += part.indices.size() / 3;
    mesh->vertices += part.positions.size() / 3;
    mesh->parts.push_back(std::move(part));
  }
  mesh->bounds = AlignedBox3d(Vector3d(tm.bounds_min[0], tm.bounds_min[1], tm.bounds_min[2]),
                              Vector3d(tm.bounds_max[0], tm.bounds_max[1], tm.bounds_max[2]));
  return mesh;
}

std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> out;
  std::size_t a = 0;
  for (std::size_t b; (b = text.find('\n', a)) != std::string::npos; a = b + 1)
    if (b > a) out.push_back(text.substr(a, b - a));
  if (a < text.size()) out.push_back(text.substr(a));
  return out;
}

}  // namespace

fs::path DefaultMeshCacheDir() {
  std::error_code ec;
  fs::path tmp = fs::temp_directory_path(ec);
  if (ec) tmp = "/tmp";
  return tmp / ("chaindyn-mesh-cache-" + std::to_string(::getuid()));
}

std::shared_ptr<const Mesh> ReadConvertedMesh(const fs::path& path, const MeshLimits& limits) {
  const std::string bytes = ReadFile(path, OutputCap(limits));
  if (bytes.empty()) throw MeshError(path, "cannot read the converted mesh (missing or over the size limit)");
  meshconv::FormatLimits fl;
  fl.max_triangles = limits.max_triangles;
  try {
    return ToMesh(meshconv::ReadTriMesh(bytes, fl), path);
  } catch (const meshconv::FormatError& e) {
    throw MeshError(path, std::string("invalid converted mesh: ") + e.what());
  }
}

namespace {

fs::path CacheDir(const MeshLimits& limits) {
  return limits.cache_dir.empty() ? DefaultMeshCacheDir() : limits.cache_dir;
}

// The cache entry of a source file with the identity `stamp`, read as `source` (canonical).
struct CacheEntry {
  std::string key;      // identity key: see the header
  std::string source;   // "source <canonical path>\n": the .key's line after the key (PruneMeshCache)
  fs::path cdm, key_file;
};

CacheEntry EntryOf(const fs::path& dir, const fs::path& source, const std::string& stamp, const MeshLimits& limits) {
  CacheEntry e;
  e.key = "file " + stamp + "\nformat " + std::to_string(meshconv::kFormatVersion) + "\ntriangles " +
          std::to_string(limits.max_triangles) + "\ncollada_up_axis " +
          (limits.convert.collada_honour_up_axis ? "honour" : "ignore") + "\n";
  e.source = "source " + source.string() + "\n";
  char name[17];
  std::snprintf(name, sizeof name, "%016llx", static_cast<unsigned long long>(Fnv1a(e.key)));
  e.cdm = dir / (std::string(name) + ".cdm");
  e.key_file = dir / (std::string(name) + ".key");
  return e;
}

// Converts `source` into the entry: the .cdm, then the .key (the key, then the conversion's
// warnings), then bounds the folder.
meshconv::ConvertResult ConvertEntry(const fs::path& source, const CacheEntry& e, const MeshLimits& limits) {
  const meshconv::ConvertResult r = meshconv::ConvertMesh(source, e.cdm, ConverterLimits(limits));
  if (!r.ok) return r;
  std::string text = e.key + e.source;
  for (const std::string& w : r.warnings) text += w + "\n";
  WriteFileAtomically(e.key_file, text);
  BoundMeshCache(limits);
  return r;
}

}  // namespace

std::shared_ptr<const Mesh> LoadMesh(const fs::path& path, const MeshLimits& limits) {
  std::error_code ec;
  if (!meshconv::IsSupportedMeshExtension(path.extension().string()))
    throw MeshError(path, "unsupported mesh format '" + path.extension().string() + "' (STL, OBJ, DAE and PLY are supported)");
  if (!fs::is_regular_file(path, ec)) throw MeshError(path, "file does not exist or is not a regular file");
  const fs::path dir = CacheDir(limits);
  fs::create_directories(dir, ec);
  if (ec) throw MeshError(path, "cannot create the mesh cache folder " + dir.string() + ": " + ec.message());
  const CacheEntry e = EntryOf(dir, fs::weakly_canonical(path, ec), FileStamp(path), limits);
  const std::string stored = ReadFile(e.key_file, 1 << 20);
  std::shared_ptr<Mesh> mesh;
  std::vector<std::string> warnings;
  if (stored.rfind(e.key, 0) == 0 && fs::exists(e.cdm, ec)) {  // hit (converted here or at upload)
    try {
      mesh = std::const_pointer_cast<Mesh>(ReadConvertedMesh(e.cdm, limits));
      warnings = SplitLines(stored.substr(stored.find('\n', e.key.size()) + 1));  // after the source line
      fs::last_write_time(e.key_file, fs::file_time_type::clock::now(), ec);  // recently used (BoundMeshCache)
    } catch (const MeshError&) {
      mesh = nullptr;  // pruned or replaced meanwhile: convert again
    }
  }
  if (!mesh) {  // miss: convert
    const meshconv::ConvertResult r = ConvertEntry(path, e, limits);
    if (!r.ok) throw MeshError(path, r.reason);
    warnings = r.warnings;
    mesh = std::const_pointer_cast<Mesh>(ReadConvertedMesh(e.cdm, limits));
  }
  mesh->path = path;
  mesh->warnings = std::move(warnings);
  return mesh;
}

meshconv::ConvertResult ConvertIntoCache(const fs::path& source, const fs::path& read_as, const MeshLimits& limits) {
  std::error_code ec, no_dir;
  const fs::path dir = CacheDir(limits);
  fs::create_directories(dir, no_dir);
  if (no_dir) {  // no cache folder: convert for the check only (the renderer converts again)
    const fs::path scratch = source.string() + ".check.cdm";
    meshconv::ConvertResult r = meshconv::ConvertMesh(source, scratch, ConverterLimits(limits));
    fs::remove(scratch, ec);
    return r;
  }
  return ConvertEntry(source, EntryOf(dir, fs::weakly_canonical(read_as, ec), FileStamp(source), limits), limits);
}

meshconv::ConvertResult EnsureConverted(const fs::path& path, const MeshLimits& limits) {
  std::error_code ec;
  const fs::path dir = CacheDir(limits);
  const CacheEntry e = EntryOf(dir, fs::weakly_canonical(path, ec), FileStamp(path), limits);
  meshconv::ConvertResult hit;
  hit.ok = true;
  if (ReadFile(e.key_file, 1 << 20).rfind(e.key, 0) == 0 && fs::exists(e.cdm, ec)) return hit;
  return ConvertIntoCache(path, path, limits);
}

std::size_t PruneMeshCache(const fs::path& folder, const MeshLimits& limits) {
  std::error_code ec;
  const fs::path under = fs::weakly_canonical(folder, ec);
  const std::string prefix = "source " + under.string() + "/";
  std::size_t removed = 0;
  for (const auto& f : fs::directory_iterator(CacheDir(limits), ec)) {
    if (f.path().extension() != ".key") continue;
    const std::string key = ReadFile(f.path(), 1 << 20);
    if (key.find("\n" + prefix) == std::string::npos) continue;  // the source line names the folder
    fs::path cdm = f.path();
    cdm.replace_extension(".cdm");
    std::error_code e2;
    fs::remove(cdm, e2);
    fs::remove(f.path(), e2);
    ++removed;
  }
  return removed;
}

void BoundMeshCache(const MeshLimits& limits) {
  struct Item {
    fs::file_time_type used;
    fs::path key;
    std::uintmax_t bytes;
  };
  std::vector<Item> items;
  std::uintmax_t total = 0;
  std::error_code ec;
  for (const auto& f : fs::directory_iterator(CacheDir(limits), ec)) {
    if (f.path().extension() != ".key") continue;
    fs::path cdm = f.path();
    cdm.replace_extension(".cdm");
    std::error_code e2;
    const std::uintmax_t b = fs::file_size(cdm, e2);
    const std::uintmax_t bytes = (e2 ? 0 : b) + f.file_size(e2);
    items.push_back({f.last_write_time(e2), f.path(), bytes});
    total += bytes;
  }
  if (total <= limits.max_disk_cache_bytes) return;
  // least recently used (written, or read by LoadMesh) first
  std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.used < b.used; });
  for (const Item& it : items) {
    if (total <= limits.max_disk_cache_bytes) break;
    fs::path cdm = it.key;
    cdm.replace_extension(".cdm");
    std::error_code e2;
    fs::remove(it.key, e2);
    fs::remove(cdm, e2);
    total -= it.bytes;
  }
}

namespace {
std::size_t MeshBytes(const Mesh& m) {
  std::size_t b = sizeof(Mesh);
  for (const auto& p : m.parts)
    b += sizeof(MeshPart) + (p.positions.size() + p.normals.size()) * sizeof(float) +
         p.indices.size() * sizeof(std::uint32_t);
  return b;
}
}  // namespace

std::shared_ptr<const Mesh> MeshCache::Get(const fs::path& path) {
  std::error_code ec;
  fs::path key_path = fs::weakly_canonical(path, ec);
  if (ec) key_path = path;
  const std::string key = key_path.string();
  const std::string stamp = FileStamp(key_path);

  std::shared_future<Entry> future;
  std::promise<Entry> promise;
  bool load = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Slot& slot = entries_[key];
    if (!slot.future.valid() || slot.stamp != stamp) {  // new, or the file changed since
      bytes_ -= slot.bytes;
      slot = Slot{stamp, promise.get_future().share(), 0, 0};
      load = true;
    }
    slot.used = ++clock_;
    future = slot.future;
  }
  if (load) {
    Entry e;
    try {
      e.mesh = LoadMesh(key_path, limits_);
    } catch (const MeshError& err) {
      e.error = err.detail();
    } catch (const std::exception& err) {  // e.g. bad_alloc inside assimp
      e.error = err.what();
    }
    // A failure is cached too (the same message every time) and counted, so that many
    // different bad paths cannot grow the cache without bound.
    const std::size_t b = e.mesh ? MeshBytes(*e.mesh) : sizeof(Slot) + 2 * key.size() + e.error.size() + 64;
    promise.set_value(std::move(e));
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(key);
    if (it != entries_.end() && it->second.stamp == stamp && it->second.bytes == 0) {
      it->second.bytes = b;
      bytes_ += b;
      EvictLocked(key);
    }
  }
  const Entry& e = future.get();
  if (!e.mesh) throw MeshError(key_path, e.error);
  return e.mesh;
}

void MeshCache::EvictLocked(const std::string& keep) {
  while (bytes_ > limits_.max_cache_bytes) {
    auto victim = entries_.end();
    for (auto it = entries_.begin(); it != entries_.end(); ++it)
      if (it->first != keep && it->second.bytes > 0 && (victim == entries_.end() || it->second.used < victim->second.used))
        victim = it;
    if (victim == entries_.end()) return;  // only `keep` (or loads in flight) left
    bytes_ -= victim->second.bytes;
    entries_.erase(victim);
  }
}

std::size_t MeshCache::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_.size();
}

std::size_t MeshCache::bytes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return bytes_;
}

void MeshCache::Clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  entries_.clear();
  bytes_ = 0;
}

MeshCache& DefaultMeshCache() {
  static MeshCache cache;
  return cache;
}

std::string MeshWarning::message() const {
  return "visual of link '" + link + "' (" + uri + "): " + reason + (failed ? "; drawn as a placeholder cube" : "");
}

RobotMeshes LoadRobotMeshes(const urdf::Robot& robot, MeshCache& cache, bool strict) {
  RobotMeshes out;
  const size_t n = robot.visuals.size();
  out.meshes.resize(n);
  out.local_bounds.resize(n);
  for (size_t v = 0; v < n; ++v) {
    const urdf::Visual& vis = robot.visuals[v];
    if (vis.type != urdf::GeometryType::kMesh) continue;
    try {
      if (vis.mesh_path.empty()) throw MeshError(vis.mesh_uri, "URI was not resolved to a file");
      out.meshes[v] = cache.Get(vis.mesh_path);
      // local box with <mesh scale> applied: the box of the scaled corners
      const AlignedBox3d& b = out.meshes[v]->bounds;
      for (int c = 0; c < 8; ++c)
        out.local_bounds[v].extend(
            b.corner(static_cast<AlignedBox3d::CornerType>(c)).cwiseProduct(vis.scale).eval());
      out.triangles += out.meshes[v]->triangles;
      for (const std::string& w : out.meshes[v]->warnings) out.warnings.push_back({vis.link, vis.mesh_uri, w, false});
    } catch (const MeshError& err) {
      if (strict) throw;
      out.warnings.push_back({vis.link, vis.mesh_uri.empty() ? err.path().string() : vis.mesh_uri, err.detail(), true});
      out.local_bounds[v] = PrimitiveBounds(Shape::kBox, Vector3d::Constant(kPlaceholderEdge));
    }
  }
  return out;
}

}  // namespace chaindyn::render
