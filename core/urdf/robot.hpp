// chaindyn/core/urdf/robot.hpp — a robot loaded from URDF: the dynamics Model plus what the
// renderer and the API need (visuals, meshes, warnings). The only part of chaindyn that
// includes urdfdom is core/urdf/*.cpp; this header does not.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/model.hpp"

namespace chaindyn::urdf {

struct Color {
  float r = 0.7f, g = 0.7f, b = 0.72f, a = 1.0f;
};

enum class GeometryType { kMesh, kBox, kCylinder, kSphere };

// One URDF <visual>, attached to a model frame (the frame of its URDF link; links merged
// through fixed joints keep their own frame).
struct Visual {
  std::string link;                 // URDF link name
  int frame = 0;                    // index into model.frames
  SE3 origin;                       // T_{frame,visual}: the <visual><origin>
  GeometryType type = GeometryType::kBox;
  std::string mesh_uri;             // as written in the URDF (kMesh)
  std::filesystem::path mesh_path;  // resolved, canonical file path inside an allowed root (kMesh)
  Vector3d scale{1, 1, 1};          // <mesh scale>
  Vector3d size{0, 0, 0};           // box: (x, y, z); cylinder: (radius, length, 0); sphere: (radius, 0, 0)
  std::string material;             // material name, if any
  Color color;                      // resolved colour (named materials too), default grey
  bool has_color = false;           // false: the URDF gave no colour
};

struct Robot {
  Model model;
  std::vector<Visual> visuals;
  std::vector<std::string> warnings;             // e.g. massless moving body, missing inertial
  std::vector<std::filesystem::path> meshes;     // distinct resolved mesh files
  std::string urdf;                              // the URDF text it was loaded from
  std::filesystem::path source_dir;              // folder of the URDF (relative mesh paths)
  bool mass_matrix_singular = false;             // a massless moving subtree: FD/simulation refuse
};

struct LoadOptions {
  // Roots that package://pkg/... resolves against (like ROS_PACKAGE_PATH): a package `pkg` is
  // the folder <root>/pkg. The URDF's own folder is always allowed for relative/file:// paths.
  std::vector<std::filesystem::path> package_paths;
  std::size_t max_bytes = 8u << 20;   // URDF text size limit
  int max_depth = 64;                 // XML element nesting limit
  int max_links = 512;                // link count limit (also bounds DOF)
  bool require_meshes = false;        // true: a mesh file that does not exist is an error
  std::optional<std::string> tip_frame;  // override the default tip frame
};

// Thrown for any URDF the loader rejects. `element()` names the link or joint at fault when
// there is one ("link 'forearm'", "joint 'elbow'"), else is empty.
class UrdfError : public std::runtime_error {
 public:
  UrdfError(const std::string& element, const std::string& what)
      : std::runtime_error(element.empty() ? what : element + ": " + what), element_(element) {}
  const std::string& element() const noexcept { return element_; }

 private:
  std::string element_;
};

// Loads a URDF (docs/urdf.md has the full mapping, every check and its message):
//  - joint order = depth first from the root link, children in the order their joints appear
//    in the file; fixed joints are merged into their parent body (mass, COM, inertia by the
//    parallel-axis theorem) and every URDF link stays a frame of the same name;
//  - joint <origin> -> M_{parent,child} with R = Rz(yaw) Ry(pitch) Rx(roll); <axis> in the
//    child frame, normalised; <inertial><origin xyz rpy> -> COM and I_c = R I R^T in the link
//    frame; <limit>, <dynamics damping friction> -> JointLimits, damping, friction;
//  - default tip frame: the deepest link of the longest chain (every joint counted), ties to
//    the one reached through fewer moving joints, then the first in joint order;
//  - rejected with UrdfError: size/depth over the limits, DOCTYPE/ENTITY, malformed XML,
//    non-finite or unparsable numbers, cycles, several roots, missing links, floating/planar
//    and <mimic> joints, negative mass, inertia not positive definite or breaking the triangle
//    inequality, mesh paths leaving the allowed roots, no moving joint;
//  - warnings (Robot::warnings): moving link without <inertial>, singular mass matrix
//    (also Robot::mass_matrix_singular), mesh not found (unless require_meshes).
// Thread-safe: urdfdom itself runs under a mutex in the "C" numeric locale.
Robot LoadUrdfFile(const std::filesystem::path& file, const LoadOptions& options = {});
// `base_dir` plays the role of the URDF's folder for relative and file:// mesh paths.
Robot LoadUrdfString(const std::string& xml, const std::filesystem::path& base_dir,
                     const LoadOptions& options = {});

}  // namespace chaindyn::urdf
