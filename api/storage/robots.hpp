// chaindyn/api/storage/robots.hpp — the robots the service knows: bundled (read-only folder), uploaded
// (the data dir, shared by replicas), and inline URDFs sent with a query (LRU cache by text).
//
// Models are shared read-only (std::shared_ptr<const urdf::Robot>); each worker thread keeps
// its own Data per robot (ThreadData), so queries never lock or allocate a workspace.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <string>
#include <vector>

#include "api/storage/archive.hpp"
#include "api/limits.hpp"
#include "core/coupled_dynamics.hpp"
#include "core/data.hpp"
#include "core/urdf/robot.hpp"

namespace chaindyn::api {

enum class RobotSource { kBundled, kUploaded, kInline };
const char* RobotSourceName(RobotSource s);

struct RobotEntry {
  std::string name;
  RobotSource source = RobotSource::kBundled;
  std::shared_ptr<const urdf::Robot> robot;
  std::uint64_t id = 0;               // unique per loaded entry (keys the per-thread Data)
  std::filesystem::path urdf_path;    // file it came from (empty for inline)
  std::filesystem::file_time_type mtime{};  // uploaded: to notice another replica's change
};
using RobotPtr = std::shared_ptr<const RobotEntry>;

// A file that comes with an uploaded URDF (a mesh): `path` is the part's file name, either the
// exact <mesh filename> URI, or the path relative to the URDF or to the package root.
struct UploadFile {
  std::string path;
  std::string content;
  std::string stored;  // set by Upload: where it is stored inside the robot's folder
};

class RobotRegistry {
 public:
  explicit RobotRegistry(const Options& options);

  // Loads every bundled robot (--robots DIR: DIR/*.urdf, DIR/*/*.urdf, DIR/*/urdf/*.urdf, named
  // by the file's stem) with DIR and --package-path as package roots, and converts their meshes;
  // returns the files that failed and why (logged by the caller; those robots are skipped).
  std::vector<std::string> LoadBundled();

  // Bundled or uploaded robot called `name`, or nullptr.
  RobotPtr Find(const std::string& name);
  // All robots (bundled first, then uploaded), by name.
  std::vector<RobotPtr> List();
  // A robot from URDF text sent inline; cached by the text. Throws urdf::UrdfError.
  // `base_dir`: folder for relative mesh paths (default: the robots folder).
  RobotPtr Inline(const std::string& urdf, const std::filesystem::path& base_dir = {});

  // Stores an upload atomically and loads it: the URDF untouched, each part stored under its
  // name less the scheme, the URIs it provides in mesh-parts.tsv, every mesh converted first.
  // Throws ApiError (400 bad name/URDF, 409 exists, 415 not a mesh format, 422 a mesh the
  // converter fails on) or urdf::UrdfError. strict: LoadOptions::strict.
  // `owner` (Call::client) is kept in the robot's folder (.owner); its robots and bytes are
  // bounded by --max-robots (429 beyond) and --max-robot-store-bytes (507 beyond).
  RobotPtr Upload(const std::string& name, const std::string& urdf, std::vector<UploadFile> files,
                  bool strict = false, const std::string& owner = {});
  // The same for a whole package archive (api/storage/archive.hpp): its files stored under archive/,
  // `urdf_in_archive` loaded from its place there with the archive's packages as the only
  // package root; the mesh files it resolves become the parts table of robot.urdf (a copy of
  // that URDF, untouched). 400 if the archive has no such file.
  RobotPtr UploadArchive(const std::string& name, const std::string& urdf_in_archive, std::vector<ArchiveFile> entries,
                         bool strict = false, const std::string& owner = {});
  // Removes an uploaded robot. Throws ApiError (404 unknown, 409 bundled).
  void Delete(const std::string& name);
  // The owner recorded with an uploaded robot (its .owner file); empty if none or unknown.
  std::string OwnerOf(const std::string& name) const;

  // What `owner` has uploaded (the .owner file of every uploaded robot's folder, so every
  // replica and a restarted server count the same), plus its uploads in progress here.
  struct Holdings {
    std::size_t robots = 0;
    std::uint64_t bytes = 0;
  };
  Holdings OwnerHoldings(const std::string& owner);

  urdf::LoadOptions load_options() const;
  std::filesystem::path uploads_dir() const { return options_.data_dir / "robots"; }

 private:
  RobotPtr LoadUploaded(const std::string& name);
  // 400 bad name or URDF size, 503 no data dir, 409 bundled.
  void CheckUpload(const std::string& name, const std::string& urdf_text);
  // The bundled or uploaded robot whose name differs from `name` only in case, or "".
  std::string SameNameIgnoringCase(const std::string& name);
  // Writes `files` and robot.urdf into a temp folder, runs `prepare` there (the parts table, the
  // conversions), validates the URDF and renames the folder into place.
  RobotPtr Store(const std::string& name, const std::string& urdf_text, const std::vector<UploadFile>& files,
                 bool strict, const std::string& owner,
                 const std::function<void(const std::filesystem::path&)>& prepare);
  // Takes one robot and `bytes` of `owner`'s share for an upload in progress (429/507 if they
  // do not fit); ReleaseShare gives them back once the upload is stored or refused.
  void ReserveShare(const std::string& owner, std::uint64_t bytes);
  void ReleaseShare(const std::string& owner, std::uint64_t bytes);
  // load_options() with the parts table of the upload folder `dir` as mesh_files.
  urdf::LoadOptions UploadLoadOptions(const std::filesystem::path& dir, bool strict) const;
  RobotPtr Make(const std::string& name, RobotSource source, urdf::Robot&& robot, const std::filesystem::path& file);

  Options options_;
  std::shared_mutex mutex_;
  std::map<std::string, RobotPtr> bundled_;
  std::map<std::string, RobotPtr> uploaded_;
  std::mutex share_mutex_;
  std::map<std::string, Holdings> in_progress_;  // uploads being stored, by owner
  std::mutex inline_mutex_;
  std::list<std::pair<std::string, RobotPtr>> inline_;  // most recent first
};

// The calling thread's Data for `robot`: created on first use, kept for the thread's life
// (a small LRU per thread, so deleted robots do not pile up).
Data& ThreadData(const RobotEntry& robot);
// The same for the coupled algorithms of a robot with mimic joints (core/coupled_dynamics.hpp).
CoupledData& ThreadCoupledData(const RobotEntry& robot);

// Robot names: 1-64 characters of [A-Za-z0-9_.-], not starting with '.'.
bool ValidRobotName(const std::string& name);

}  // namespace chaindyn::api
