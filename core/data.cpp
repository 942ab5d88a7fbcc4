#include "core/data.hpp"

namespace chaindyn {

Data::Data(const Model& model) : n(model.dof()), nv(model.nv()), ldlt(model.nv()) {
  const auto nb = static_cast<size_t>(n);
  T.assign(nb, SE3());
  oMi.assign(nb, SE3());
  oMf.assign(model.frames.size(), SE3());
  V.assign(nb, Vector6d::Zero());
  Vd.assign(nb, Vector6d::Zero());
  F.assign(nb, Vector6d::Zero());
  tau = VectorXd::Zero(nv);
  Mq = MatrixXd::Zero(nv, nv);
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
  qdd = VectorXd::Zero(nv);
  bias = VectorXd::Zero(nv);
  zeros = VectorXd::Zero(nv);
  ei = VectorXd::Zero(nv);
  J = Matrix6Xd::Zero(6, nv);
  centroidal.matrix = Matrix6Xd::Zero(6, nv);
  for (VectorXd* v : {&k1q, &k1v, &k2q, &k2v, &k3q, &k3v, &k4q, &k4v, &qtmp, &vtmp, &tau_total, &sim_q,
                      &sim_qd, &sim_tau})
    *v = VectorXd::Zero(n);
  ctrl_a = VectorXd::Zero(n);
}

}  // namespace chaindyn
