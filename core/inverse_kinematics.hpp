// chaindyn/core/inverse_kinematics.hpp — numerical inverse kinematics by Newton-Raphson
// (Modern Robotics 6.2, "Numerical Inverse Kinematics").
//
// Body form (book 6.2.2, IKinBody): with T_sb(theta) the current pose and T_sd the target,
//   [V_b] = log(T_sb^-1(theta^i) T_sd)                        (the error twist, in {b})
//   theta^{i+1} = theta^i + J_b^+(theta^i) V_b
// until ||omega_b|| <= eomg and ||v_b|| <= ev, or the iteration cap.
// Space form (IKinSpace): V_s = [Ad_{T_sb}] V_b, theta^{i+1} = theta^i + J_s^+ V_s, and the test
// is on ||omega_s|| <= eomg and ||v_s|| <= ev (the book's code library).
// J^+ is the Moore-Penrose pseudo-inverse (6.2.1), computed from the SVD J = U S W^T as
// W S^+ U^T; singular values below 1e-15 of the largest count as zero (numpy's pinv default).
// Damped least squares (an option on a Model, not in the book): the step
//   dtheta = J^T (J J^T + lambda^2 I)^-1 V = W diag(s_k / (s_k^2 + lambda^2)) U^T V,
// which stays bounded near singularities; lambda = 0 gives the pseudo-inverse step.
// Units: theta (rad | m), eomg (rad), ev (m), lambda (same units as the singular values of J).
#pragma once

#include "core/coupled_dynamics.hpp"
#include "core/data.hpp"
#include "core/jacobian.hpp"

namespace chaindyn {

// Book 6.2.2 (IKinBody). Blist: 6 x n screw axes in the end-effector frame, M: home pose,
// T: target pose (4 x 4). thetalist: in the initial guess (n x 1), out the result. Returns
// true if ||omega_b|| <= eomg and ||v_b|| <= ev was reached within max_iterations updates.
// Throws InvalidArgument("thetalist" | "T" | "eomg" | "ev" | "max_iterations").
bool IKinBody(const Matrix6Xd& Blist, const Matrix4d& M, const Matrix4d& T, VectorXd& thetalist, double eomg,
              double ev, int max_iterations = 20);
// Book 6.2.2 (IKinSpace). Slist: 6 x n screw axes in the space frame.
bool IKinSpace(const Matrix6Xd& Slist, const Matrix4d& M, const Matrix4d& T, VectorXd& thetalist, double eomg,
               double ev, int max_iterations = 20);

struct IKOptions {
  double eomg = 1e-6;          // tolerance on the angular error ||omega|| (rad), >= 0
  double ev = 1e-6;            // tolerance on the linear error ||v|| (m), >= 0
  int max_iterations = 100;    // cap on the number of Newton updates, >= 0
  JacobianKind kind = JacobianKind::kBody;  // iterate with V_b, J_b (IKinBody) or V_s, J_s (IKinSpace)
  double damping = 0;          // lambda >= 0 of the damped least-squares step; 0 = pure Newton (J^+)
  bool clamp_to_limits = false;  // clamp q to [lower, upper] of each joint after every update
  // Floating models only: false keeps the root where q0 puts it (the Newton step uses the joint
  // columns of J); true moves it too (J 6 x nv, q <- q (+) J^+ V on the configuration group).
  // true on a fixed model throws InvalidArgument("move_base").
  bool move_base = false;
};

struct IKResult {
  VectorXd q;                  // final configuration (nq x 1: n, or n + 7 when floating)
  bool success = false;        // tolerances met
  int iterations = 0;          // Newton updates performed
  double error_omega = 0;      // ||omega|| of the final error twist (rad), in the frame of `kind`
  double error_v = 0;          // ||v|| of the final error twist (m)
};

// Newton-Raphson IK of frame `frame` (index into model.frames) to the pose T_target = T_{0,f}
// (4 x 4, a rigid transform within 1e-6), from q0 (n x 1). Uses data.T, data.oMi, data.J.
// An unreachable target ends with success = false after max_iterations updates.
// Throws InvalidArgument naming "frame", "q0", "T_target", "eomg", "ev", "max_iterations", "damping".
// Floating models: q0 has nq entries (core/floating_base.hpp), T_target = T_{s,f} in {s}.
IKResult InverseKinematics(const Model& model, Data& data, int frame, const Matrix4d& T_target, VecIn q0,
                           const IKOptions& options = {});

// The same for a robot with mimic joints (core/joint_coupling.hpp), over its independent
// coordinates q (n = coupling.dof()): the pose T_{0,f}(G q + o) and the Newton step with the
// coupled Jacobian J = J_full(G q + o) G (6 x n; core/coupled_dynamics.hpp (C.5)), so
//   q <- q + (J_full G)^+ V.
// The mimic joints move with their leaders; clamp_to_limits clamps each coordinate to the range
// where every joint it drives is inside its own limits (CoordinateJoints). Uses data.full and
// data.q_full, data.J. With the identity coupling this is InverseKinematics(model, data.full, ...).
IKResult InverseKinematics(const Model& model, const JointCoupling& coupling, CoupledData& data, int frame,
                           const Matrix4d& T_target, VecIn q0, const IKOptions& options = {});

}  // namespace chaindyn
