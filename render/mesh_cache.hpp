// chaindyn/render/mesh_cache.hpp — triangle meshes for URDF <mesh> visuals, converted once per
// file out of process and shared read-only by every render thread.
//
// The renderer never parses a mesh format itself: a source mesh (STL, OBJ with its MTL, COLLADA
// .dae, PLY) is converted by the confined chaindyn-meshconv process (meshconv/client.hpp) into
// the project's triangle format (meshconv/format.hpp), stored in a cache folder, and only that
// validated file is read here. What the conversion does (COLLADA unit and up-axis, node
// transforms baked, submeshes with their materials' colour and opacity, smooth normals) is
// stated in meshconv/import.hpp.
//
// The converted-file cache (MeshLimits::cache_dir, default <tmp>/chaindyn-mesh-cache-<uid>): the
// file <h>.cdm holds the conversion of the source whose identity key (device, inode, size, mtime
// of the file, format version, triangle limit, COLLADA up-axis rule) hashes to h, and <h>.key
// holds that key, then the source's canonical path as it was converted, then the conversion's
// warnings; a hit needs both files and an equal key, so a replaced source is converted again and
// a hash collision is a miss. The key names the file, not its path: a renamed file, or a hard
// link to it, is a hit. Several processes may share the folder: files are written whole and
// renamed. An upload is converted once, at upload, straight into its entry (ConvertIntoCache); a
// deleted robot's entries are removed with it (PruneMeshCache); the folder is bounded by
// MeshLimits::max_disk_cache_bytes, least recently used entries first (BoundMeshCache).
//
// Colours: a submesh's material diffuse colour and its opacity as the alpha; it beats a URDF
// <material> on the visual, as in rviz, which colours only submeshes without a material of
// their own (STL, PLY, a file without materials) with the URDF's.
//
// Limits: files over MeshLimits::max_file_bytes or meshes over max_triangles are refused by
// the converter; the conversion's memory, CPU time and wall-clock time are capped (convert).
#pragma once

#include <cstdint>
#include <filesystem>
#include <future>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "meshconv/client.hpp"
#include "render/scene.hpp"

namespace chaindyn::render {

struct MeshLimits {
  std::uintmax_t max_file_bytes = 128u << 20;  // 128 MiB (a 2.5M-triangle binary STL)
  std::size_t max_triangles = 2'000'000;       // per mesh file
  std::size_t max_cache_bytes = 512u << 20;    // MeshCache: meshes kept in memory (LRU beyond this)
  std::uintmax_t max_disk_cache_bytes = 1ull << 30;  // the converted-file folder (LRU beyond this)
  // The converter's memory, CPU and wall-clock caps (its max_input_bytes and max_triangles are
  // taken from the two fields above).
  meshconv::ConvertLimits convert;
  std::filesystem::path cache_dir;             // converted files; empty: DefaultMeshCacheDir()
};

// <temp dir>/chaindyn-mesh-cache-<uid>.
std::filesystem::path DefaultMeshCacheDir();

// One part of a mesh file with one material.
struct MeshPart {
  std::vector<float> positions;   // x y z per vertex, metres, in the link frame (Z-up)
  std::vector<float> normals;     // unit normals, one per vertex
  std::vector<std::uint32_t> indices;  // 3 per triangle
  urdf::Color color;              // material diffuse colour; a = the material's opacity
  bool has_color = false;         // false: no material colour in the file
};

struct Mesh {
  std::filesystem::path path;     // the source mesh
  std::vector<std::string> warnings;  // the conversion's (e.g. an opacity 0 taken as opaque)
  std::vector<MeshPart> parts;
  AlignedBox3d bounds;            // of all vertices, unscaled
  std::size_t triangles = 0;
  std::size_t vertices = 0;
};

// A mesh file that cannot be used: missing, unreadable, corrupt, empty, unsupported, too big.
class MeshError : public std::runtime_error {
 public:
  MeshError(const std::filesystem::path& path, const std::string& what)
      : std::runtime_error("mesh '" + path.string() + "': " + what), path_(path), detail_(what) {}
  const std::filesystem::path& path() const noexcept { return path_; }
  const std::string& detail() const noexcept { return detail_; }  // the message without the path

