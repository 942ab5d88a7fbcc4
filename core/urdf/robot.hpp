// chaindyn/core/urdf/robot.hpp — a robot loaded from URDF: the dynamics Model plus what the
// renderer and the API need (visuals, meshes, warnings). The only part of chaindyn that
// includes urdfdom is core/urdf/*.cpp; this header does not.
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/joint_coupling.hpp"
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

// One URDF <collision>, attached to the frame of its URDF link like a Visual (a link merged
// through a fixed joint keeps its frame, so its shapes ride on the merged body at
// T_{body,frame} T_{frame,collision}). A mesh collides as its convex hull (contact/geometry.hpp
// reads the hull's vertices through the confined mesh converter).
struct Collision {
  std::string link;  // URDF link name
  int frame = 0;     // index into model.frames
  SE3 origin;        // T_{frame,collision}: the <collision><origin>
  GeometryType type = GeometryType::kBox;
  std::string mesh_uri;             // as written in the URDF (kMesh)
  std::filesystem::path mesh_path;  // resolved file inside an allowed root (kMesh; empty: not found)
  Vector3d scale{1, 1, 1};          // <mesh scale>
  Vector3d size{0, 0, 0};           // box: (x, y, z); cylinder: (radius, length, 0); sphere: (radius, 0, 0)
};

// A load warning: the robot loads, but something in the file deserves a look.
//   link:   the URDF link it is about (for a joint: the joint's child link), or empty;
//   kind:   a stable identifier, one of the kWarn* constants below;
//   detail: one readable sentence naming the element and the reason (Robot::warnings).
struct Warning {
  std::string link;
  std::string kind;
  std::string detail;
};

inline constexpr const char* kWarnMissingInertial = "missing_inertial";            // moving link without <inertial>
inline constexpr const char* kWarnMasslessBody = "massless_body";                  // a joint moves only massless links
inline constexpr const char* kWarnSingularMassMatrix = "mass_matrix_singular";     // M(q) singular at random states
inline constexpr const char* kWarnTriangleInequality = "inertia_triangle_inequality";  // l3 > l1 + l2
inline constexpr const char* kWarnInertiaClamped = "inertia_clamped";              // noise-level negative moment -> 0
inline constexpr const char* kWarnInertiaZeroMoment = "inertia_zero_moment";       // a zero principal moment (rod)
inline constexpr const char* kWarnInertiaIgnored = "inertia_ignored";              // welded to the base: not judged
inline constexpr const char* kWarnMimicOnFixedJoint = "mimic_on_fixed_joint";      // <mimic> on a fixed joint: ignored
inline constexpr const char* kWarnMimicJointMissing = "mimic_joint_missing";       // <mimic> names no joint: ignored
inline constexpr const char* kWarnMeshMissing = "mesh_missing";                    // a mesh file that does not exist
inline constexpr const char* kWarnPackageUriThreeSlashes = "package_uri_three_slashes";  // package:///pkg/path

// A joint that follows another (URDF <mimic joint="J" multiplier="m" offset="o"/> on joint
// `name`): q_name = m q_J + o, as written. Robot::coupling holds the chains resolved to the
// independent joints.
struct MimicJoint {
  std::string name;       // the mimic joint
  std::string joint;      // the joint it follows, as written (may itself be a mimic)
  double multiplier = 1;
  double offset = 0;
};

struct Robot {
  Model model;                                   // the full tree: every moving joint, mimics too
  JointCoupling coupling;                        // q_full = G q + o (identity without mimics)
  std::vector<std::string> joints;               // names of the independent joints (coupling order)
  std::vector<MimicJoint> mimic;                 // document order
  std::vector<Visual> visuals;
  std::vector<Collision> collisions;             // every <collision>, in link order then document order
  std::vector<Warning> load_warnings;            // structured, in the order they were found
  std::vector<std::string> warnings;             // the same, as sentences: load_warnings[i].detail
  std::vector<std::filesystem::path> meshes;     // distinct resolved mesh files
  std::string urdf;                              // the URDF text it was loaded from
  std::filesystem::path source_dir;              // folder of the URDF (relative mesh paths)
  bool mass_matrix_singular = false;             // a massless independent coordinate: FD/simulation refuse
  // The URDF has a `floating` joint from a world link to its root (model.floating is then true
  // unless LoadOptions::base said fixed).
  bool floating_in_urdf = false;
  // The URDF link dropped below which the free root goes ("world": the floating joint's parent,
  // or a `world` root link fixed to the robot when loaded floating); empty if none.
  std::string dropped_world_link;
  // The URDF's root is a link named `world` fixed to the robot by its only joint (dropped when
  // loaded floating): FloatingVariantDropsWorldLink.
  bool world_root_fixed = false;
};

