#include "core/jacobian.hpp"

#include "core/checks.hpp"
#include "core/floating_base.hpp"
#include "core/forward_kinematics.hpp"
#include "core/rigid_body_motions.hpp"

namespace chaindyn {

JacobianKind ParseJacobianKind(const std::string& name) {
  if (name == "space") return JacobianKind::kSpace;
  if (name == "body") return JacobianKind::kBody;
  throw InvalidArgument("kind", "kind must be \"space\" or \"body\", got \"" + name + "\"");
}

const char* JacobianKindName(JacobianKind kind) { return kind == JacobianKind::kSpace ? "space" : "body"; }

namespace {
void CheckList(const Matrix6Xd& list, VecIn thetalist, const char* list_name) {
  if (thetalist.size() != list.cols())
    throw InvalidArgument("thetalist", "thetalist has " + std::to_string(thetalist.size()) + " entries, " +
                                           list_name + " has " + std::to_string(list.cols()) + " columns");
  if (!thetalist.allFinite()) throw InvalidArgument("thetalist", "thetalist is not finite");
  if (!list.allFinite()) throw InvalidArgument(list_name, std::string(list_name) + " is not finite");
}
}  // namespace

Matrix6Xd JacobianSpace(const Matrix6Xd& Slist, VecIn thetalist) {
  CheckList(Slist, thetalist, "Slist");
  const Eigen::Index n = Slist.cols();
  Matrix6Xd Js = Slist;
  // J_si = [Ad_T] S_i with T = e^[S_1]th_1 ... e^[S_{i-1}]th_{i-1}   (5.11)
  Matrix4d T = Matrix4d::Identity();
  for (Eigen::Index i = 1; i < n; ++i) {
    T = T * MatrixExp6(VecTose3(Slist.col(i - 1) * thetalist[i - 1]));
    Js.col(i) = Adjoint(T) * Slist.col(i);
  }
  return Js;
}

Matrix6Xd JacobianBody(const Matrix6Xd& Blist, VecIn thetalist) {
  CheckList(Blist, thetalist, "Blist");
  const Eigen::Index n = Blist.cols();
  Matrix6Xd Jb = Blist;
  // J_bi = [Ad_T] B_i with T = e^-[B_n]th_n ... e^-[B_{i+1}]th_{i+1}   (5.18)
  Matrix4d T = Matrix4d::Identity();
  for (Eigen::Index i = n - 2; i >= 0; --i) {
    T = T * MatrixExp6(VecTose3(Blist.col(i + 1) * -thetalist[i + 1]));
    Jb.col(i) = Adjoint(T) * Blist.col(i);
  }
  return Jb;
}

namespace detail {

SE3 FrameJacobianFromKinematics(const Model& model, Data& data, int frame, JacobianKind kind) {
  const Frame& f = model.frames[frame];
  if (model.floating) {
    // J = [Ad_{T_sb}] [I_6, S_i in {b}] (space) or [Ad_{T_fs}] of it (body); data.oMi in {s}
    data.J.setZero();
    const SE3 sMf = f.body < 0 ? data.oMb * f.placement : data.oMi[f.body] * f.placement;
    // root columns: [Ad_{T_sb}] e_k (space), [Ad_{T_fb}] e_k = [Ad_{T_bf}^-1] e_k (body)
    const SE3 bMf = data.oMb.inverse() * sMf;
    for (int k = 0; k < 6; ++k) {
      const Vector6d e = Vector6d::Unit(k);
      data.J.col(k) = kind == JacobianKind::kSpace ? data.oMb.Ad(e) : bMf.AdInv(e);
    }
    for (int i = f.body; i >= 0; i = model.parent[i]) {
      const Vector6d Si = data.oMi[i].Ad(model.joints[i].A);
      data.J.col(kBaseNv + i) = kind == JacobianKind::kSpace ? Si : sMf.AdInv(Si);
    }
    return sMf;
  }
  data.J.setZero();
  // T_{0,f} = T_{0,b} T_{b,f}
  const SE3 oMf = f.body < 0 ? f.placement : data.oMi[f.body] * f.placement;
  // Walk from the frame's body to the base: only those joints move {f}.
  for (int i = f.body; i >= 0; i = model.parent[i]) {
    // space column: S_i = [Ad_{T_{0,i}}] A_i
    const Vector6d Si = data.oMi[i].Ad(model.joints[i].A);
    // body column: [Ad_{T_{f,0}}] S_i = [Ad_{T_{0,f}^-1}] S_i
    data.J.col(i) = kind == JacobianKind::kSpace ? Si : oMf.AdInv(Si);
  }
  return oMf;
}

}  // namespace detail

const Matrix6Xd& FrameJacobian(const Model& model, Data& data, VecIn q, int frame, JacobianKind kind) {
  CheckFrameIndex("frame", model, frame);
  ForwardKinematics(model, data, q);  // checks q
  detail::FrameJacobianFromKinematics(model, data, frame, kind);
  return data.J;
}

}  // namespace chaindyn
