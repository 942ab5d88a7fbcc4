#include "core/inverse_kinematics.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/checks.hpp"
#include "core/floating_base.hpp"
#include "core/coupled_dynamics.hpp"
#include "core/forward_kinematics.hpp"
#include "core/rigid_body_motions.hpp"

namespace chaindyn {

namespace {

constexpr double kPinvCutoff = 1e-15;  // relative to the largest singular value (numpy's pinv rcond)

void CheckTarget(const char* argument, const Matrix4d& T) {
  if (!T.allFinite()) throw InvalidArgument(argument, std::string(argument) + " is not finite");
  const double d = DistanceToSE3(T);
  if (!(d < 1e-6))
    throw InvalidArgument(argument, std::string(argument) +
                                        " is not a rigid transform (rotation not orthonormal or bottom row not "
                                        "[0 0 0 1]; distance " + std::to_string(d) + ")");
}

void CheckTolerances(double eomg, double ev, int max_iterations) {
  if (!(eomg >= 0) || !std::isfinite(eomg)) throw InvalidArgument("eomg", "eomg must be finite and >= 0");
  if (!(ev >= 0) || !std::isfinite(ev)) throw InvalidArgument("ev", "ev must be finite and >= 0");
  if (max_iterations < 0) throw InvalidArgument("max_iterations", "max_iterations must be >= 0");
}

// dtheta = W diag(g(s_k)) U^T V for J = U S W^T with g(s) = s / (s^2 + lambda^2) (g = 1/s when
// lambda = 0, and 0 below the pseudo-inverse cutoff). dtheta must be sized n.
template <typename Svd>
void SvdStep(const Svd& svd, const Vector6d& V, double lambda, Eigen::Ref<VectorXd> dtheta) {
  const auto& s = svd.singularValues();
  const auto& U = svd.matrixU();
  const auto& W = svd.matrixV();
  dtheta.setZero();
  if (s.size() == 0) return;
  const double cutoff = kPinvCutoff * s[0];
  for (Eigen::Index k = 0; k < s.size(); ++k) {
    if (lambda == 0 && !(s[k] > cutoff)) continue;
    const double gk = lambda == 0 ? 1.0 / s[k] : s[k] / (s[k] * s[k] + lambda * lambda);
    dtheta += W.col(k) * (gk * U.col(k).dot(V));
  }
}

// The book's loop, shared by IKinBody and IKinSpace. `error` computes the error twist at theta,
// `jacobian` the matching Jacobian.
template <typename ErrorFn, typename JacobianFn>
bool NewtonLoop(VectorXd& thetalist, double eomg, double ev, int max_iterations, ErrorFn error,
                JacobianFn jacobian) {
  Vector6d V = error(thetalist);
  bool err = V.head<3>().norm() > eomg || V.tail<3>().norm() > ev;
  Eigen::JacobiSVD<MatrixXd> svd;
  VectorXd dtheta(thetalist.size());
  for (int i = 0; err && i < max_iterations; ++i) {
    // theta^{i+1} = theta^i + J^+(theta^i) V
    svd.compute(jacobian(thetalist), Eigen::ComputeThinU | Eigen::ComputeThinV);
    SvdStep(svd, V, 0.0, dtheta);
    thetalist += dtheta;
    V = error(thetalist);
    err = V.head<3>().norm() > eomg || V.tail<3>().norm() > ev;
  }
  return !err;
}

void CheckList(const Matrix6Xd& list, const VectorXd& thetalist, const char* list_name) {
  if (thetalist.size() != list.cols())
    throw InvalidArgument("thetalist", "thetalist has " + std::to_string(thetalist.size()) + " entries, " +
                                           list_name + " has " + std::to_string(list.cols()) + " columns");
  if (!thetalist.allFinite()) throw InvalidArgument("thetalist", "thetalist is not finite");
}

}  // namespace

bool IKinBody(const Matrix6Xd& Blist, const Matrix4d& M, const Matrix4d& T, VectorXd& thetalist, double eomg,
              double ev, int max_iterations) {
  CheckList(Blist, thetalist, "Blist");
  CheckTarget("M", M);
  CheckTarget("T", T);
  CheckTolerances(eomg, ev, max_iterations);
  return NewtonLoop(
      thetalist, eomg, ev, max_iterations,
      // [V_b] = log(T_sb^-1 T_sd)
      [&](const VectorXd& th) -> Vector6d { return se3ToVec(MatrixLog6(TransInv(FKinBody(M, Blist, th)) * T)); },
      [&](const VectorXd& th) { return JacobianBody(Blist, th); });
}

bool IKinSpace(const Matrix6Xd& Slist, const Matrix4d& M, const Matrix4d& T, VectorXd& thetalist, double eomg,
               double ev, int max_iterations) {
  CheckList(Slist, thetalist, "Slist");
  CheckTarget("M", M);
  CheckTarget("T", T);
  CheckTolerances(eomg, ev, max_iterations);
  return NewtonLoop(
      thetalist, eomg, ev, max_iterations,
      // V_s = [Ad_{T_sb}] log(T_sb^-1 T_sd)
      [&](const VectorXd& th) -> Vector6d {
        const Matrix4d Tsb = FKinSpace(M, Slist, th);
        return Adjoint(Tsb) * se3ToVec(MatrixLog6(TransInv(Tsb) * T));
      },
      [&](const VectorXd& th) { return JacobianSpace(Slist, th); });
}

namespace {

// What the Newton iteration moves: the model's joints, or the independent coordinates of a
// joint coupling (core/joint_coupling.hpp): FK at q_full = G q + o and J = J_full G.
struct IkChain {
  const Model& model;
  Data& data;                       // the model's workspace (coupled: cd->full)
  const JointCoupling* coupling;    // nullptr: no coupling
  CoupledData* cd;                  // nullptr: no coupling
  std::vector<Joint> joints;        // the coordinates' limits (CoordinateJoints)

