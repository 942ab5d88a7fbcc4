#include "core/joint_coupling.hpp"

#include <cmath>

namespace chaindyn {

JointCoupling::JointCoupling(int full_dof)
    : index_(full_dof), multiplier_(full_dof, 1.0), offset_(full_dof, 0.0), independent_(full_dof) {
  for (int k = 0; k < full_dof; ++k) index_[k] = independent_[k] = k;
}

namespace {

std::string JointName(const Model& model, int k) {
  return k >= 0 && k < model.dof() ? model.joints[k].name : "#" + std::to_string(k);
}

}  // namespace

JointCoupling::JointCoupling(const Model& model, const std::vector<MimicSpec>& mimics) : JointCoupling(model.dof()) {
  const int N = model.dof();
  // leader[k]: the joint k follows directly (-1: independent), with its m and o.
  std::vector<int> leader(N, -1);
  std::vector<double> m(N, 1.0), o(N, 0.0);
  for (const MimicSpec& s : mimics) {
    const std::string name = JointName(model, s.joint);
    if (s.joint < 0 || s.joint >= N) throw InvalidArgument(name, "mimic: joint index " + name + " is out of range");
    if (s.leader < 0 || s.leader >= N)
      throw InvalidArgument(name, "joint '" + name + "' mimics a joint that is not a moving joint of the model");
    if (s.leader == s.joint) throw InvalidArgument(name, "joint '" + name + "' mimics itself");
    if (leader[s.joint] >= 0) throw InvalidArgument(name, "joint '" + name + "' has two <mimic> elements");
    if (!std::isfinite(s.multiplier) || !std::isfinite(s.offset))
      throw InvalidArgument(name, "joint '" + name + "': mimic multiplier and offset must be finite");
    leader[s.joint] = s.leader;
    m[s.joint] = s.multiplier;
    o[s.joint] = s.offset;
  }
  // Resolve each chain k -> leader -> ... -> root r (an independent joint):
  //   q_k = m_k q_l + o_k,  q_l = M_l q_r + O_l   =>   q_k = (m_k M_l) q_r + (m_k O_l + o_k).
  // A chain longer than N joints revisits one: a cycle.
  std::vector<int> root(N, -1);
  std::vector<double> Mk(N, 1.0), Ok(N, 0.0);
  for (int k = 0; k < N; ++k) {
    int r = k;
    double mk = 1.0, ok = 0.0;
    for (int steps = 0; leader[r] >= 0; ++steps) {
      // After N steps r lies on the cycle: name it and the joint it follows.
      if (steps > N)
        throw InvalidArgument(model.joints[r].name, "joint '" + model.joints[r].name +
                                                         "': its <mimic> chain is a cycle (it follows itself through '" +
                                                         model.joints[leader[r]].name + "')");
      // q_r = m_r q_leader + o_r, so q_k = mk (m_r q_leader + o_r) + ok.
      ok += mk * o[r];
      mk *= m[r];
      r = leader[r];
    }
    root[k] = r;
    Mk[k] = mk;
    Ok[k] = ok;
  }
  independent_.clear();
  std::vector<int> coordinate(N, -1);
  for (int k = 0; k < N; ++k)
    if (leader[k] < 0) {
      coordinate[k] = static_cast<int>(independent_.size());
      independent_.push_back(k);
    }
  for (int k = 0; k < N; ++k) {
    index_[k] = coordinate[root[k]];
    multiplier_[k] = Mk[k];
    offset_[k] = Ok[k];
  }
  identity_ = static_cast<int>(independent_.size()) == N;
}

void JointCoupling::ToFull(VecIn q, Eigen::Ref<VectorXd> q_full) const {
  for (int k = 0; k < full_dof(); ++k) q_full[k] = multiplier_[k] * q[index_[k]] + offset_[k];
}

void JointCoupling::VelocityToFull(VecIn qd, Eigen::Ref<VectorXd> qd_full) const {
  for (int k = 0; k < full_dof(); ++k) qd_full[k] = multiplier_[k] * qd[index_[k]];
}

void JointCoupling::ProjectForces(VecIn tau_full, Eigen::Ref<VectorXd> tau) const {
  tau.setZero();
  for (int k = 0; k < full_dof(); ++k) tau[index_[k]] += multiplier_[k] * tau_full[k];
}

void JointCoupling::ProjectMatrix(MatIn M_full, Eigen::Ref<MatrixXd> M) const {
  M.setZero();
  for (int k = 0; k < full_dof(); ++k)
    for (int l = 0; l < full_dof(); ++l) M(index_[k], index_[l]) += multiplier_[k] * multiplier_[l] * M_full(k, l);
}

void JointCoupling::ProjectColumns(const Matrix6Xd& J_full, Eigen::Ref<Matrix6Xd> J) const {
  J.setZero();
  for (int k = 0; k < full_dof(); ++k) J.col(index_[k]) += multiplier_[k] * J_full.col(k);
}

void JointCoupling::ToIndependent(VecIn q_full, Eigen::Ref<VectorXd> q) const {
  for (int a = 0; a < dof(); ++a) q[a] = q_full[independent_[a]];
}

MatrixXd JointCoupling::Matrix() const {
  MatrixXd G = MatrixXd::Zero(full_dof(), dof());
  for (int k = 0; k < full_dof(); ++k) G(k, index_[k]) = multiplier_[k];
  return G;
}

VectorXd JointCoupling::Offset() const {
  VectorXd o(full_dof());
  for (int k = 0; k < full_dof(); ++k) o[k] = offset_[k];
  return o;
}

}  // namespace chaindyn
