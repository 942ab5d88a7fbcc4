#include "render/mesh_cache.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <system_error>

#include <assimp/BaseImporter.h>
#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

namespace chaindyn::render {
namespace fs = std::filesystem;

namespace {

enum class Format { kStl, kObj, kDae, kUnsupported };

Format FormatOf(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".stl") return Format::kStl;
  if (ext == ".obj") return Format::kObj;
  if (ext == ".dae") return Format::kDae;
  return Format::kUnsupported;
}

// Binary STL: 80-byte header, uint32 triangle count n, then n records of 50 bytes. An ASCII STL
// starts with "solid" (some binary exporters write "solid" into the header too, hence the size
// test first). Refuses a binary file whose size does not match its count before assimp parses it.
void PrecheckStl(const fs::path& path, std::uintmax_t size, const MeshLimits& limits) {
  std::ifstream in(path, std::ios::binary);
  char head[84] = {};
  in.read(head, sizeof head);
  const auto got = static_cast<std::uintmax_t>(in.gcount());
  if (got >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, head + 80, 4);  // little-endian on every platform we build for
    if (84 + 50 * static_cast<std::uintmax_t>(n) == size) {
      if (n == 0) throw MeshError(path, "empty binary STL (0 triangles)");
      if (n > limits.max_triangles)
        throw MeshError(path, "has " + std::to_string(n) + " triangles, the limit is " +
                                  std::to_string(limits.max_triangles));
      return;
    }
  }
  const bool ascii = got >= 5 && std::strncmp(head, "solid", 5) == 0;
  if (!ascii) {
    if (got < 84) throw MeshError(path, "corrupt STL: " + std::to_string(size) + " bytes is too short for a binary STL");
    std::uint32_t n = 0;
    std::memcpy(&n, head + 80, 4);
    throw MeshError(path, "corrupt binary STL: declares " + std::to_string(n) + " triangles (" +
                              std::to_string(84 + 50 * static_cast<std::uintmax_t>(n)) + " bytes) but the file has " +
                              std::to_string(size) + " bytes");
  }
}

// An importer that only knows STL, OBJ and COLLADA.
void KeepOnlySupportedImporters(Assimp::Importer& importer) {
  const Assimp::BaseImporter* keep[] = {importer.GetImporter("stl"), importer.GetImporter("obj"),
                                        importer.GetImporter("dae")};
  std::vector<Assimp::BaseImporter*> drop;
  for (size_t i = 0; i < importer.GetImporterCount(); ++i) {
    Assimp::BaseImporter* imp = importer.GetImporter(i);
    if (imp && std::find(std::begin(keep), std::end(keep), imp) == std::end(keep)) drop.push_back(imp);
  }
  for (Assimp::BaseImporter* imp : drop)
    if (importer.UnregisterLoader(imp) == aiReturn_SUCCESS) delete imp;  // ownership returns to us
}

urdf::Color ToColor(const aiColor4D& c) {
  urdf::Color out;
  out.r = std::clamp(c.r, 0.0f, 1.0f);
  out.g = std::clamp(c.g, 0.0f, 1.0f);
  out.b = std::clamp(c.b, 0.0f, 1.0f);
  out.a = std::clamp(c.a, 0.0f, 1.0f);
  return out;
}

}  // namespace

