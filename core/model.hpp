// chaindyn/core/model.hpp — the immutable description of a kinematic tree, with its root
// link bolted to the world (fixed base) or free (floating base, core/floating_base.hpp).
//
// Bodies and joints are numbered 0..n-1 in topological order (parent index < own index);
// joint i moves body i relative to its parent body lambda(i) (-1 = the fixed base {0}).
// For a serial chain lambda(i) = i - 1 and the numbering is the book's (its link i is our
// body i-1: the book counts from 1, C++ from 0). See core/NOTATION.md.
//
// Per body i the model holds (book 8.3.2):
//   M[i]  = M_{lambda(i),i}: pose of {i} in {lambda(i)} at q = 0          (the book's Mlist)
//   joints[i].A = A_i: screw axis of joint i in {i}
//   inertia[i]  = G_i: spatial inertia of body i in {i}
// plus named frames rigidly attached to bodies (URDF links, tool frames, the tip {n+1}).
//
// The root link {b} (the URDF's root, body index -1) carries `base_inertia`: its own inertia
// and that of every link fixed to it, in {b}. A fixed model holds it at rest at the identity of
// the world (it counts only for the robot's mass and centre of mass, core/centroidal.hpp); a
// floating model (`floating = true`) gives it six more coordinates:
//   q  = [p_x, p_y, p_z, q_w, q_x, q_y, q_z, q_1..q_n]   nq = n + 7  (T_sb: p, unit quaternion of R_sb)
//   qd = [omega_b, v_b, qd_1..qd_n]                      nv = n + 6  (the root's body twist V_b)
// dof() stays n, the number of joints, in both cases.
//
// A Model is built once (ModelBuilder, or the URDF loader) and then shared read-only between
// threads; every per-call quantity lives in a Data (core/data.hpp).
#pragma once

#include <string>
#include <vector>

#include "core/joint.hpp"
#include "core/spatial_inertia.hpp"

namespace chaindyn {

// A named frame rigidly attached to body `body` (-1: the base) at pose `placement` = T_{body,frame}.
struct Frame {
  std::string name;
  int body = -1;
  SE3 placement;
};

class Model {
 public:
  // n: the number of joints (the root's six coordinates are not counted).
  int dof() const { return static_cast<int>(joints.size()); }
  // Size of the configuration q: n + 7 when floating, else n.
  int nq() const { return dof() + (floating ? 7 : 0); }
  // Size of the velocity qd, the acceleration qdd and tau: n + 6 when floating, else n.
  int nv() const { return dof() + (floating ? 6 : 0); }

  std::string name;
  std::vector<Joint> joints;               // joint i moves body i
  std::vector<std::string> body_names;     // name of body i
  std::vector<int> parent;                 // lambda(i), -1 for the base
  std::vector<SE3> M;                      // M_{lambda(i),i}
  std::vector<SpatialInertia> inertia;     // G_i in {i}
  std::vector<BodyInertia> G;              // G_i, precomputed for the recursions
  std::vector<std::vector<int>> children;  // bodies whose parent is i
  std::vector<int> children_of_base;
  std::vector<Frame> frames;               // every named frame (body frames included)
  std::string base_name = "base";
  int tip_frame = -1;                      // default {n+1} for F_tip (index into frames)
  Vector3d gravity{0, 0, -9.81};           // default g in the base frame (m/s^2); {s} when floating
  bool floating = false;                   // the root link is free (6 more coordinates)
  SpatialInertia base_inertia;             // the root link's inertia (fixed links merged), in {b}
  BodyInertia base_G;                      // base_inertia in applied form (ModelBuilder::Build)

