// chaindyn/core/urdf/mesh_uri.hpp — the mesh URIs of a URDF as vendors write them, and where
// they resolve (docs/urdf.md, "Mesh URIs"):
//   package://NAME/path    the file `path` inside package NAME
//   package:///NAME/path   the same (three slashes, common in CAD exports): accepted, warned
//   file://path, path      relative to the URDF's folder (file:///abs: an absolute path)
// A package NAME is the folder under a package root whose package.xml says <name>NAME</name>,
// else the folder named NAME (breadth first to LoadOptions::package_search_depth levels,
// symlinked folders not entered); failing both, the URDF's folder or an ancestor that is that
// package. Every resolved file must stay inside the URDF's folder or a package root after
// symlinks are followed: no '..', absolute paths or links out of them.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/urdf/robot.hpp"

namespace chaindyn::urdf {

struct MeshUri {
  enum class Kind { kPackage, kRelative, kAbsolute };
  Kind kind = Kind::kRelative;
  std::string package;         // kPackage: NAME
  std::string path;            // inside the package, or the (relative | absolute) file path
  bool three_slashes = false;  // written package:///NAME/path
};

// Parses one <mesh filename>. Throws UrdfError naming `link` (when given) for an empty name,
// an unsupported scheme (http://, ...), a package URI without package or path, or a relative
// path that climbs out with '..'.
MeshUri ParseMeshUri(const std::string& uri, const std::string& link = "");

// The distinct <mesh filename> strings of the URDF's <visual> elements, in document order
// (what the robot draws). Runs the loader's text checks first (size, depth, no DTD), so it is
// safe on an untrusted upload; throws UrdfError like LoadUrdfString.
std::vector<std::string> MeshUris(const std::string& xml, const LoadOptions& options = {});

// Maps each URI to the uploaded part that provides it. A part provides a URI when its name is
//   1. the URI exactly ("package://ur_description/meshes/ur5/visual/base.dae"), or
//   2. the path relative to the package root ("meshes/ur5/visual/base.dae"), or the package
//      name and that path ("ur_description/meshes/ur5/visual/base.dae"), for package URIs;
//   3. the normalised relative path, for relative and file:// URIs ("./m/a.stl" -> "m/a.stl").
// Returns uri -> part name. A URI no part provides is left out and, if `missing` is given,
// reported there as a kWarnMeshMissing warning (the upload still succeeds).
std::map<std::string, std::string> MatchMeshParts(const std::vector<std::string>& uris,
                                                  const std::vector<std::string>& parts,
                                                  std::vector<Warning>* missing = nullptr);

// The folder of package `name` under `root` (see above), or empty. Depth 0 is `root` itself
// (a root may be the package); folders named like the package count from depth 1.
std::filesystem::path FindPackage(const std::string& name, const std::filesystem::path& root, int max_depth);

namespace detail {

// Resolves the mesh URIs of one load; remembers the packages it found.
class MeshResolver {
 public:
  MeshResolver(const std::filesystem::path& base_dir, const LoadOptions& options);
  // The canonical file path for `uri` (empty if its package is unknown); `found` tells
  // whether the file exists. Throws UrdfError naming `link` if the URI is malformed or leaves
  // the allowed roots. An absolute path (file:///..., /...) outside every allowed root is not
  // an error but not found (empty path, outside() true), whether or not such a file exists:
  // the answer tells nothing about the server's files. Appends kWarnPackageUriThreeSlashes to
  // `warnings` when it applies.
  std::filesystem::path Resolve(const std::string& uri, const std::string& link, bool& found,
                                std::vector<Warning>& warnings);
  // Whether the last Resolve met an absolute path outside the allowed roots.
  bool outside() const { return outside_; }

 private:
  struct Package {
    std::filesystem::path root;  // the allowed root the package lies in
    std::filesystem::path dir;   // the package folder
  };
  const Package* Lookup(const std::string& name);

  std::filesystem::path base_dir_;
  const LoadOptions& options_;
  std::map<std::string, Package> packages_;  // found (dir empty: looked up, not found)
  bool outside_ = false;
};

}  // namespace detail

}  // namespace chaindyn::urdf