std::shared_ptr<const Mesh> LoadMesh(const fs::path& path, const MeshLimits& limits) {
  const Format format = FormatOf(path);
  if (format == Format::kUnsupported)
    throw MeshError(path, "unsupported mesh format '" + path.extension().string() + "' (STL, OBJ and DAE are supported)");
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw MeshError(path, "file does not exist or is not a regular file");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw MeshError(path, "cannot read: " + ec.message());
  if (size == 0) throw MeshError(path, "empty file");
  if (size > limits.max_file_bytes)
    throw MeshError(path, "file has " + std::to_string(size) + " bytes, the limit is " +
                              std::to_string(limits.max_file_bytes));
  if (format == Format::kStl) PrecheckStl(path, size, limits);

  Assimp::Importer importer;
  KeepOnlySupportedImporters(importer);
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  importer.SetPropertyFloat(AI_CONFIG_PP_GSN_MAX_SMOOTHING_ANGLE, 60.0f);
  // vertices as authored, in the link frame (rviz semantics; see the header)
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_GenSmoothNormals |
                   aiProcess_PreTransformVertices | aiProcess_SortByPType | aiProcess_ValidateDataStructure;
  if (format == Format::kStl) flags |= aiProcess_DropNormals;  // per-face normals: regenerate smooth ones
  const aiScene* ai = importer.ReadFile(path.string(), flags);
  if (!ai) throw MeshError(path, std::string("cannot parse: ") + importer.GetErrorString());
  if (ai->mFlags & AI_SCENE_FLAGS_INCOMPLETE) throw MeshError(path, "incomplete scene (no meshes)");

  auto mesh = std::make_shared<Mesh>();
  mesh->path = path;
  std::size_t triangles = 0;
  for (unsigned m = 0; m < ai->mNumMeshes; ++m) triangles += ai->mMeshes[m]->mNumFaces;
  if (triangles == 0) throw MeshError(path, "has no triangles");
  if (triangles > limits.max_triangles)
    throw MeshError(path, "has " + std::to_string(triangles) + " triangles, the limit is " +
                              std::to_string(limits.max_triangles));

  for (unsigned m = 0; m < ai->mNumMeshes; ++m) {
    const aiMesh* am = ai->mMeshes[m];
    if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) || am->mNumFaces == 0 || !am->mNormals) continue;
    MeshPart part;
    part.positions.resize(3 * static_cast<size_t>(am->mNumVertices));
    part.normals.resize(3 * static_cast<size_t>(am->mNumVertices));
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const aiVector3D p = am->mVertices[v];
      aiVector3D n = am->mNormals[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        throw MeshError(path, "vertex " + std::to_string(v) + " is not finite");
      const float len = std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z);
      if (!(len > 0) || !std::isfinite(len)) n = aiVector3D(0, 0, 1);
      else n /= len;
      float* P = &part.positions[3 * v];
      float* N = &part.normals[3 * v];
      P[0] = p.x, P[1] = p.y, P[2] = p.z;
      N[0] = n.x, N[1] = n.y, N[2] = n.z;
      mesh->bounds.extend(Vector3d(p.x, p.y, p.z));
    }
    part.indices.reserve(3 * static_cast<size_t>(am->mNumFaces));
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;
      for (int k = 0; k < 3; ++k) part.indices.push_back(face.mIndices[k]);  // validated by assimp
    }
    if (am->mMaterialIndex < ai->mNumMaterials) {
      const aiMaterial* mat = ai->mMaterials[am->mMaterialIndex];
      aiString name;
      aiColor4D diffuse;
      const bool is_default = mat->Get(AI_MATKEY_NAME, name) == aiReturn_SUCCESS &&
                              std::strcmp(name.C_Str(), AI_DEFAULT_MATERIAL_NAME) == 0;
      if (format != Format::kStl && !is_default && mat->Get(AI_MATKEY_COLOR_DIFFUSE, diffuse) == aiReturn_SUCCESS) {
        part.color = ToColor(diffuse);
        float opacity = 1;
        if (mat->Get(AI_MATKEY_OPACITY, opacity) == aiReturn_SUCCESS && opacity < part.color.a)
          part.color.a = std::clamp(opacity, 0.0f, 1.0f);
        part.has_color = true;
      }
    }
    mesh->triangles += part.indices.size() / 3;
    mesh->vertices += am->mNumVertices;
    mesh->parts.push_back(std::move(part));
  }
  if (mesh->triangles == 0) throw MeshError(path, "has no triangles");
  return mesh;
}

namespace {
// The identity of the file now: a replaced, rewritten or created file gets a new stamp.
std::string FileStamp(const fs::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "";
  return std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino) + ":" + std::to_string(st.st_size) + ":" +
         std::to_string(st.st_mtim.tv_sec) + "." + std::to_string(st.st_mtim.tv_nsec);
}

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
    } catch (const MeshError& err) {
      if (strict) throw;
      out.warnings.push_back(std::string("visual of link '") + vis.link + "': " + err.what() +
                             "; drawn as a placeholder cube");
      out.local_bounds[v] = PrimitiveBounds(Shape::kBox, Vector3d::Constant(kPlaceholderEdge));
    }
  }
  return out;
}

}  // namespace chaindyn::render
