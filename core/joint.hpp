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
      const double s = j.sign * std::sin(q), c = std::cos(q);  // sin and cos of one argument: one sincos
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

// M exp([A] q) with the joint's structure used (book 3.51, 3.88): for a rotation about +-e_a only
// two columns of R change, one sincos; for a translation only p changes.
template <int a>
inline SE3 PlacementRotationAxis(const SE3& M, double s, double c) {
  constexpr int b = (a + 1) % 3, d = (a + 2) % 3;
  // R = M.R Rot_a(theta):  col a = M.R e_a,  col b = c M.R e_b + s M.R e_d,  col d = c M.R e_d - s M.R e_b
  SE3 X;
  X.R.col(a) = M.R.col(a);
  X.R.col(b) = c * M.R.col(b) + s * M.R.col(d);
  X.R.col(d) = c * M.R.col(d) - s * M.R.col(b);
  X.p = M.p;
  return X;
}

// T_{lambda(i),i}(q) = M_{lambda(i),i} exp([A_i] q_i), the joint's structure used.
inline SE3 JointPlacement(const SE3& M, const Joint& j, double q) {
  const double theta = j.scale * q;
  switch (j.kind) {
    case JointMotionKind::kRotationX:
    case JointMotionKind::kRotationY:
    case JointMotionKind::kRotationZ: {
      const double s = std::sin(theta), c = std::cos(theta);  // one sincos call
      const double ss = j.sign * s;                           // rotation by sign * theta about e_a
      if (j.kind == JointMotionKind::kRotationX) return PlacementRotationAxis<0>(M, ss, c);
      if (j.kind == JointMotionKind::kRotationY) return PlacementRotationAxis<1>(M, ss, c);
      return PlacementRotationAxis<2>(M, ss, c);
    }
    case JointMotionKind::kTranslation:
      // exp([A] q) = (1, v theta):  T = (M.R, M.p + M.R v theta)
      return SE3(M.R, M.p + M.R * (j.unit.tail<3>() * theta));
    default:
      return M * JointMotion(j, q);
  }
}

// ---- products with the screw axis A, sparse for rotations about a coordinate axis ------------
// For kRotationX/Y/Z, A = (a e_k, 0) with a = sign * scale: every product below touches one or
// two components instead of six.

// A^T F: the component of the wrench F that does work on the joint.
inline double AxisDot(const Joint& j, const Vector6d& F) {
  switch (j.kind) {
    case JointMotionKind::kRotationX:
    case JointMotionKind::kRotationY:
    case JointMotionKind::kRotationZ:
      return j.sign * j.scale * F[static_cast<int>(j.kind)];
    default:
      return j.A.dot(F);
  }
}

// out += A x
inline void AddAxis(const Joint& j, double x, Vector6d& out) {
  switch (j.kind) {
    case JointMotionKind::kRotationX:
    case JointMotionKind::kRotationY:
    case JointMotionKind::kRotationZ:
      out[static_cast<int>(j.kind)] += j.sign * j.scale * x;
      return;
    default:
      out += j.A * x;
  }
}

// [ad_V] (A x) = (w x w', w x v' + v x w') with (w', v') = A x.
inline Vector6d AdAxis(const Vector6d& V, const Joint& j, double x) {
  Vector6d out;
  switch (j.kind) {
    case JointMotionKind::kRotationX:
    case JointMotionKind::kRotationY:
    case JointMotionKind::kRotationZ: {
      // u x (a e_k) for u = w and u = v: the two components of u other than k, permuted
      const int k = static_cast<int>(j.kind), b = (k + 1) % 3, d = (k + 2) % 3;
      const double a = j.sign * j.scale * x;
      out[k] = 0;
      out[b] = a * V[d];
      out[d] = -a * V[b];
      out[3 + k] = 0;
      out[3 + b] = a * V[3 + d];
      out[3 + d] = -a * V[3 + b];
      return out;
    }
    default:
      return ad(V, j.A * x);
  }
}

}  // namespace chaindyn
