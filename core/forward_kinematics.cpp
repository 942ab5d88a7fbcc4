#include "core/forward_kinematics.hpp"

#include "core/checks.hpp"
#include "core/floating_base.hpp"
#include "core/rigid_body_motions.hpp"

namespace chaindyn {

void ForwardKinematics(const Model& model, Data& data, VecIn q) {
  if (model.floating) {
    CheckConfiguration(model, q, "q");
    // T_{s,i} = T_{s,lambda(i)} T_{lambda(i),i}, from T_sb
    const SE3& Tsb = data.oMb = BasePose(q);
    const auto qj = q.tail(model.dof());
    for (int i = 0; i < model.dof(); ++i) {
      data.T[i] = JointPlacement(model.M[i], model.joints[i], qj[i]);
      const int p = model.parent[i];
      data.oMi[i] = (p < 0 ? Tsb : data.oMi[p]) * data.T[i];
    }
    return;
  }
  CheckJointVector("q", q, model.dof());
  // T_{0,i} = T_{0,lambda(i)} T_{lambda(i),i}, base to tip
  for (int i = 0; i < model.dof(); ++i) {
    data.T[i] = JointPlacement(model.M[i], model.joints[i], q[i]);
    const int p = model.parent[i];
    data.oMi[i] = p < 0 ? data.T[i] : data.oMi[p] * data.T[i];
  }
}

void FramesForwardKinematics(const Model& model, Data& data, VecIn q) {
  ForwardKinematics(model, data, q);
  for (size_t k = 0; k < model.frames.size(); ++k) {
    const Frame& f = model.frames[k];
    data.oMf[k] = f.body >= 0 ? data.oMi[f.body] * f.placement
                              : (model.floating ? data.oMb * f.placement : f.placement);
  }
}

Matrix4d FramePose(const Model& model, Data& data, VecIn q, int frame) {
  CheckFrameIndex("frame", model, frame);
  ForwardKinematics(model, data, q);
  const Frame& f = model.frames[frame];
  if (f.body < 0) return (model.floating ? data.oMb * f.placement : f.placement).matrix();
  return (data.oMi[f.body] * f.placement).matrix();
}

namespace {
void CheckChain(const Matrix6Xd& list, VecIn thetalist, const char* list_name) {
  if (thetalist.size() != list.cols())
    throw InvalidArgument("thetalist", "thetalist has " + std::to_string(thetalist.size()) + " entries, " +
                                           list_name + " has " + std::to_string(list.cols()) + " columns");
  if (!thetalist.allFinite()) throw InvalidArgument("thetalist", "thetalist is not finite");
}
}  // namespace

Matrix4d FKinSpace(const Matrix4d& M, const Matrix6Xd& Slist, VecIn thetalist) {
  CheckChain(Slist, thetalist, "Slist");
  Matrix4d T = M;
  for (int i = static_cast<int>(thetalist.size()) - 1; i >= 0; --i)
    T = MatrixExp6(VecTose3(Slist.col(i) * thetalist[i])) * T;
  return T;
}

Matrix4d FKinBody(const Matrix4d& M, const Matrix6Xd& Blist, VecIn thetalist) {
  CheckChain(Blist, thetalist, "Blist");
  Matrix4d T = M;
  for (int i = 0; i < thetalist.size(); ++i) T = T * MatrixExp6(VecTose3(Blist.col(i) * thetalist[i]));
  return T;
}

}  // namespace chaindyn
