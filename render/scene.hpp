// chaindyn/render/scene.hpp — stage 1 of the renderer (MuJoCo's mjv_ stage): what to draw and
// where, from a robot and a joint vector. Pure: no GL, no files; unit-tested without a context.
//
// Every URDF <visual> becomes one Drawable whose world pose is
//   T_{0,geom}(q) = T_{0,f}(q) T_{f,visual}
// with T_{0,f}(q) the pose of the visual's frame f from FramesForwardKinematics
// (core/forward_kinematics.hpp, product of exponentials, Modern Robotics ch. 4) and
// T_{f,visual} the URDF <visual><origin>. Units: metres; poses are SE(3).
//
// Primitives are drawn as unit shapes scaled per axis (all in the geometry frame):
//   box:      [-1/2, 1/2]^3        scale = (x, y, z) size
//   cylinder: radius 1, length 1 along z, centred       scale = (r, r, length)
//   sphere:   radius 1                                   scale = (r, r, r)
//   mesh:     the file's vertices                        scale = <mesh scale>
#pragma once

#include <filesystem>
#include <vector>

#include <Eigen/Geometry>

#include "core/data.hpp"
#include "core/urdf/robot.hpp"

namespace chaindyn::render {

using AlignedBox3d = Eigen::AlignedBox3d;

enum class Shape : std::uint8_t { kMesh, kBox, kCylinder, kSphere };

struct Drawable {
  Shape shape = Shape::kBox;
  int visual = -1;                 // index into robot.visuals (and RobotMeshes::meshes)
  int body = -1;                   // moving body carrying it (-1: the fixed base)
  SE3 pose;                        // T_{0,geom}: world pose of the geometry frame
  Vector3d scale{1, 1, 1};         // per-axis scale of the unit shape / mesh (see above)
  urdf::Color color;               // URDF colour (or the default grey)
  bool has_color = false;          // false: a mesh may use its own material colours
  std::filesystem::path mesh_path; // kMesh: resolved file
  AlignedBox3d local_bounds;       // in the geometry frame, scale applied; empty if unknown
};

struct Scene {
  std::vector<Drawable> drawables;
  SE3 base;                        // pose of the base frame {0} (identity): triad
  SE3 tip;                         // T_{0,tip}(q) of model.tip_frame (identity if none): triad
  AlignedBox3d bounds;             // world box of the drawables' known extents and body origins
  // Points whose hull contains the robot: the 8 corners of each drawable's local box posed in
  // the world (oriented, so tighter than `bounds`), plus the body origins. Auto-framing fits these.
  std::vector<Vector3d> hull;
};

// Local box of a unit primitive after scaling (empty box for meshes).
AlignedBox3d PrimitiveBounds(Shape shape, const Vector3d& scale);

// World box of `local` (in the frame posed by T) : the box of its 8 transformed corners.
AlignedBox3d TransformBox(const SE3& T, const AlignedBox3d& local);

// Builds the scene of `robot` at joint vector q (n x 1, radians / metres).
// `mesh_bounds`, if given, holds one local box per visual (mesh scale applied; empty = unknown,
// e.g. RobotMeshes::local_bounds) and extends the scene bounds by the meshes' extents.
// Throws InvalidArgument("q", ...) for a wrong size or non-finite q.
Scene BuildScene(const urdf::Robot& robot, VecIn q,
                 const std::vector<AlignedBox3d>* mesh_bounds = nullptr);
// Same, reusing a caller Data (no Data allocation per call).
Scene BuildScene(const urdf::Robot& robot, Data& data, VecIn q,
                 const std::vector<AlignedBox3d>* mesh_bounds = nullptr);

}  // namespace chaindyn::render