 private:
  std::filesystem::path path_;
  std::string detail_;
};

// Converts (through the converted-file cache) and reads one source mesh file, without the
// in-memory cache. Throws MeshError; a crash or hang of the converter is a MeshError too.
std::shared_ptr<const Mesh> LoadMesh(const std::filesystem::path& path, const MeshLimits& limits = {});
// Converts `source` into the cache entry of the file the renderer will read as `read_as` (an
// upload converted in its temporary folder, then renamed into place: the rename keeps the file's
// identity, so LoadMesh(read_as) is a hit and the mesh is converted once). The result as the
// converter gave it (ok, reason, warnings).
meshconv::ConvertResult ConvertIntoCache(const std::filesystem::path& source, const std::filesystem::path& read_as,
                                         const MeshLimits& limits = {});
// LoadMesh's conversion without reading the result: converts `path` unless its entry exists
// (ok with no warnings then).
meshconv::ConvertResult EnsureConverted(const std::filesystem::path& path, const MeshLimits& limits = {});
// Removes the cache entries of every source under `folder` (a deleted robot's folder, as it was
// named when its meshes were read). Returns how many.
std::size_t PruneMeshCache(const std::filesystem::path& folder, const MeshLimits& limits = {});
// Removes the least recently used entries until the folder holds at most
// limits.max_disk_cache_bytes (called after every conversion).
void BoundMeshCache(const MeshLimits& limits = {});
// Reads and validates one converted (.cdm) file. Throws MeshError naming `path`.
std::shared_ptr<const Mesh> ReadConvertedMesh(const std::filesystem::path& path, const MeshLimits& limits = {});

// Thread-safe cache: each file is loaded once; concurrent requests for the same file wait for
// the single load. Failures are cached too (as an error message), so a bad file is parsed once.
// Keyed by the canonical path and validated by the file's identity (device, inode, size,
// mtime): a file replaced on disk (a robot deleted and uploaded again under the same name,
// by this replica or another) is loaded again, and so is a missing or bad file once it is
// fixed; an unchanged file costs one stat(2) per Get. Bounded: beyond max_cache_bytes the
// least recently used meshes are dropped (callers holding one keep it alive).
class MeshCache {
 public:
  explicit MeshCache(MeshLimits limits = {}) : limits_(limits) {}
  MeshCache(const MeshCache&) = delete;
  MeshCache& operator=(const MeshCache&) = delete;

  // The mesh, or throws MeshError (the same message every time for the same bad file).
  std::shared_ptr<const Mesh> Get(const std::filesystem::path& path);
  std::size_t size() const;
  std::size_t bytes() const;  // of the meshes held
  void Clear();
  const MeshLimits& limits() const { return limits_; }

 private:
  struct Entry {
    std::shared_ptr<const Mesh> mesh;
    std::string error;
  };
  struct Slot {
    std::string stamp;                // file identity when loaded ("" = missing)
    std::shared_future<Entry> future;
    std::size_t bytes = 0;            // 0 until loaded
    std::uint64_t used = 0;           // LRU clock
  };
  void EvictLocked(const std::string& keep);
  MeshLimits limits_;
  mutable std::mutex mutex_;
  std::unordered_map<std::string, Slot> entries_;
  std::size_t bytes_ = 0;
  std::uint64_t clock_ = 0;
};

// The process-wide cache used when none is passed.
MeshCache& DefaultMeshCache();

// A mesh the picture does not show as the file has it: it failed to convert or load (drawn as
// a placeholder), or its conversion warned (drawn).
struct MeshWarning {
  std::string link;    // the link whose <visual> names the mesh
  std::string uri;     // the URDF's <mesh filename>
  std::string reason;  // e.g. "the mesh importer crashed on this file (SIGSEGV)"
  bool failed = true;  // true: not drawn from the file (a placeholder is); false: a conversion warning
  std::string message() const;  // "visual of link 'L' (URI): REASON[; drawn as a placeholder cube]"
};

// The meshes of one robot, per visual: what the renderer draws for each drawable.
struct RobotMeshes {
  std::vector<std::shared_ptr<const Mesh>> meshes;  // per visual; null for primitives and failures
  std::vector<AlignedBox3d> local_bounds;           // per visual, mesh scale applied (BuildScene)
  std::vector<MeshWarning> warnings;                // every failed mesh, every conversion warning
  std::size_t triangles = 0;                        // sum over visuals
};

// Placeholder drawn for a mesh that failed to load (strict = false): a magenta cube of this edge
// (metres) at the visual origin, so the robot still renders and the failure shows where; it is
// always listed in RobotMeshes::warnings.
inline constexpr double kPlaceholderEdge = 0.05;

// Loads (through `cache`) every mesh of `robot`. strict = true: the first failure throws
// MeshError; strict = false: failures become warnings and placeholders.
RobotMeshes LoadRobotMeshes(const urdf::Robot& robot, MeshCache& cache, bool strict = false);

}  // namespace chaindyn::render
