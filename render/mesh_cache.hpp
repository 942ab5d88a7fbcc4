// chaindyn/render/mesh_cache.hpp — triangle meshes for URDF <mesh> visuals, loaded once per
// file through assimp and shared read-only by every render thread.
//
// Formats: binary/ASCII STL, OBJ, COLLADA (.dae). Only these three assimp importers are
// registered (assimp has a long list of importer CVEs: PLATFORM.md), and the format is chosen
// by the file extension, never by sniffing. Post-processing: Triangulate, JoinIdenticalVertices,
// GenSmoothNormals with a 60 degree crease angle (hard CAD edges stay hard; STL's per-face
// normals are dropped first), PreTransformVertices (node transforms baked in), and the
// structure validated.
//
// COLLADA: <unit meter> is applied (vertices in metres). <up_axis> is ignored, as rviz does
// (its mesh loader skips assimp's root-node Y-up conversion): URDF meshes in the wild are made
// to look right in rviz, so their vertices are taken in the link frame as authored. chaindyn's
// own generated meshes rely on the same (tools/meshgen).
//
// Colours: a COLLADA/OBJ material's diffuse colour is kept per part (used when the URDF gives
// no colour); STL has no colour.
//
// Limits: files over MeshLimits::max_file_bytes or meshes over max_triangles are refused before
// or right after parsing; a binary STL whose declared triangle count does not match its size is
// refused as corrupt before assimp sees it.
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

#include "render/scene.hpp"

namespace chaindyn::render {

struct MeshLimits {
  std::uintmax_t max_file_bytes = 128u << 20;  // 128 MiB (a 2.5M-triangle binary STL)
  std::size_t max_triangles = 2'000'000;       // per mesh file
  std::size_t max_cache_bytes = 512u << 20;    // MeshCache: meshes kept (LRU beyond this)
};

// One part of a mesh file with one material.
struct MeshPart {
  std::vector<float> positions;   // x y z per vertex, metres, in the mesh file's frame (Z-up)
  std::vector<float> normals;     // unit normals, one per vertex
  std::vector<std::uint32_t> indices;  // 3 per triangle
  urdf::Color color;              // material diffuse colour
  bool has_color = false;         // false: no material colour in the file
};

struct Mesh {
  std::filesystem::path path;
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

// Loads one mesh file (no caching). Throws MeshError; never crashes on a bad file.
std::shared_ptr<const Mesh> LoadMesh(const std::filesystem::path& path, const MeshLimits& limits = {});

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

// The meshes of one robot, per visual: what the renderer draws for each drawable.
struct RobotMeshes {
  std::vector<std::shared_ptr<const Mesh>> meshes;  // per visual; null for primitives and failures
  std::vector<AlignedBox3d> local_bounds;           // per visual, mesh scale applied (BuildScene)
  std::vector<std::string> warnings;                // one per mesh that failed to load
  std::size_t triangles = 0;                        // sum over visuals
};

// Placeholder drawn for a mesh that failed to load (strict = false): a magenta cube of this edge
// (metres) at the visual origin, so the robot still renders and the failure is visible.
inline constexpr double kPlaceholderEdge = 0.05;

// Loads (through `cache`) every mesh of `robot`. strict = true: the first failure throws
// MeshError; strict = false: failures become warnings and placeholders.
RobotMeshes LoadRobotMeshes(const urdf::Robot& robot, MeshCache& cache, bool strict = false);

}  // namespace chaindyn::render
