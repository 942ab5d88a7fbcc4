// chaindyn/core/world_frame.hpp — the base-frame quantities shared by the composite rigid body
// algorithm (core/mass_matrix.hpp) and the articulated body algorithm (core/forward_dynamics.hpp).
// Internal (namespace detail); unchecked.
//
// Both algorithms run in the fixed base frame {0} (as Pinocchio does): composite and
// articulated inertias of children then add to their parent's without a change of frame.
// Per body i, base to tip:
//   T_{lambda(i),i} = M_{lambda(i),i} exp([A_i] q_i)            JointPlacement (core/joint.hpp)
//   T_{0,i}         = T_{0,lambda(i)} T_{lambda(i),i}
//   S_i             = [Ad_{T_{0,i}}] A_i                        screw axis in {0}
//   G_i^0           = G_i seen from {0}                          TransformInertia
#pragma once

#include <cmath>

#include "core/data.hpp"

namespace chaindyn::detail {

// [Ad_T] A for the joint's A, with T = T_{0,i} = (R, p):  (R w, p x R w + R v).
inline Vector6d ScrewInBase(const SE3& T, const Joint& j) {
  Vector6d S;
  switch (j.kind) {
    case JointMotionKind::kRotationX:
    case JointMotionKind::kRotationY:
    case JointMotionKind::kRotationZ: {
      const Vector3d w = (j.sign * j.scale) * T.R.col(static_cast<int>(j.kind));
      S.head<3>() = w;
      S.tail<3>() = T.p.cross(w);
      return S;
    }
    case JointMotionKind::kTranslation:
      S.head<3>().setZero();
      S.tail<3>() = T.R * j.A.tail<3>();
      return S;
    default:
      return T.Ad(j.A);
  }
}

// The rigid-body inertia (m, h, I_o) given in {b}, expressed in {a} with X = T_{ab} = (R, p):
//   m' = m,   h' = R h + m p,
//   I_o' = R I_o R^T - [y][p] - [p][y] - m [p]^2,  y = R h          (parallel-axis theorem, 8.2.1)
//        = R I_o R^T - (p y^T + y p^T + m p p^T) + (2 y.p + m p.p) 1   using [a][b] = b a^T - (a.b) 1
// Only the six independent entries of the symmetric I_o' are computed.
inline BodyInertia TransformInertia(const SE3& X, const BodyInertia& Y) {
  const Matrix3d& R = X.R;
  const Vector3d& p = X.p;
  BodyInertia out;
  out.m = Y.m;
  const Vector3d y = R * Y.h;
  out.h = y + Y.m * p;
  Matrix3d B;
  B.noalias() = R * Y.Io;  // B = R I_o;  (R I_o R^T)_rc = B.row(r) . R.row(c)
  const double diag = 2 * y.dot(p) + Y.m * p.dot(p);
  for (int r = 0; r < 3; ++r) {
    for (int c = r; c < 3; ++c) {
      const double v = B(r, 0) * R(c, 0) + B(r, 1) * R(c, 1) + B(r, 2) * R(c, 2) -
                       (p[r] * y[c] + y[r] * p[c] + Y.m * p[r] * p[c]) + (r == c ? diag : 0.0);
      out.Io(r, c) = v;
      out.Io(c, r) = v;
    }
  }
  return out;
}

// The forward pass both algorithms share, for body i: data.T[i], data.oMi[i], data.S0[i] and
// data.Ycrb[i] = G_i^0 (the body's own inertia in {0}).
inline void BaseFrameBody(const Model& model, Data& data, int i, double qi) {
  const Joint& joint = model.joints[i];
  const SE3& Ti = data.T[i] = JointPlacement(model.M[i], joint, qi);
  const int p = model.parent[i];
  const SE3& oMi = data.oMi[i] = p < 0 ? Ti : data.oMi[p] * Ti;
  data.S0[i] = ScrewInBase(oMi, joint);
  data.Ycrb[i] = TransformInertia(oMi, model.G[i]);
}

}  // namespace chaindyn::detail
