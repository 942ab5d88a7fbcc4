#include "core/mass_matrix.hpp"

#include "core/checks.hpp"
#include "core/inverse_dynamics.hpp"

namespace chaindyn {

namespace detail {

BodyInertia TransformInertia(const SE3& X, const BodyInertia& Y) {
  BodyInertia out;
  out.m = Y.m;
  const Vector3d y = X.R * Y.h;
  const Vector3d& p = X.p;
  // h' = R h + m p
  out.h = y + Y.m * p;
  // I_o' = R I_o R^T - [y][p] - [p][y] - m [p]^2, using [a][b] = b a^T - (a.b) 1:
  //      = R I_o R^T - (p y^T + y p^T) - m p p^T + (2 y.p + m p.p) 1
  out.Io.noalias() = X.R * Y.Io * X.R.transpose();
  const Vector3d mp = Y.m * p;
  out.Io.noalias() -= p * (y + mp).transpose();
  out.Io.noalias() -= y * p.transpose();
  out.Io.diagonal().array() += 2 * y.dot(p) + mp.dot(p);
  return out;
}

void Crba(const Model& model, Data& data, VecIn q) {
  const int n = model.dof();

  // ---- forward pass, base to tip: T_{0,i} = T_{0,lambda(i)} M_{lambda(i),i} exp([A_i] q_i),
  //      S_i = [Ad_{T_{0,i}}] A_i, G_i^{0} = G_i seen from {0} --------------------------------
  for (int i = 0; i < n; ++i) {
    const SE3& Ti = data.T[i] = model.M[i] * JointMotion(model.joints[i], q[i]);
    const int p = model.parent[i];
    const SE3& oMi = data.oMi[i] = p < 0 ? Ti : data.oMi[p] * Ti;
    const Joint& joint = model.joints[i];
    Vector6d& Si = data.S0[i];
    switch (joint.kind) {
      case JointMotionKind::kRotationX:
      case JointMotionKind::kRotationY:
      case JointMotionKind::kRotationZ: {
        // A = (s e_k, 0): S = (s R e_k, p x s R e_k)
        const Vector3d w = (joint.sign * joint.scale) * oMi.R.col(static_cast<int>(joint.kind));
        Si.head<3>() = w;
        Si.tail<3>() = oMi.p.cross(w);
        break;
      }
      default:
        Si = oMi.Ad(joint.A);
    }
    data.Ycrb[i] = TransformInertia(oMi, model.G[i]);
  }

  // ---- backward pass, tip to base: Yc_lambda(i) += Yc_i (all in {0}: a plain sum) --------
  for (int i = n - 1; i > 0; --i) {
    const int p = model.parent[i];
    if (p < 0) continue;
    BodyInertia& Yp = data.Ycrb[p];
    const BodyInertia& Yi = data.Ycrb[i];
    Yp.m += Yi.m;
    Yp.h += Yi.h;
    Yp.Io += Yi.Io;
  }

  // ---- columns: F_i = Yc_i S_i;  M_ji = M_ij = S_j^T F_i for j = i and its ancestors -------
  MatrixXd& M = data.Mq;
  for (int i = 0; i < n; ++i) {
    const Vector6d Fi = data.Ycrb[i] * data.S0[i];
    M(i, i) = data.S0[i].dot(Fi);
    // bodies that are not ancestors of i (nor descendants) couple through nothing: M_ij = 0
    for (int j = 0; j < i; ++j) M(i, j) = M(j, i) = 0;
    for (int j = model.parent[i]; j >= 0; j = model.parent[j]) M(i, j) = M(j, i) = data.S0[j].dot(Fi);
  }
}

}  // namespace detail

const MatrixXd& MassMatrixNaive(const Model& model, Data& data, VecIn q) {
  const int n = model.dof();
  CheckJointVector("q", q, n);
  // column i: M(q) e_i = InverseDynamics(q, qd = 0, qdd = e_i, g = 0, F_tip = 0)   (book 8.3.3)
  const Vector3d g0 = Vector3d::Zero();
  const Vector6d f0 = Vector6d::Zero();
  data.zeros.setZero();
  for (int i = 0; i < n; ++i) {
    data.ei.setZero();
    data.ei[i] = 1;
    detail::Rnea(model, data, q, data.zeros, data.ei, g0, f0, model.tip_frame < 0 ? 0 : model.tip_frame, nullptr);
    data.Mq.col(i) = data.tau;
  }
  return data.Mq;
}

const MatrixXd& MassMatrix(const Model& model, Data& data, VecIn q) {
  CheckJointVector("q", q, model.dof());
  detail::Crba(model, data, q);
  return data.Mq;
}

}  // namespace chaindyn