// How the loader bolts the root link: as the URDF says (floating iff it has a `floating` joint
// from a world link), or forced.
enum class BaseMode { kAsUrdf, kFixed, kFloating };

struct LoadOptions {
  // Roots that package://NAME/... resolves against (like ROS_PACKAGE_PATH): the package NAME is
  // the folder under a root (searched to package_search_depth levels, symlinks not followed)
  // whose package.xml says <name>NAME</name>, else the folder named NAME (docs/urdf.md).
  // The URDF's own folder is always allowed for relative/file:// paths.
  std::vector<std::filesystem::path> package_paths;
  int package_search_depth = 4;
  // Mesh files chosen by the caller, keyed by the exact <mesh filename> string (e.g. uploaded
  // parts, see MatchMeshParts in core/urdf/mesh_uri.hpp). Each must lie inside the URDF's
  // folder or a package root, like any other mesh. URIs not listed resolve as usual.
  std::map<std::string, std::filesystem::path> mesh_files;
  std::size_t max_bytes = 8u << 20;   // URDF text size limit
  int max_depth = 64;                 // XML element nesting limit
  int max_links = 512;                // link count limit (also bounds DOF)
  bool require_meshes = false;        // true: a mesh file that does not exist is an error
  // true: refuse inertias that are not positive definite or break the triangle inequality
  // (instead of the warnings), welded links included, and a <mimic> naming a joint that does
  // not exist (instead of ignoring the tag), as loaders of physics engines do.
  bool strict = false;
  std::optional<std::string> tip_frame;  // override the default tip frame
  // Fixed or floating root (docs/floating-base.md). The loaded Model's other variant is
  // WithBase(model, !floating), except for a URDF whose root is a `world` link fixed to the
  // robot: its floating variant drops that link (load it again with base = kFloating).
  BaseMode base = BaseMode::kAsUrdf;
  // A fixed robot without a moving joint (dof 0) loads only when true; a floating one always
  // does (a drone body). Callers that accept dof 0 must guard the routes that need joints.
  bool allow_no_moving_joints = false;
};

// True when the floating variant of this URDF's robot differs from WithBase(fixed, true): its
// root is a link named `world` fixed to the robot (the loader drops it when floating).
bool FloatingVariantDropsWorldLink(const Robot& robot);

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
//  - <mimic> on a moving joint -> Robot::coupling and Robot::mimic (chains resolved); the
//    Model keeps every moving joint;
//  - default tip frame: the deepest link of the longest chain (every joint counted), ties to
//    the one reached through fewer moving joints, then the first in joint order;
//  - rejected with UrdfError: size/depth over the limits, DOCTYPE/ENTITY, malformed XML,
//    non-finite or unparsable numbers, cycles, several roots, missing links, planar joints,
//    floating joints except one from a world root link (with no other joint) to the robot's
//    root, a <mimic> naming a fixed joint or closing a cycle (strict: or a missing joint), a
//    negative mass or a principal moment below the noise level on a link that moves (strict:
//    any link, not positive definite, or breaking the triangle inequality; see
//    core/urdf/inertia.hpp), mesh paths leaving the allowed roots, no moving joint on a fixed
//    robot (unless allow_no_moving_joints);
//  - the root link {b}: its <inertial> (and every link fixed to it) -> model.base_inertia, for
//    fixed robots too (centroidal mass and CoM); a `floating` joint world -> root marks the
//    model floating and drops the world link (T_sb is then q's, the joint's <origin> is not
//    used); loaded floating (base = kFloating), a root link named `world` fixed to the robot by
//    its only joint is dropped too, as ROS tools do; base = kFixed bolts the root at the identity;
//  - <collision> elements -> Robot::collisions (a link without one touches nothing; the
//    contact simulation's no_collision_geometry warning lists such links);
//  - warnings (Robot::load_warnings, kinds kWarn* above).
// Thread-safe: urdfdom itself runs under a mutex in the "C" numeric locale.
Robot LoadUrdfFile(const std::filesystem::path& file, const LoadOptions& options = {});
// `base_dir` plays the role of the URDF's folder for relative and file:// mesh paths.
Robot LoadUrdfString(const std::string& xml, const std::filesystem::path& base_dir,
                     const LoadOptions& options = {});

}  // namespace chaindyn::urdf
