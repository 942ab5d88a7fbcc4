// chaindyn/core/joint_coupling.hpp — joints that follow other joints (URDF <mimic>): the map
// from the independent coordinates q (n x 1) to the joint values of the full tree (N x 1).
//
//   q_full = G q + o,   qd_full = G qd,   qdd_full = G qdd                          (C.1)
//
// Full joint k follows exactly one independent coordinate a = independent_of(k) with the
// multiplier m_k and the offset o_k, so G (N x n) has one non-zero entry per row:
//   G_{k,a} = m_k,  o_k.
// An independent joint follows itself (m = 1, o = 0); a mimic joint K of J (q_K = m q_J + o)
// with J itself a mimic of L is resolved to L: q_K = m (m_J q_L + o_J) + o. The constrained
// dynamics on q (core/coupled_dynamics.hpp) project the full tree's with G^T (the joints are
// ideal constraints: the virtual work of tau_full over qd_full = G qd is (G^T tau_full)^T qd).
//
// A JointCoupling is built once with the Model and then shared read-only, like the Model.
// With no mimics it is the identity (n = N, G = 1, o = 0) and the coupled algorithms call the
// full ones directly.
#pragma once

#include <string>
#include <vector>

#include "core/model.hpp"

namespace chaindyn {

// One URDF <mimic>: full joint `joint` follows full joint `leader`: q_joint = m q_leader + o.
struct MimicSpec {
  int joint = -1;         // index into model.joints
  int leader = -1;        // index into model.joints
  double multiplier = 1;  // m (dimensionless, or m/rad for a prismatic joint following a revolute one)
  double offset = 0;      // o (rad | m)
};

class JointCoupling {
 public:
  // The identity on a model of `full_dof` joints (and the empty coupling of 0 joints).
  explicit JointCoupling(int full_dof = 0);
  // Resolves the mimics of `model` (chains to their independent joint). Throws InvalidArgument
  // whose argument() is the name of the joint at fault: a joint named twice, a leader or
  // follower out of range, a joint following itself, a cycle (J follows K follows J), a
  // non-finite multiplier or offset.
  JointCoupling(const Model& model, const std::vector<MimicSpec>& mimics);

  int dof() const { return static_cast<int>(independent_.size()); }   // n
  int full_dof() const { return static_cast<int>(index_.size()); }    // N
  bool identity() const { return identity_; }

  // Full joint index of independent coordinate a (n entries, increasing).
  const std::vector<int>& independent_joints() const { return independent_; }
  // Independent coordinate a that full joint k follows, and m_k, o_k of (C.1).
  int independent_of(int k) const { return index_[k]; }
  double multiplier(int k) const { return multiplier_[k]; }
  double offset(int k) const { return offset_[k]; }
  // True if full joint k is a mimic (follows another joint).
  bool is_mimic(int k) const { return independent_[index_[k]] != k; }

  // q_full = G q + o (N x 1). q: (n x 1). Unchecked sizes; no allocation.
  void ToFull(VecIn q, Eigen::Ref<VectorXd> q_full) const;
  // qd_full = G qd (also accelerations). qd: (n x 1).
  void VelocityToFull(VecIn qd, Eigen::Ref<VectorXd> qd_full) const;
  // tau = G^T tau_full (n x 1): tau_a = sum over k with independent_of(k) = a of m_k tau_full_k.
  void ProjectForces(VecIn tau_full, Eigen::Ref<VectorXd> tau) const;
  // M = G^T M_full G (n x n): M_ab = sum_{k -> a} sum_{l -> b} m_k m_l M_full_kl.
  void ProjectMatrix(MatIn M_full, Eigen::Ref<MatrixXd> M) const;
  // J = J_full G (6 x n): column a = sum_{k -> a} m_k J_full column k.
  void ProjectColumns(const Matrix6Xd& J_full, Eigen::Ref<Matrix6Xd> J) const;
  // q from q_full: the independent joints' entries (the inverse of ToFull on its image).
  void ToIndependent(VecIn q_full, Eigen::Ref<VectorXd> q) const;

  // G as a dense (N x n) matrix and o (N x 1): for tests and diagnostics (allocates).
  MatrixXd Matrix() const;
  VectorXd Offset() const;

 private:
  std::vector<int> index_;          // N: independent coordinate of each full joint
  std::vector<double> multiplier_;  // N
  std::vector<double> offset_;      // N
  std::vector<int> independent_;    // n: full joint of each independent coordinate
  bool identity_ = true;
};

}  // namespace chaindyn
