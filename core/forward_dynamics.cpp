#include "core/forward_dynamics.hpp"

#include <string>

#include "core/checks.hpp"
#include "core/floating_base.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/mass_matrix.hpp"
#include "core/world_frame.hpp"

namespace chaindyn {

namespace {

// G (6 x 6) = [I_o [h]; [h]^T m 1] from the ten parameters.
inline void SetInertiaMatrix(const BodyInertia& G, Matrix6d& out) {
  out.topLeftCorner<3, 3>() = G.Io;
  Matrix3d H;
  H << 0, -G.h.z(), G.h.y(), G.h.z(), 0, -G.h.x(), -G.h.y(), G.h.x(), 0;
  out.topRightCorner<3, 3>() = H;
  out.bottomLeftCorner<3, 3>() = H.transpose();
  out.bottomRightCorner<3, 3>() = G.m * Matrix3d::Identity();
}

[[noreturn]] void ThrowSingular(const Model& model, int i, double D) {
  throw NumericalError("forward dynamics: the mass matrix is singular at joint '" + model.joints[i].name +
                       "' (articulated inertia about its axis D = " + std::to_string(D) +
                       "): the subtree it moves has no mass or inertia along the joint");
}

}  // namespace

namespace detail {

void Aba(const Model& model, Data& data, VecIn q, VecIn qd, VecIn tau, const Vector3d& gravity,
         const Vector6d& f_tip, int tip_frame) {
  const int n = model.dof();

  // ---- pass 1, base to tip (all in {0}) ---------------------------------------------------
  for (int i = 0; i < n; ++i) {
    // T_{0,i}, S_i = [Ad_{T_{0,i}}] A_i, G_i^0
    data.G0[i] = BaseFrameBody(model, data, i, q[i]);
    const Vector6d& Si = data.S0[i];
    const int p = model.parent[i];
    // V_i = V_lambda(i) + S_i qd_i
    const Vector6d vJ = Si * qd[i];
    Vector6d& Vi = data.oV[i];
    if (p < 0) {
      Vi = vJ;
      data.c[i].setZero();  // [ad_vJ] vJ = 0
    } else {
      Vi = data.oV[p] + vJ;
      // c_i = [ad_{V_i}] S_i qd_i
      data.c[i] = ad(Vi, vJ);
    }
    // IA_i = G_i^0,  pA_i = -[ad_{V_i}]^T G_i^0 V_i
    const BodyInertia& Gi = data.G0[i];
    SetInertiaMatrix(Gi, data.IA[i]);
    data.pA[i] = -adT(Vi, Gi * Vi);
  }
  // F_tip (in the tip frame {n+1}) enters like a wrench the tip body must supply:
  //   pA_b += [Ad_{T_{n+1,0}}]^T F_tip,  T_{0,n+1} = T_{0,b} T_{b,n+1}
  const Frame& tip = model.frames[tip_frame];
  if (tip.body >= 0) data.pA[tip.body] += (data.oMi[tip.body] * tip.placement).AdInvT(f_tip);

  // ---- pass 2, tip to base: articulated inertias and bias wrenches --------------------------
  for (int i = n - 1; i >= 0; --i) {
    const Matrix6d& IAi = data.IA[i];
    const Vector6d& Si = data.S0[i];
    // U_i = IA_i S_i,  D_i = S_i^T U_i,  u_i = tau_i - S_i^T pA_i
    Vector6d& Ui = data.U[i];
    Ui.noalias() = IAi * Si;
    const double Di = data.D[i] = Si.dot(Ui);
    if (!(Di > 1e-12 * IAi.diagonal().sum())) ThrowSingular(model, i, Di);
    const double ui = data.u[i] = tau[i] - Si.dot(data.pA[i]);
    const int p = model.parent[i];
    if (p < 0) continue;
    // Ia_i = IA_i - U_i U_i^T / D_i;  IA_lambda(i) += Ia_i
    Matrix6d Ia = IAi;
    Ia.noalias() -= (Ui / Di) * Ui.transpose();
    data.IA[p] += Ia;
    // pa_i = pA_i + Ia_i c_i + U_i u_i / D_i;  pA_lambda(i) += pa_i
    Vector6d& pAp = data.pA[p];
    pAp += data.pA[i] + (ui / Di) * Ui;
    pAp.noalias() += Ia * data.c[i];
  }

  // ---- pass 3, base to tip: accelerations (Vdot_base = (0, -g)) ---------------------------
  Vector6d a0;
  a0 << Vector3d::Zero(), -gravity;
  for (int i = 0; i < n; ++i) {
    const int p = model.parent[i];
    // a'_i = Vdot_lambda(i) + c_i
    const Vector6d a = (p < 0 ? a0 : data.oA[p]) + data.c[i];
    // qdd_i = (u_i - U_i^T a'_i) / D_i
    const double qddi = data.qdd[i] = (data.u[i] - data.U[i].dot(a)) / data.D[i];
    // Vdot_i = a'_i + S_i qdd_i
    data.oA[i] = a + data.S0[i] * qddi;
  }
}

void AbaFloating(const Model& model, Data& data, VecIn q, VecIn qd, VecIn tau, const Vector3d& gravity,
                 const Vector6d& f_tip, int tip_frame) {
  const int n = model.dof();
  const auto qj = q.tail(n);
  const auto qdj = qd.tail(n);
  const SE3 Tsb = data.oMb = BasePose(q);
  // {b} is the inertial frame at the instant: the root's spatial velocity there is V_b.
  const Vector6d Vb = data.V_root = qd.head<6>();

  // ---- pass 1, root to tip (all in {b}) ---------------------------------------------------
  for (int i = 0; i < n; ++i) {
    data.G0[i] = BaseFrameBody(model, data, i, qj[i]);
    const Vector6d& Si = data.S0[i];
    const int p = model.parent[i];
    const Vector6d vJ = Si * qdj[i];
    Vector6d& Vi = data.oV[i];
    // V_i = V_lambda(i) + S_i qd_i (the root's children from V_b);  c_i = [ad_{V_i}] S_i qd_i
    Vi = (p < 0 ? Vb : data.oV[p]) + vJ;
    data.c[i] = ad(Vi, vJ);
    const BodyInertia& Gi = data.G0[i];
    SetInertiaMatrix(Gi, data.IA[i]);
    data.pA[i] = -adT(Vi, Gi * Vi);
  }
  // the root: IA_root = G_root,  pA_root = -[ad_{V_b}]^T G_root V_b
  SetInertiaMatrix(model.base_G, data.IA_root);
  data.pA_root = -adT(Vb, model.base_G * Vb);
  const Frame& tip = model.frames[tip_frame];
  if (tip.body >= 0) data.pA[tip.body] += (data.oMi[tip.body] * tip.placement).AdInvT(f_tip);
  else data.pA_root += tip.placement.AdInvT(f_tip);

  // ---- pass 2, tip to root ----------------------------------------------------------------
  for (int i = n - 1; i >= 0; --i) {
    const Matrix6d& IAi = data.IA[i];
    const Vector6d& Si = data.S0[i];
    Vector6d& Ui = data.U[i];
    Ui.noalias() = IAi * Si;
    const double Di = data.D[i] = Si.dot(Ui);
    if (!(Di > 1e-12 * IAi.diagonal().sum())) ThrowSingular(model, i, Di);
    const double ui = data.u[i] = tau[kBaseNv + i] - Si.dot(data.pA[i]);
    const int p = model.parent[i];
    Matrix6d Ia = IAi;
    Ia.noalias() -= (Ui / Di) * Ui.transpose();
    Matrix6d& IAp = p < 0 ? data.IA_root : data.IA[p];
    Vector6d& pAp = p < 0 ? data.pA_root : data.pA[p];
    IAp += Ia;
    pAp += data.pA[i] + (ui / Di) * Ui;
    pAp.noalias() += Ia * data.c[i];
  }

  // ---- the root: a_root = IA_root^-1 (tau_root - pA_root), with the fake gravity in it -------
  const Eigen::LDLT<Matrix6d> root(data.IA_root);
  const auto& Dr = root.vectorD();
  if (root.info() != Eigen::Success || !(Dr.minCoeff() > 1e-12 * Dr.cwiseAbs().maxCoeff()))
    throw NumericalError("forward dynamics: the robot has no mass or inertia (the root's articulated inertia is "
                         "singular)");
  data.oA_root = root.solve(Vector6d(tau.head<6>() - data.pA_root));
  // Vdot_b = a_root + (0, g_b)
  data.qdd.head<6>() = data.oA_root - RootGravityAcceleration(Tsb, gravity);

  // ---- pass 3, root to tip ------------------------------------------------------------------
  for (int i = 0; i < n; ++i) {
    const int p = model.parent[i];
    const Vector6d a = (p < 0 ? data.oA_root : data.oA[p]) + data.c[i];
    const double qddi = data.qdd[kBaseNv + i] = (data.u[i] - data.U[i].dot(a)) / data.D[i];
    data.oA[i] = a + data.S0[i] * qddi;
  }
}

}  // namespace detail

namespace {
// tau of n entries on a floating model: a zero root wrench, in data.bias (nv).
Eigen::Ref<const VectorXd> FloatingTau(const Model& model, Data& data, VecIn tau) {
  if (tau.size() == model.nv()) {
    CheckForce(model, tau, "tau");
    return tau;
  }
  if (tau.size() != model.dof()) CheckForce(model, tau, "tau");  // throws the size message
  CheckJointVector("tau", tau, model.dof());
  data.bias.head<6>().setZero();
  data.bias.tail(model.dof()) = tau;
  return data.bias;
}
}  // namespace

namespace {
int CheckFd(const Model& model, VecIn q, VecIn qd, VecIn tau, const Loads& loads) {
  const int n = model.dof();
  CheckJointVector("q", q, n);
  CheckJointVector("qd", qd, n);
  CheckJointVector("tau", tau, n);
  return detail::CheckLoads(model, loads);
}
}  // namespace

const VectorXd& ForwardDynamicsNaive(const Model& model, Data& data, VecIn q, VecIn qd, VecIn tau,
                                     const Loads& loads) {
  if (model.floating) {
    CheckConfiguration(model, q, "q");
    CheckVelocity(model, qd, "qd");
    const int tip = detail::CheckLoads(model, loads);
    const VectorXd tau_full = FloatingTau(model, data, tau);  // copied: data.bias is reused below
    // M: nv inverse-dynamics calls; b = ID(q, qd, 0) with gravity and F_tip; M qdd = tau - b
    MassMatrixNaive(model, data, q);
    data.zeros.setZero();
    detail::RneaFloating(model, data, q, qd, data.zeros, loads.gravity, loads.f_tip, tip, nullptr);
    data.bias = tau_full - data.tau;
    data.ldlt.compute(data.Mq);
    const auto& Dv = data.ldlt.vectorD();
    if (data.ldlt.info() != Eigen::Success || !(Dv.minCoeff() > 1e-12 * Dv.cwiseAbs().maxCoeff()))
      throw NumericalError("forward dynamics: the mass matrix is singular (a moving subtree has no mass or inertia)");
    data.qdd = data.ldlt.solve(data.bias);
    return data.qdd;
  }
  const int tip = CheckFd(model, q, qd, tau, loads);
  if (model.dof() == 0) return data.qdd;
  // M(q): n inverse-dynamics calls (book 8.3.3)
  MassMatrixNaive(model, data, q);
  // b = c(q, qd) + g(q) + J^T F_tip = ID(q, qd, qdd = 0) with gravity and F_tip
  data.zeros.setZero();
  detail::Rnea(model, data, q, qd, data.zeros, loads.gravity, loads.f_tip, tip, nullptr);
  // M qdd = tau - b, solved by LDL^T
  data.bias = tau - data.tau;
  data.ldlt.compute(data.Mq);
  const auto& Dv = data.ldlt.vectorD();
  const double dmax = Dv.cwiseAbs().maxCoeff();
  if (data.ldlt.info() != Eigen::Success || !(Dv.minCoeff() > 1e-12 * dmax))
    throw NumericalError("forward dynamics: the mass matrix is singular (a moving subtree has no mass or inertia)");
  data.qdd = data.ldlt.solve(data.bias);
  return data.qdd;
}

const VectorXd& ForwardDynamicsNaive(const Model& model, Data& data, VecIn q, VecIn qd, VecIn tau) {
  return ForwardDynamicsNaive(model, data, q, qd, tau, Loads::Of(model));
}

const VectorXd& ForwardDynamics(const Model& model, Data& data, VecIn q, VecIn qd, VecIn tau, const Loads& loads) {
  if (model.floating) {
    CheckConfiguration(model, q, "q");
    CheckVelocity(model, qd, "qd");
    const int tip = detail::CheckLoads(model, loads);
    const Eigen::Ref<const VectorXd> tau_full = FloatingTau(model, data, tau);
    detail::AbaFloating(model, data, q, qd, tau_full, loads.gravity, loads.f_tip, tip);
    return data.qdd;
  }
  const int tip = CheckFd(model, q, qd, tau, loads);
  detail::Aba(model, data, q, qd, tau, loads.gravity, loads.f_tip, tip);
  return data.qdd;
}

const VectorXd& ForwardDynamics(const Model& model, Data& data, VecIn q, VecIn qd, VecIn tau) {
  return ForwardDynamics(model, data, q, qd, tau, Loads::Of(model));
}

}  // namespace chaindyn
