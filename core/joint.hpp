// chaindyn/core/joint.hpp — everything that differs between joint types lives here, so the
// algorithms never branch on the type themselves.
//
// Every joint has one degree of freedom and a screw axis A_i expressed in its child body's
// frame {i} (book 8.3.2). The joint motion is exp([A_i] q_i):
//   revolute / continuous  A = (omega, v) with |omega| = 1  (v = 0 when the axis passes
//                          through the origin of {i}, as in every URDF)
//   prismatic              A = (0, v) with |v| = 1
// and the pose of {i} in its parent {lambda(i)} is T_{lambda(i),i}(q) = M_{lambda(i),i} exp([A_i] q_i).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "core/se3.hpp"

namespace chaindyn {

enum class JointType : std::uint8_t { kRevolute, kContinuous, kPrismatic };

const char* JointTypeName(JointType t);  // "revolute", "continuous", "prismatic"

// How exp([A] q) is evaluated; chosen once per joint when the model is built.
enum class JointMotionKind : std::uint8_t {
  kRotationX, kRotationY, kRotationZ,  // A = (+-e_k, 0): one sin/cos, no general Rodrigues
  kRotation,                           // A = (omega, 0), arbitrary unit omega
  kScrew,                              // A = (omega, v), axis not through the origin of {i}
  kTranslation,                        // A = (0, v)
};

struct JointLimits {
  double lower = -std::numeric_limits<double>::infinity();     // rad or m
  double upper = std::numeric_limits<double>::infinity();      // rad or m
  double velocity = std::numeric_limits<double>::infinity();   // rad/s or m/s
  double effort = std::numeric_limits<double>::infinity();     // N m or N
};

struct Joint {
  std::string name;
  JointType type = JointType::kRevolute;
  Vector6d A = Vector6d::Zero();  // screw axis in {i}, as given (the book allows |omega| != 1)
  JointMotionKind kind = JointMotionKind::kRotation;
  double scale = 1;               // |omega| (revolute) or |v| (prismatic): A = scale * unit screw
  Vector6d unit = Vector6d::Zero();  // A / scale
  double sign = 1;                // for kRotationX/Y/Z: unit = (sign * e_k, 0)
  JointLimits limits;
  double damping = 0;             // viscous: tau_damp = -damping * qd            (N m s/rad)
  double friction = 0;            // Coulomb: tau_fric = -friction * sign(qd)     (N m)
};

// Classifies A and fills kind/scale/unit/sign; throws InvalidArgument if A is not a screw of
// the joint's type (revolute: omega != 0 and pitch zero; prismatic: omega = 0, v != 0).
void ClassifyJoint(Joint& joint);

// Rodrigues' formula for a unit axis w: R = c I + s [w] + (1 - c) w w^T   (book 3.51)
inline Matrix3d RotationAboutAxis(const Vector3d& w, double s, double c) {
  Matrix3d R = (1 - c) * (w * w.transpose());
  R.diagonal().array() += c;
  R(0, 1) -= s * w.z();
  R(0, 2) += s * w.y();
  R(1, 0) += s * w.z();
  R(1, 2) -= s * w.x();
  R(2, 0) -= s * w.y();
  R(2, 1) += s * w.x();
  return R;
}

// exp([A] q) for the joint: exp([unit] theta) with theta = scale * q.
inline SE3 JointMotion(const Joint& j, double q) {
  q *= j.scale;
  switch (j.kind) {
    case JointMotionKind::kRotationX:
    case JointMotionKind::kRotationY:
    case JointMotionKind::kRotationZ: {
      // Rotation about +-e_a: only the 2x2 block of the other two axes changes.
      const double s = std::sin(j.sign * q), c = std::cos(q);
      SE3 X;
      const int a = static_cast<int>(j.kind);
      const int b = (a + 1) % 3, d = (a + 2) % 3;
      X.R(b, b) = c;
      X.R(b, d) = -s;
      X.R(d, b) = s;
      X.R(d, d) = c;
      return X;
    }
    case JointMotionKind::kRotation:
      return SE3(RotationAboutAxis(j.unit.head<3>(), std::sin(q), std::cos(q)), Vector3d::Zero());
    case JointMotionKind::kTranslation:
      return SE3(Matrix3d::Identity(), j.unit.tail<3>() * q);
    case JointMotionKind::kScrew:
    default: {
      // General screw (book 3.88), written as p = (I - R)(w x v) + w w^T v q.
      const Vector3d w = j.unit.head<3>(), v = j.unit.tail<3>();
      SE3 X(RotationAboutAxis(w, std::sin(q), std::cos(q)), Vector3d::Zero());
      const Vector3d wxv = w.cross(v);
      X.p = wxv - X.R * wxv + w * (w.dot(v) * q);
      return X;
    }
  }
}

}  // namespace chaindyn
