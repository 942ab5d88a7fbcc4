#include "core/mass_matrix.hpp"

#include "core/checks.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/world_frame.hpp"

namespace chaindyn {

namespace detail {

void Crba(const Model& model, Data& data, VecIn q) {
  const int n = model.dof();

  // ---- forward pass, base to tip: T_{0,i} = T_{0,lambda(i)} M_{lambda(i),i} exp([A_i] q_i),
  //      S_i = [Ad_{T_{0,i}}] A_i, Yc_i = G_i^{0} (completed by the backward pass) -------------
  for (int i = 0; i < n; ++i) data.Yc[i] = BaseFrameBody(model, data, i, q[i]);

  // ---- backward pass, tip to base: when body i is reached its children have added theirs, so
  //      Yc_i is complete;  F_i = Yc_i S_i;  M_ji = M_ij = S_j^T F_i for j = i and its ancestors;
  //      Yc_lambda(i) += Yc_i (all in {0}: a plain sum of the ten parameters) ----------------
  MatrixXd& M = data.Mq;
  M.setZero();  // bodies that are neither ancestors nor descendants couple through nothing
  for (int i = n - 1; i >= 0; --i) {
    const BodyInertia& Yi = data.Yc[i];
    const Vector6d& Si = data.S0[i];
    const Vector6d Fi = Yi * Si;
    M(i, i) = Si.dot(Fi);
    const int p = model.parent[i];
    for (int j = p; j >= 0; j = model.parent[j]) M(i, j) = M(j, i) = data.S0[j].dot(Fi);
    if (p < 0) continue;
    BodyInertia& Yp = data.Yc[p];
    Yp.m += Yi.m;
    Yp.h += Yi.h;
    Yp.Io += Yi.Io;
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
    detail::Rnea(model, data, q, data.zeros, data.ei, g0, f0, ResolveTipFrame(model, -1), nullptr);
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
