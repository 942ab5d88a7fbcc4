#include "core/energy.hpp"

#include "core/checks.hpp"
#include "core/forward_kinematics.hpp"

namespace chaindyn {

namespace {

// K = sum_i 1/2 V_i^T G_i V_i, from data.V.
double KineticFromTwists(const Model& model, const Data& data) {
  double K = 0;
  for (int i = 0; i < model.dof(); ++i) K += data.V[i].dot(model.G[i] * data.V[i]);
  return 0.5 * K;
}

// P = -g . sum_i m_i c_i(world) = -g . sum_i (R_{0,i} h_i + m_i p_{0,i}), from data.oMi.
double PotentialFromPoses(const Model& model, const Data& data, const Vector3d& gravity) {
  Vector3d mc = Vector3d::Zero();
  for (int i = 0; i < model.dof(); ++i) {
    const SE3& X = data.oMi[i];
    mc.noalias() += X.R * model.G[i].h;
    mc += model.G[i].m * X.p;
  }
  return -gravity.dot(mc);
}

}  // namespace

double KineticEnergy(const Model& model, Data& data, VecIn q, VecIn qd) {
  const int n = model.dof();
  CheckJointVector("q", q, n);
  CheckJointVector("qd", qd, n);
  // forward recursion: V_i = [Ad_{T_{i,lambda(i)}}] V_lambda(i) + A_i qd_i
  for (int i = 0; i < n; ++i) {
    const SE3& Ti = data.T[i] = JointPlacement(model.M[i], model.joints[i], q[i]);
    const int p = model.parent[i];
    data.V[i] = model.joints[i].A * qd[i];
    if (p >= 0) data.V[i] += Ti.AdInv(data.V[p]);
  }
  return KineticFromTwists(model, data);
}

double PotentialEnergy(const Model& model, Data& data, VecIn q, const Vector3d& gravity) {
  CheckFinite3("gravity", gravity);
  ForwardKinematics(model, data, q);  // checks q
  return PotentialFromPoses(model, data, gravity);
}

namespace detail {

void EnergyTermsAfterAba(const Model& model, const Data& data, const Vector3d& gravity, double& kinetic,
                         double& potential) {
  double K = 0;
  Vector3d mc = Vector3d::Zero();
  for (int i = 0; i < model.dof(); ++i) {
    const BodyInertia& Y = data.G0[i];
    K += data.oV[i].dot(Y * data.oV[i]);  // V^T G V is the same in every frame
    mc += Y.h;                            // m c in {0}
  }
  kinetic = 0.5 * K;
  potential = -gravity.dot(mc);
}

double EnergyAfterAba(const Model& model, const Data& data, const Vector3d& gravity) {
  double K, P;
  EnergyTermsAfterAba(model, data, gravity, K, P);
  return K + P;  // 1/2 K' + (-g . mc) == 1/2 K' - g . mc exactly
}

}  // namespace detail

}  // namespace chaindyn
