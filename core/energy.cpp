#include "core/energy.hpp"

#include "core/checks.hpp"
#include "core/floating_base.hpp"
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
  if (model.floating) {
    CheckConfiguration(model, q, "q");
    CheckVelocity(model, qd, "qd");
    // V_i = [Ad_{T_{i,lambda(i)}}] V_lambda(i) + A_i qd_i from V_root = V_b
    const Vector6d Vb = qd.head<6>();
    const auto qj = q.tail(n);
    const auto qdj = qd.tail(n);
    for (int i = 0; i < n; ++i) {
      const SE3& Ti = data.T[i] = JointPlacement(model.M[i], model.joints[i], qj[i]);
      const int p = model.parent[i];
      data.V[i] = model.joints[i].A * qdj[i] + Ti.AdInv(p < 0 ? Vb : data.V[p]);
    }
    return KineticFromTwists(model, data) + 0.5 * Vb.dot(model.base_G * Vb);
  }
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
  if (!model.floating) return PotentialFromPoses(model, data, gravity);
  // the root link: -m_b g . c_b, c_b = R_sb c + p (data.oMi are in {s})
  const SE3& X = data.oMb;
  const Vector3d mc = X.R * model.base_G.h + model.base_G.m * X.p;
  return PotentialFromPoses(model, data, gravity) - gravity.dot(mc);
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
  if (model.floating) {
    // the root, and {b} carried to {s}: sum m c in {s} = R_sb (sum h in {b}) + m_total p
    const Vector6d& Vb = data.V_root;
    K += Vb.dot(model.base_G * Vb);
    mc += model.base_G.h;
    const double m = model.TotalMass() + model.base_G.m;
    mc = data.oMb.R * mc + m * data.oMb.p;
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
