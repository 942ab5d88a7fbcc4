#include "core/forward_dynamics.hpp"

#include <string>

#include "core/checks.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/mass_matrix.hpp"

namespace chaindyn {

namespace {

// A_i^T v, exploiting A = (s e_k, 0) for a revolute joint about a coordinate axis.
inline double AxisDot(const Joint& j, const Vector6d& v) {
  switch (j.kind) {
    case JointMotionKind::kRotationX:
    case JointMotionKind::kRotationY:
    case JointMotionKind::kRotationZ:
      return (j.sign * j.scale) * v[static_cast<int>(j.kind)];
    default:
      return j.A.dot(v);
  }
}

// I A_i (6 x 1), likewise: a scaled column of I for A = (s e_k, 0).
inline Vector6d AxisMul(const Joint& j, const Matrix6d& I) {
  switch (j.kind) {
    case JointMotionKind::kRotationX:
    case JointMotionKind::kRotationY:
    case JointMotionKind::kRotationZ:
      return (j.sign * j.scale) * I.col(static_cast<int>(j.kind));
    default:
      return I * j.A;
  }
}

// G (6 x 6) = [I_o [h]; [h]^T m 1] from the ten parameters.
inline void SetInertiaMatrix(const BodyInertia& G, Matrix6d& out) {
  out.topLeftCorner<3, 3>() = G.Io;
  Matrix3d H;
  H << 0, -G.h.z(), G.h.y(), G.h.z(), 0, -G.h.x(), -G.h.y(), G.h.x(), 0;
  out.topRightCorner<3, 3>() = H;
  out.bottomLeftCorner<3, 3>() = H.transpose();
  out.bottomRightCorner<3, 3>() = G.m * Matrix3d::Identity();
}

// IA_p += X^T Ia X with X = [Ad_{T_{i,p}}] and T_{p,i} = (R, p); Ia symmetric, blocks
// Ia = [A B; B^T C]. With A1 = R A R^T, B1 = R B R^T, C1 = R C R^T:
//   X^T Ia X = [A1 + K + K^T - [p] C1 [p]    B1 + [p] C1]     K = [p] B1^T
//              [(B1 + [p] C1)^T              C1         ]
// (X^T = [1 [p]; 0 1] diag(R, R): rotate, then shift the reference point.)
inline void AddCongruence(const SE3& T, const Matrix6d& Ia, Matrix6d& IAp) {
  const Matrix3d& R = T.R;
  const Vector3d& p = T.p;
  Matrix3d RA, A1, B1, C1;
  RA.noalias() = R * Ia.topLeftCorner<3, 3>();
  A1.noalias() = RA * R.transpose();
  RA.noalias() = R * Ia.topRightCorner<3, 3>();
  B1.noalias() = RA * R.transpose();
  RA.noalias() = R * Ia.bottomRightCorner<3, 3>();
  C1.noalias() = RA * R.transpose();
  Matrix3d PC, K, PCP;
  for (int j = 0; j < 3; ++j) {
    PC.col(j) = p.cross(C1.col(j));                          // [p] C1
    K.col(j) = p.cross(B1.row(j).transpose());               // [p] B1^T
  }
  // [p] C1 [p] = -[p] ([p] C1)^T   (C1 symmetric)
  for (int j = 0; j < 3; ++j) PCP.col(j) = -p.cross(PC.row(j).transpose());
  const Matrix3d E = B1 + PC;
  IAp.topLeftCorner<3, 3>() += A1 + K + K.transpose() - PCP;
  IAp.topRightCorner<3, 3>() += E;
  IAp.bottomLeftCorner<3, 3>() += E.transpose();
  IAp.bottomRightCorner<3, 3>() += C1;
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

  // ---- pass 1, base to tip: T_i, V_i, c_i, IA_i = G_i, pA_i = -[ad_{V_i}]^T G_i V_i ------------
  for (int i = 0; i < n; ++i) {
    const Joint& joint = model.joints[i];
    const int p = model.parent[i];
    // T_{lambda(i),i} = M_{lambda(i),i} exp([A_i] q_i)
    const SE3& Ti = data.T[i] = model.M[i] * JointMotion(joint, q[i]);
    // V_i = [Ad_{T_{i,lambda(i)}}] V_lambda(i) + A_i qd_i
    const Vector6d vJ = joint.A * qd[i];
    Vector6d& Vi = data.V[i];
    if (p < 0) {
      Vi = vJ;
      data.c[i].setZero();  // [ad_{V_i}] A_i qd_i = [ad_vJ] vJ = 0
    } else {
      Vi = Ti.AdInv(data.V[p]) + vJ;
      // c_i = [ad_{V_i}] A_i qd_i
      data.c[i] = ad(Vi, vJ);
    }
    const BodyInertia& Gi = model.G[i];
    SetInertiaMatrix(Gi, data.IA[i]);
    // pA_i = -[ad_{V_i}]^T G_i V_i
    data.pA[i] = -adT(Vi, Gi * Vi);
  }
  // F_tip enters like an applied wrench the body must supply: pA_b += [Ad_{T_{n+1,b}}]^T F_tip
  const Frame& tip = model.frames[tip_frame];
  if (tip.body >= 0) data.pA[tip.body] += tip.placement.AdInvT(f_tip);

  // ---- pass 2, tip to base: articulated inertias and bias wrenches ---------------------------
  for (int i = n - 1; i >= 0; --i) {
    const Joint& joint = model.joints[i];
    const Matrix6d& IAi = data.IA[i];
    // U_i = IA_i A_i,  D_i = A_i^T U_i,  u_i = tau_i - A_i^T pA_i
    const Vector6d& Ui = data.U[i] = AxisMul(joint, IAi);
    const double Di = data.D[i] = AxisDot(joint, Ui);
    const double scale = IAi.diagonal().sum();
    if (!(Di > 1e-12 * scale)) ThrowSingular(model, i, Di);
    const double ui = data.u[i] = tau[i] - AxisDot(joint, data.pA[i]);
    const int p = model.parent[i];
    if (p < 0) continue;
    // Ia_i = IA_i - U_i U_i^T / D_i
    Matrix6d Ia = IAi;
    Ia.noalias() -= (Ui / Di) * Ui.transpose();
    // pa_i = pA_i + Ia_i c_i + U_i u_i / D_i
    Vector6d pa = data.pA[i] + (ui / Di) * Ui;
    pa.noalias() += Ia * data.c[i];
    // IA_p += [Ad_{T_{i,p}}]^T Ia_i [Ad_{T_{i,p}}],  pA_p += [Ad_{T_{i,p}}]^T pa_i
    AddCongruence(data.T[i], Ia, data.IA[p]);
    data.pA[p] += data.T[i].AdInvT(pa);
  }

  // ---- pass 3, base to tip: accelerations (Vdot_0 = (0, -g)) ----------------------------------
  Vector6d Vd0;
  Vd0 << Vector3d::Zero(), -gravity;
  for (int i = 0; i < n; ++i) {
    const int p = model.parent[i];
    // a'_i = [Ad_{T_{i,lambda(i)}}] Vdot_lambda(i) + c_i
    const Vector6d a = data.T[i].AdInv(p < 0 ? Vd0 : data.Vd[p]) + data.c[i];
    // qdd_i = (u_i - U_i^T a'_i) / D_i
    const double qddi = data.qdd[i] = (data.u[i] - data.U[i].dot(a)) / data.D[i];
    // Vdot_i = a'_i + A_i qdd_i
    data.Vd[i] = a + model.joints[i].A * qddi;
  }
}

}  // namespace detail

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
  const int tip = CheckFd(model, q, qd, tau, loads);
  detail::Aba(model, data, q, qd, tau, loads.gravity, loads.f_tip, tip);
  return data.qdd;
}

const VectorXd& ForwardDynamics(const Model& model, Data& data, VecIn q, VecIn qd, VecIn tau) {
  return ForwardDynamics(model, data, q, qd, tau, Loads::Of(model));
}

}  // namespace chaindyn
