// chaindyn/core/se3.hpp — a rigid transform T = (R, p) in SE(3) stored as rotation + translation,
// with the adjoint actions on twists and wrenches written out (no 6x6 products).
//
// Book (Modern Robotics, 3.3.2, 3.4):
//   T = [R p; 0 1],  T^-1 = [R^T  -R^T p; 0 1]
//   [Ad_T] = [R 0; [p]R R]          twist  V_a = [Ad_Tab] V_b
//   [Ad_T]^T = [R^T  -R^T[p]; 0 R^T]  wrench F_b = [Ad_Tab]^T F_a
#pragma once

#include "core/types.hpp"

namespace chaindyn {

struct SE3 {
  Matrix3d R = Matrix3d::Identity();
  Vector3d p = Vector3d::Zero();

  SE3() = default;
  SE3(const Matrix3d& R_, const Vector3d& p_) : R(R_), p(p_) {}
  explicit SE3(const Matrix4d& T) : R(T.topLeftCorner<3, 3>()), p(T.topRightCorner<3, 1>()) {}

  static SE3 Identity() { return SE3(); }

  Matrix4d matrix() const {
    Matrix4d T = Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = R;
    T.topRightCorner<3, 1>() = p;
    return T;
  }

  // T1 * T2
  SE3 operator*(const SE3& o) const { return SE3(R * o.R, R * o.p + p); }

  // T^-1 = (R^T, -R^T p)
  SE3 inverse() const { return SE3(R.transpose(), -(R.transpose() * p)); }

  // Point x in the child frame -> parent frame.
  Vector3d transformPoint(const Vector3d& x) const { return R * x + p; }

  // [Ad_T] V = (R w, p x (R w) + R v)
  Vector6d Ad(const Vector6d& V) const {
    Vector6d out;
    const Vector3d Rw = R * V.head<3>();
    out.head<3>() = Rw;
    out.tail<3>() = p.cross(Rw) + R * V.tail<3>();
    return out;
  }

  // [Ad_{T^-1}] V = (R^T w, R^T (v - p x w))
  Vector6d AdInv(const Vector6d& V) const {
    Vector6d out;
    out.head<3>() = R.transpose() * V.head<3>();
    out.tail<3>() = R.transpose() * (V.tail<3>() - p.cross(V.head<3>()));
    return out;
  }

  // [Ad_T]^T F = (R^T (m - p x f), R^T f). With T = T_{ab}, this takes a wrench in {a} to the
  // same wrench in {b}; the backward pass uses it as F_i = [Ad_{T_{i+1,i}}]^T F_{i+1}.
  Vector6d AdT(const Vector6d& F) const {
    Vector6d out;
    out.head<3>() = R.transpose() * (F.head<3>() - p.cross(F.tail<3>()));
    out.tail<3>() = R.transpose() * F.tail<3>();
    return out;
  }

  // [Ad_{T^-1}]^T F = (R m + p x (R f), R f)
  Vector6d AdInvT(const Vector6d& F) const {
    Vector6d out;
    const Vector3d Rf = R * F.tail<3>();
    out.tail<3>() = Rf;
    out.head<3>() = R * F.head<3>() + p.cross(Rf);
    return out;
  }

  // The 6x6 matrix [Ad_T].
  Matrix6d AdMatrix() const;
};

// [ad_V] W = [V, W]: the Lie bracket of twists (book 8.2.2),
//   [ad_V] = [[w] 0; [v] [w]],   ad_V W = (w x w', w x v' + v x w').
inline Vector6d ad(const Vector6d& V, const Vector6d& W) {
  Vector6d out;
  const auto w = V.head<3>();
  const auto v = V.tail<3>();
  out.head<3>() = w.cross(W.head<3>());
  out.tail<3>() = w.cross(W.tail<3>()) + v.cross(W.head<3>());
  return out;
}

// [ad_V]^T F = (-(w x m) - v x f, -(w x f)),  since [ad_V]^T = [[w]^T [v]^T; 0 [w]^T]
//                                             = -[[w] [v]; 0 [w]]  (book 8.2.2).
inline Vector6d adT(const Vector6d& V, const Vector6d& F) {
  Vector6d out;
  const auto w = V.head<3>();
  const auto v = V.tail<3>();
  out.head<3>() = -(w.cross(F.head<3>()) + v.cross(F.tail<3>()));
  out.tail<3>() = -w.cross(F.tail<3>());
  return out;
}

}  // namespace chaindyn