  int dof() const { return static_cast<int>(joints.size()); }
  // Leaves data.oMi at q (the full tree's at q_full).
  void Kinematics(const VectorXd& q) {
    if (!coupling) return ForwardKinematics(model, data, q);
    coupling->ToFull(q, cd->q_full);
    ForwardKinematics(model, data, cd->q_full);
  }
  // J (6 x n) from the kinematics of the last Kinematics() call.
  const Matrix6Xd& Jacobian(int frame, JacobianKind kind) {
    detail::FrameJacobianFromKinematics(model, data, frame, kind);
    if (!coupling) return data.J;
    coupling->ProjectColumns(data.J, cd->J);
    return cd->J;
  }
};

IKResult Solve(IkChain& chain, int frame, const Matrix4d& T_target, VecIn q0, const IKOptions& options) {
  const Model& model = chain.model;
  Data& data = chain.data;
  const int n = chain.dof();
  CheckFrameIndex("frame", model, frame);
  const bool floating = model.floating && !chain.coupling;
  if (options.move_base && !floating)
    throw InvalidArgument("move_base", "move_base moves the root of a floating robot; this robot is fixed");
  if (floating) CheckConfiguration(model, q0, "q0");
  else CheckJointVector("q0", q0, n);
  CheckTarget("T_target", T_target);
  CheckTolerances(options.eomg, options.ev, options.max_iterations);
  if (!(options.damping >= 0) || !std::isfinite(options.damping))
    throw InvalidArgument("damping", "damping must be finite and >= 0");

  IKResult result;
  result.q = q0;
  if (floating) NormaliseBaseQuaternion(model, result.q);
  const int o = floating ? kBaseNq : 0;  // the joints' offset in q
  const auto clamp = [&](VectorXd& q) {
    if (!options.clamp_to_limits) return;
    for (int i = 0; i < n; ++i)
      q[o + i] = std::clamp(q[o + i], chain.joints[i].limits.lower, chain.joints[i].limits.upper);
  };
  clamp(result.q);
  const SE3 Td(T_target);

  // The error twist at result.q: [V_b] = log(T_{0,f}^-1 T_d); V_s = [Ad_{T_{0,f}}] V_b.
  // Leaves data.oMi at result.q for the Jacobian.
  const auto error = [&]() -> Vector6d {
    chain.Kinematics(result.q);
    const Frame& f = model.frames[frame];
    const SE3 oMf = f.body >= 0 ? data.oMi[f.body] * f.placement : (floating ? data.oMb * f.placement : f.placement);
    const Vector6d Vb = se3ToVec(MatrixLog6((oMf.inverse() * Td).matrix()));
    return options.kind == JacobianKind::kBody ? Vb : oMf.Ad(Vb);
  };

  // floating: the joint columns of J (the root held), or all nv with move_base
  const int cols = floating && options.move_base ? model.nv() : n;
  Eigen::JacobiSVD<MatrixXd> svd(6, cols, Eigen::ComputeThinU | Eigen::ComputeThinV);
  VectorXd dq(cols);
  Vector6d V = error();
  const auto converged = [&] {
    result.error_omega = V.head<3>().norm();
    result.error_v = V.tail<3>().norm();
    return result.error_omega <= options.eomg && result.error_v <= options.ev;
  };
  result.success = converged();
  while (!result.success && result.iterations < options.max_iterations) {
    // q <- q + J^+ V  (or the damped step J^T (J J^T + lambda^2 I)^-1 V), J at the current q
    const Matrix6Xd& J = chain.Jacobian(frame, options.kind);
    if (floating) svd.compute(J.rightCols(cols));
    else svd.compute(J);
    SvdStep(svd, V, options.damping, dq);
    if (!floating) result.q += dq;
    else if (options.move_base) IntegrateConfiguration(model, result.q, dq, result.q);  // q <- q (+) dq
    else result.q.tail(n) += dq;
    clamp(result.q);
    ++result.iterations;
    if (!result.q.allFinite()) break;  // cannot happen with a finite step; never loop on NaN
    V = error();
    result.success = converged();
  }
  return result;
}

}  // namespace

IKResult InverseKinematics(const Model& model, Data& data, int frame, const Matrix4d& T_target, VecIn q0,
                           const IKOptions& options) {
  IkChain chain{model, data, nullptr, nullptr, model.joints};
  return Solve(chain, frame, T_target, q0, options);
}

IKResult InverseKinematics(const Model& model, const JointCoupling& coupling, CoupledData& data, int frame,
                           const Matrix4d& T_target, VecIn q0, const IKOptions& options) {
  if (coupling.full_dof() != model.dof() || data.n != coupling.dof() || data.full.n != model.dof())
    throw InvalidArgument("coupling", "the joint coupling, the model and the workspace do not belong together");
  if (coupling.identity()) return InverseKinematics(model, data.full, frame, T_target, q0, options);
  IkChain chain{model, data.full, &coupling, &data, CoordinateJoints(model, coupling)};
  return Solve(chain, frame, T_target, q0, options);
}

}  // namespace chaindyn
