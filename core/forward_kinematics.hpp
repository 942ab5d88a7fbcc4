// chaindyn/core/forward_kinematics.hpp — product-of-exponentials forward kinematics
// (Modern Robotics ch. 4).
//
// On a Model (tree): T_{0,i}(q) = T_{0,lambda(i)}(q) M_{lambda(i),i} exp([A_i] q_i), base to tip.
// The book's chain forms FKinSpace / FKinBody are here too, for reference and tests.
// Floating base (q: nq): poses in {s}, T_{s,i} = T_sb T_{b,i}; data.oMb = T_sb; frames on the
// root link (body -1) move with it: T_{s,f} = T_sb placement.
#pragma once

#include "core/data.hpp"

namespace chaindyn {

// Fills data.T (T_{lambda(i),i}) and data.oMi (T_{0,i}) for every body. q: (n x 1).
void ForwardKinematics(const Model& model, Data& data, VecIn q);
// ForwardKinematics, then data.oMf for every frame.
void FramesForwardKinematics(const Model& model, Data& data, VecIn q);
// Pose T_{0,f}(q) of one frame in the base frame (4 x 4). Runs ForwardKinematics.
Matrix4d FramePose(const Model& model, Data& data, VecIn q, int frame);

// Book 4.1.1: T(theta) = e^[S1]th1 ... e^[Sn]thn M. M: home pose (4x4), Slist: 6 x n.
Matrix4d FKinSpace(const Matrix4d& M, const Matrix6Xd& Slist, VecIn thetalist);
// Book 4.1.3: T(theta) = M e^[B1]th1 ... e^[Bn]thn. Blist: 6 x n in the end-effector frame.
Matrix4d FKinBody(const Matrix4d& M, const Matrix6Xd& Blist, VecIn thetalist);

// Unchecked forward pass used inside the algorithms: data.T[i] only.
namespace detail {
inline void JointTransforms(const Model& model, Data& data, VecIn q) {
  for (int i = 0; i < model.dof(); ++i) data.T[i] = JointPlacement(model.M[i], model.joints[i], q[i]);
}
}  // namespace detail

}  // namespace chaindyn
