// chaindyn/core/floating_base.hpp — a free root link: its coordinates, their checks, and the
// configuration space's group operations (docs/floating-base.md).
//
// A floating model (Model::floating) has a root link {b} (body index -1) that moves freely in
// the world {s}:
//   q   = [p_x, p_y, p_z, q_w, q_x, q_y, q_z, q_1..q_n]     nq = n + 7
//         T_sb = (R_sb, p): p the root's origin in {s}, (q_w, q_x, q_y, q_z) the unit quaternion
//         of R_sb, w first; then the joints in the fixed robot's order
//   qd  = [omega_b, v_b, qd_1..qd_n]                         nv = n + 6
//         V_b = (omega_b, v_b): the root's body twist, [V_b] = T_sb^-1 Tdot_sb (book 3.3.2)
//   qdd = [Vdot_b, qdd_1..qdd_n]                             Vdot_b = d/dt of V_b's coordinates
//   tau = [m_b, f_b, tau_1..tau_n]                           the wrench on the root link in {b}
//         (what an external hand would have to apply: zero for a free robot)
// gravity is given in {s}. Every dynamics algorithm is the book's recursion with the root as
// body 0 whose twist V_b and acceleration Vdot_b are given (core/inverse_dynamics.hpp); the
// base-frame algorithms (CRBA, ABA) run in {b} with {b} taken as the inertial frame at the
// instant, where the root's spatial velocity is V_b and its spatial acceleration Vdot_b: the
// root is a 6-dof joint with motion subspace I_6.
//
// The public entry points (InverseDynamics, MassMatrix, ForwardDynamics, the bias forces,
// ForwardKinematics, FrameJacobian, InverseKinematics, the energies, Centroidal, Simulate) take
// nq / nv sized vectors when model.floating and check them here: a wrong size throws
// InvalidArgument naming the argument with the expected layout, e.g.
//   "q has 12 entries; a floating solo12 takes 19: [p_x, p_y, p_z, q_w, q_x, q_y, q_z, 12 joints]";
// a zero or non-finite quaternion throws InvalidArgument("q/3", ...). A quaternion whose norm
// is off 1 is used normalised (QuaternionOffUnit tells the caller so it can warn).
#pragma once

#include <string>

#include "core/data.hpp"

namespace chaindyn {

inline constexpr int kBaseNq = 7;  // p (3) + quaternion (4)
inline constexpr int kBaseNv = 6;  // V_b = (omega_b, v_b)
// A quaternion whose norm differs from 1 by more than this is reported as normalised.
inline constexpr double kQuaternionTolerance = 1e-6;

// The layouts spelled out for messages and documentation, e.g.
//   ConfigurationLayout(solo12) = "[p_x, p_y, p_z, q_w, q_x, q_y, q_z, 12 joints]"
//   VelocityLayout(solo12)      = "[omega_x, omega_y, omega_z, v_x, v_y, v_z, 12 joint rates]"
//   AccelerationLayout          = "[omegadot_x, ..., vdot_z, 12 joint accelerations]"
//   ForceLayout                 = "[m_x, m_y, m_z, f_x, f_y, f_z, 12 joint forces]"
std::string ConfigurationLayout(const Model& model);
std::string VelocityLayout(const Model& model);
std::string AccelerationLayout(const Model& model);
std::string ForceLayout(const Model& model);

// Entry checks (fixed models: n entries, the message of CheckJointVector). Floating: q has nq
// finite entries and a non-zero quaternion (else InvalidArgument("q/3")); the others nv.
void CheckConfiguration(const Model& model, VecIn q, const char* argument = "q");
void CheckVelocity(const Model& model, VecIn qd, const char* argument = "qd");
void CheckAcceleration(const Model& model, VecIn qdd, const char* argument = "qdd");
void CheckForce(const Model& model, VecIn tau, const char* argument = "tau");

// The root pose T_sb of a floating configuration (nq entries), the quaternion normalised.
// Throws InvalidArgument("q/3") if it is zero or not finite.
SE3 BasePose(VecIn q);
// Writes T_sb into q[0..6] (p, then the quaternion of R, w first, with q_w >= 0).
void SetBasePose(Eigen::Ref<VectorXd> q, const SE3& T_sb);
// R from a quaternion (w, x, y, z), normalised first; throws InvalidArgument("q/3") for a zero
// or non-finite one.
Matrix3d QuaternionToRotation(double w, double x, double y, double z);

// True if the quaternion q[3..6] of a floating configuration has a norm off 1 by more than
// kQuaternionTolerance (the algorithms then use it normalised: the API warns
// `quaternion_normalised`). False for a fixed model.
bool QuaternionOffUnit(const Model& model, VecIn q);
// Normalises the quaternion q[3..6] in place; returns QuaternionOffUnit before. Throws
// InvalidArgument("q/3") for a zero or non-finite quaternion. No-op (false) on a fixed model.
bool NormaliseBaseQuaternion(const Model& model, Eigen::Ref<VectorXd> q);

// The configuration at rest: the root at the identity (quaternion (1, 0, 0, 0)) and q = 0.
VectorXd NeutralConfiguration(const Model& model);
// The joint part of a vector: q.tail(n) (entries 7.. of q or 6.. of qd when floating).
inline Eigen::Ref<const VectorXd> JointPart(const Model& model, VecIn v) { return v.tail(model.dof()); }

// q (+) dq on the configuration group, dq of nv entries (a velocity times a time step):
//   T_sb <- T_sb exp([dq_root]),   joints <- joints + dq_joints         (fixed: q + dq)
// out may alias q. The quaternion of the result is unit to rounding.
void IntegrateConfiguration(const Model& model, VecIn q, VecIn dq, Eigen::Ref<VectorXd> out);
// The inverse: dq (nv) with IntegrateConfiguration(q0, dq) = q1: the root part is
// log(T_sb0^-1 T_sb1), the joints q1 - q0 (for finite differences on the group).
VectorXd DifferenceConfiguration(const Model& model, VecIn q0, VecIn q1);

namespace detail {
// exp([xi]) in SE(3) for a twist xi = (w, v) (book 3.3.3.2), accurate for any small rotation.
SE3 ExpTwist(const Vector6d& xi);
// g_b = R_sb^T g: gravity in the root frame; the fake root acceleration (0, -g_b) carries it.
inline Vector6d RootGravityAcceleration(const SE3& T_sb, const Vector3d& gravity) {
  Vector6d a;
  a << Vector3d::Zero(), -(T_sb.R.transpose() * gravity);
  return a;
}
}  // namespace detail

}  // namespace chaindyn
