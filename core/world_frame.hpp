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
//   m' = m,   y = R h,   h' = y + m p,
//   I_o' = R I_o R^T - [y][p] - [p][y] - m [p]^2                     (parallel-axis theorem, 8.2.1)
//        = R I_o R^T - (p h'^T + y p^T) + (p.h' + y.p) 1       using [a][b] = b a^T - (a.b) 1
// Only the six independent entries of the symmetric I_o' are computed.
inline BodyInertia TransformInertia(const SE3& X, const BodyInertia& Y) {
  const Matrix3d& R = X.R;
  const Vector3d& p = X.p;
  BodyInertia out;
  out.m = Y.m;
  const Vector3d y = R * Y.h;
  const Vector3d h = out.h = y + Y.m * p;
  Matrix3d B;
  B.noalias() = R * Y.Io;  // B = R I_o;  (R I_o R^T)_rc = B.row(r) . R.row(c)
  const double diag = p.dot(h) + y.dot(p);
  Matrix3d& I = out.Io;
    I(0, 0) = B.row(0).dot(R.row(0)) - (p[0] * h[0] + y[0] * p[0]) + diag;
  I(1, 1) = B.row(1).dot(R.row(1)) - (p[1] * h[1] + y[1] * p[1]) + diag;
  I(2, 2) = B.row(2).dot(R.row(2)) - (p[2] * h[2] + y[2] * p[2]) + diag;
  I(0, 1) = I(1, 0) = B.row(0).dot(R.row(1)) - (p[0] * h[1] + y[0] * p[1]);
  I(0, 2) = I(2, 0) = B.row(0).dot(R.row(2)) - (p[0] * h[2] + y[0] * p[2]);
  I(1, 2) = I(2, 1) = B.row(1).dot(R.row(2)) - (p[1] * h[2] + y[1] * p[2]);
  return out;
}

// T_{0,i} = T_{0,lambda(i)} M_{lambda(i),i} exp([A_i] q_i); for a rotation about +-e_a only two
// columns of the rotation change (core/joint.hpp), applied after the constant product.
inline void BasePlacement(const SE3& oMp, const SE3& M, const Joint& j, double q, SE3& oMi) {
  switch (j.kind) {
    case JointMotionKind::kRotationX:
    case JointMotionKind::kRotationY:
    case JointMotionKind::kRotationZ: {
      const double theta = j.scale * q;
      const double s = j.sign * std::sin(theta), c = std::cos(theta);
      const int a = static_cast<int>(j.kind), b = (a + 1) % 3, d = (a + 2) % 3;
      // R = (R_{0,lambda} M.R) Rot_a(sign theta):  col b = c P e_b + s P e_d,  col d = c P e_d - s P e_b
      Matrix3d P;
      P.noalias() = oMp.R * M.R;
      oMi.R.col(a) = P.col(a);
      oMi.R.col(b) = c * P.col(b) + s * P.col(d);
      oMi.R.col(d) = c * P.col(d) - s * P.col(b);
      oMi.p.noalias() = oMp.R * M.p;
      oMi.p += oMp.p;
      return;
    }
    default:
      oMi = oMp * JointPlacement(M, j, q);
  }
}

// The forward pass both algorithms share, for body i: data.oMi[i] = T_{0,i}, data.S0[i] = S_i;
// returns G_i^0 (the body's own inertia in {0}).
inline BodyInertia BaseFrameBody(const Model& model, Data& data, int i, double qi) {
  const Joint& joint = model.joints[i];
  const int p = model.parent[i];
  SE3& oMi = data.oMi[i];
  if (p < 0) oMi = JointPlacement(model.M[i], joint, qi);
  else BasePlacement(data.oMi[p], model.M[i], joint, qi, oMi);
  data.S0[i] = ScrewInBase(oMi, joint);
  return TransformInertia(oMi, model.G[i]);
}

}  // namespace chaindyn::detail
