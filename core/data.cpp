#include "core/data.hpp"

namespace chaindyn {

Data::Data(const Model& model) : n(model.dof()), ldlt(model.dof()) {
  const auto nb = static_cast<size_t>(n);
  T.assign(nb, SE3());
  oMi.assign(nb, SE3());
  oMf.assign(model.frames.size(), SE3());
  V.assign(nb, Vector6d::Zero());
  Vd.assign(nb, Vector6d::Zero());
  F.assign(nb, Vector6d::Zero());
  tau = VectorXd::Zero(n);
  Mq = MatrixXd::Zero(n, n);
  Yc.assign(nb, BodyInertia());
  G0.assign(nb, BodyInertia());
  S0.assign(nb, Vector6d::Zero());
  IA.assign(nb, Matrix6d::Zero());
  pA.assign(nb, Vector6d::Zero());
  c.assign(nb, Vector6d::Zero());
  oV.assign(nb, Vector6d::Zero());
  oA.assign(nb, Vector6d::Zero());
  U.assign(nb, Vector6d::Zero());
  D = VectorXd::Zero(n);
  u = VectorXd::Zero(n);
  qdd = VectorXd::Zero(n);
  bias = VectorXd::Zero(n);
  zeros = VectorXd::Zero(n);
  ei = VectorXd::Zero(n);
  J = Matrix6Xd::Zero(6, n);
  for (VectorXd* v : {&k1q, &k1v, &k2q, &k2v, &k3q, &k3v, &k4q, &k4v, &qtmp, &vtmp, &tau_total, &sim_q,
                      &sim_qd, &sim_tau})
    *v = VectorXd::Zero(n);
  ctrl_a = VectorXd::Zero(n);
}

}  // namespace chaindyn