  // Index of the frame called `name`, or -1.
  int FindFrame(const std::string& name) const;
  // Index of the joint called `name`, or -1.
  int FindJoint(const std::string& name) const;
  // Frame index for `name`; throws InvalidArgument("tip_frame"/argument) naming the frame if absent.
  int FrameIndex(const std::string& name, const std::string& argument = "frame") const;
  // Total mass of the moving bodies (kg): the root link's base_inertia is not counted.
  double TotalMass() const;
  // The whole robot's mass (kg): the moving bodies and the root link.
  double RobotMass() const { return TotalMass() + base_inertia.mass; }
  // True if body j is body i or one of its descendants (j in the subtree of i).
  bool InSubtree(int i, int j) const;
};

// The tip frame {n+1} a tip wrench F_tip acts at, by one rule used by every algorithm:
//   tip_frame >= 0: that frame (InvalidArgument("tip_frame") if it is not an index of model.frames);
//   tip_frame = -1: the model's default tip, model.tip_frame (ModelBuilder::Build always sets
//                   one); a model without one (tip_frame < 0) resolves to the base frame {0},
//                   frames[0], on which a tip wrench acts on no body.
int ResolveTipFrame(const Model& model, int tip_frame);

// The same tree with its root bolted to the world at the identity (floating = false) or free
// (floating = true); everything else, base_inertia included, is shared.
Model WithBase(const Model& model, bool floating);

// What a joint contributes when a body is added: the joint and the fixed transform before it.
struct JointSpec {
  std::string name;
  JointType type = JointType::kRevolute;
  int parent = -1;               // parent body, -1 for the base
  SE3 origin;                    // M_{parent,child}: the URDF <origin> of the joint
  Vector6d A = Vector6d::Zero(); // screw axis in the child frame; use Revolute/Prismatic helpers
  JointLimits limits;
  double damping = 0;
  double friction = 0;

  // A = (axis, 0): revolute about `axis` through the child frame's origin.
  static Vector6d RevoluteAxis(const Vector3d& axis) {
    Vector6d A;
    A << axis.normalized(), Vector3d::Zero();
    return A;
  }
  // A = (0, axis).
  static Vector6d PrismaticAxis(const Vector3d& axis) {
    Vector6d A;
    A << Vector3d::Zero(), axis.normalized();
    return A;
  }
};

// Builds a Model body by body, validating as it goes (throws InvalidArgument).
class ModelBuilder {
 public:
  explicit ModelBuilder(std::string robot_name = "robot", std::string base_name = "base");

  // Adds body `body_name` moved by `joint`; returns the new body's index.
  int AddBody(const JointSpec& joint, const SpatialInertia& inertia, const std::string& body_name);
  // Adds a named frame on body `body` (-1 = base); returns the frame index.
  int AddFrame(const std::string& name, int body, const SE3& placement);
  // Adds a rigid body to `body` without a joint (a merged fixed link): its inertia, given in
  // the frame `placement` = T_{body,link}, is added to the body's (body -1: to the root
  // link's base_inertia).
  void AddFixedInertia(int body, const SE3& placement, const SpatialInertia& inertia);
  // The root link's inertia (in {b}); AddFixedInertia(-1, ...) adds to it.
  void SetBaseInertia(const SpatialInertia& inertia);
  // Fixed (false, the default) or floating base.
  void SetFloating(bool floating) { model_.floating = floating; }
  void SetTipFrame(const std::string& name);
  void SetGravity(const Vector3d& g);

  int dof() const { return model_.dof(); }
  const Model& model() const { return model_; }

  // Finishes the model: derived quantities, default tip (the deepest body of the longest
  // chain, i.e. the last body of the longest root-to-leaf path, ties by lowest index).
  Model Build() const;

 private:
  Model model_;
  bool tip_set_ = false;
};

// The book's serial-chain description (Modern Robotics 8.3.2 and its code library):
//   Mlist: n+1 transforms M_{i-1,i} between link frames at q = 0 (the last is M_{n,n+1}: tip);
//   Glist: n spatial inertias G_i in {i};
//   Slist: 6 x n screw axes in the space frame.
// Joint i gets A_i = [Ad_{M_{0,i}^{-1}}] S_i; the tip frame is called "tip".
Model ModelFromBookLists(const std::vector<Matrix4d>& Mlist, const std::vector<Matrix6d>& Glist,
                         const Matrix6Xd& Slist, const std::string& name = "book_chain");

}  // namespace chaindyn
