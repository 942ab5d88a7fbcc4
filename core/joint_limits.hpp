// chaindyn/core/joint_limits.hpp — joint limits in a simulation: position limits as hard stops,
// the effort limit as a saturation of the applied torque, the velocity limit as a report.
//
// Which limits exist (a URDF <limit>; JointLimits in core/joint.hpp):
//   position: lower and upper, each when finite; a joint with lower == upper (the URDF's
//             default 0, 0) has no position limit; continuous joints have none.
//   effort:   |tau_i| <= effort_i when effort_i is finite and > 0 (0 or absent: no limit).
//   velocity: |qd_i| <= velocity_i when finite and > 0 (only reported, never enforced).
//
// Hard stops (applied after each integrator step, so every recorded state is within its limits):
//   1. clamp: every joint past a limit is put on it, q_i <- lower_i or upper_i; the clamped set C
//      (m joints) gets the constraint rows J_c = s_i e_i^T, s_i = +1 at a lower limit and -1 at
//      an upper one, so that J_c qd >= 0 means "moving away from the stop".
//   2. impulse through M^-1 at the clamped q (Poisson's restitution law, two phases):
//      compression: the generalized impulse J_c^T lambda makes the stop velocities
//        w = J_c qd+ >= 0 with lambda >= 0 and lambda^T w = 0:  the LCP
//          w = A lambda + b,  A = J_c M^-1 J_c^T,  b = J_c qd-            (A is positive definite)
//        solved exactly by Murty's least-index principal pivoting (finite for P-matrices);
//      restitution: the impulse is repeated e times, so in total
//          qd+ = qd- + (1 + e) M^-1 J_c^T lambda,      0 <= e <= 1 (restitution; 0: inelastic).
//      With p = M^-1 J_c^T lambda the kinetic energy changes by (e^2 - 1)/2 p^T M p <= 0: the
//      impulse never adds kinetic energy (e = 1 keeps it).
//      An impact slower than 2 dt |qdd| (the speed two steps of the acceleration add) is treated
//      as inelastic: its bounce would not leave the stop for a whole step (core/simulate.cpp).
//   3. the clamp itself moves q, and so changes the potential energy (and M(q)); if the stop's
//      state has more energy K + P than the unclamped state the step produced, the velocity is
//      scaled down, qd+ <- alpha qd+ with alpha^2 = max(0, E_before - P_clamped) / K+, so that a
//      stop never adds energy (up to rounding) (core/simulate.cpp applies 3).
// Units: q (rad | m), qd (rad/s | m/s), tau (N m | N), lambda (N m s | N s), M as in mass_matrix.hpp.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "core/model.hpp"

namespace chaindyn {

// enforce: stops, saturation and reports; ignore: the plain equations of motion (position and
// velocity events are still reported, nothing is changed).
enum class JointLimitMode { kEnforce, kIgnore };
// "enforce" | "ignore"; anything else throws InvalidArgument("joint_limits", ...).
JointLimitMode ParseJointLimitMode(const std::string& name);
const char* JointLimitModeName(JointLimitMode mode);

inline bool HasPositionLimit(const JointLimits& l) { return l.lower < l.upper; }
inline bool HasLowerLimit(const JointLimits& l) { return HasPositionLimit(l) && std::isfinite(l.lower); }
inline bool HasUpperLimit(const JointLimits& l) { return HasPositionLimit(l) && std::isfinite(l.upper); }
inline bool HasEffortLimit(const JointLimits& l) { return std::isfinite(l.effort) && l.effort > 0; }
inline bool HasVelocityLimit(const JointLimits& l) { return std::isfinite(l.velocity) && l.velocity > 0; }

// tau_i <- clamp(tau_i, -effort_i, effort_i) where joint i has an effort limit. Returns true if
// it changed tau_i.
inline bool SaturateEffort(const JointLimits& l, double& tau) {
  if (!HasEffortLimit(l) || std::abs(tau) <= l.effort) return false;
  tau = tau > 0 ? l.effort : -l.effort;
  return true;
}

// A joint outside its position limits: its index, value and limits.
struct LimitViolation {
  int joint = -1;
  double value = 0, lower = 0, upper = 0;
};
// Every joint of q (n x 1) strictly outside its position limits, in joint order.
std::vector<LimitViolation> JointsOutsideLimits(const Model& model, VecIn q);
// "joint 'name' is at q = value, outside its limits [lower, upper] rad" (or m).
std::string DescribeViolation(const Model& model, const LimitViolation& v);

// Buffers of the stop computation for n joints, sized once (a stop does not allocate).
struct JointStopWorkspace {
  explicit JointStopWorkspace(int n);
  int m = 0;                     // size of the clamped set C
  std::vector<int> joint;        // C: joint index of row r (r < m)
  VectorXd s;                    // s_r = +1 (lower limit) | -1 (upper limit)
  MatrixXd Minv;                 // column r: M^-1 e_{joint[r]}
  MatrixXd A;                    // A = J_c M^-1 J_c^T (m x m, top-left block)
  VectorXd b, lambda, w;         // LCP data and solution (first m entries)
  VectorXd e, x;                 // scratch
  MatrixXd L;                    // Cholesky factor of a principal block of A
  std::vector<int> basis;        // Murty: 1 if lambda_r is basic
  std::vector<int> rows;         // scratch: the basic rows
  Eigen::LLT<MatrixXd> llt;      // of M
};

// Step 1: puts every joint of q past a position limit on it; fills ws.m, ws.joint, ws.s.
// Returns m.
int ClampToLimits(const Model& model, Eigen::Ref<VectorXd> q, JointStopWorkspace& ws);

// Step 2: with M = M(q) at the clamped q, solves the LCP for the clamped set of ws and applies
// qd <- qd + (1 + e) M^-1 J_c^T lambda. Throws NumericalError if M is not positive definite.
void StopImpulse(MatIn M, Eigen::Ref<VectorXd> qd, double restitution, JointStopWorkspace& ws);

// The LCP w = A lambda + b, lambda >= 0, w >= 0, lambda^T w = 0 for the m x m positive definite
// top-left block of A, by Murty's least-index method; lambda and w in the first m entries of
// ws.lambda and ws.w. Returns false if it did not converge in 1000 pivots (lambda is then the
// last iterate, clipped at 0).
bool SolveLcp(JointStopWorkspace& ws);

}  // namespace chaindyn
