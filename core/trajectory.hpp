// chaindyn/core/trajectory.hpp — point-to-point trajectories (Modern Robotics ch. 9).
//
// A straight-line path in joint or task space, timed by a time scaling s(t): [0, Tf] -> [0, 1]
// with zero velocity at both ends (9.2.2.1):
//   cubic   (method 3, 9.15):  s(t) = 3 (t/Tf)^2 - 2 (t/Tf)^3
//   quintic (method 5, 9.20):  s(t) = 10 (t/Tf)^3 - 15 (t/Tf)^4 + 6 (t/Tf)^5
//                              (zero acceleration at both ends too)
// Paths (9.1):
//   joint:     theta(s) = theta_start + s (theta_end - theta_start)
//   screw:     X(s) = X_start exp(log(X_start^-1 X_end) s)             (9.5: constant screw axis)
//   Cartesian: p(s) = p_start + s (p_end - p_start),
//              R(s) = R_start exp(log(R_start^T R_end) s)              (9.6-9.7: decoupled)
// The N samples are at t_i = i Tf / (N - 1), i = 0..N-1 (book code library).
// Units: t, Tf (s); theta (rad | m); X (4 x 4, m).
#pragma once

#include <vector>

#include "core/types.hpp"

namespace chaindyn {

// s(t) and its time derivatives (1/s, 1/s^2).
struct TimeScalingSample {
  double s = 0, sd = 0, sdd = 0;
};

// Book 9.2.2.1 (code library CubicTimeScaling / QuinticTimeScaling): s(t) for Tf > 0.
// t is clamped to [0, Tf] (s = 0 before the start, 1 after the end).
// Throws InvalidArgument("Tf") unless Tf is finite and > 0, InvalidArgument("t") if t is not finite.
double CubicTimeScaling(double Tf, double t);
double QuinticTimeScaling(double Tf, double t);
// s, sdot, sddot of the cubic (method 3) or quintic (method 5) time scaling at t (clamped:
// sdot = sddot = 0 outside [0, Tf]). Throws InvalidArgument("method") for any other method.
TimeScalingSample TimeScaling(int method, double Tf, double t);

// Book JointTrajectory: N x n, row i = theta(s(t_i)). thetastart, thetaend: (n x 1).
// Throws InvalidArgument naming "thetastart", "thetaend", "Tf", "N" (N >= 2), "method" (3 | 5).
MatrixXd JointTrajectory(VecIn thetastart, VecIn thetaend, double Tf, int N, int method);
// Book ScrewTrajectory: N poses along the constant screw from Xstart to Xend.
// Throws InvalidArgument naming "Xstart", "Xend" (rigid transforms within 1e-6), "Tf", "N", "method".
std::vector<Matrix4d> ScrewTrajectory(const Matrix4d& Xstart, const Matrix4d& Xend, double Tf, int N, int method);
// Book CartesianTrajectory: N poses, straight-line origin and geodesic rotation.
std::vector<Matrix4d> CartesianTrajectory(const Matrix4d& Xstart, const Matrix4d& Xend, double Tf, int N, int method);

// The book's task-space paths at one s in [0, 1] (not clamped), as ScrewTrajectory and
// CartesianTrajectory sample them: ScrewPath = X_start exp(log(X_start^-1 X_end) s) (9.5);
// CartesianPath = the straight-line origin and R_start exp(log(R_start^T R_end) s) (9.6-9.7).
// For samples at times other than t_i = i Tf / (N - 1): s from TimeScaling at any t.
// Throws InvalidArgument naming "Xstart", "Xend" or "s" (not finite).
Matrix4d ScrewPath(const Matrix4d& Xstart, const Matrix4d& Xend, double s);
Matrix4d CartesianPath(const Matrix4d& Xstart, const Matrix4d& Xend, double s);

// The rest-to-rest quintic joint trajectory as a function of time, for controllers:
//   q(t) = q_start + s(t) (q_end - q_start),  qd = sdot (q_end - q_start),  qdd = sddot (q_end - q_start)
// with the quintic s of duration Tf; t is clamped to [0, Tf] (q = q_start, qd = qdd = 0 before,
// q = q_end after).
struct QuinticJointTrajectory {
  // Throws InvalidArgument naming "q_start", "q_end", "Tf".
  QuinticJointTrajectory(VecIn q_start, VecIn q_end, double Tf);

  int dof() const { return static_cast<int>(q_start.size()); }
  // q, qd, qdd must have dof() entries (not checked beyond an assertion; no allocation).
  void Evaluate(double t, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, Eigen::Ref<VectorXd> qdd) const;

  VectorXd q_start, q_end;  // (n x 1)
  double Tf;                // duration (s)
};

// A joint trajectory given by samples (t_k, q_k, qd_k), k = 0..K-1 (t strictly increasing, K >= 2):
// for controllers that track a planned motion (a /trajectory or /time-optimal answer). Between two
// samples, with h = t_{k+1} - t_k and tau = (t - t_k) / h, the cubic Hermite interpolant
//   q(t) = h00 q_k + h10 h qd_k + h01 q_{k+1} + h11 h qd_{k+1}
//   h00 = 2 tau^3 - 3 tau^2 + 1, h10 = tau^3 - 2 tau^2 + tau, h01 = 3 tau^2 - 2 tau^3, h11 = tau^3 - tau^2
// (C1: it takes the sampled q and qd at every sample); qd and qdd are its derivatives, so the
// three are consistent (qdd is exact for a cubic motion, O(h) from a bang-bang plan's). Before t_0
// it holds q_0, after t_{K-1} q_{K-1}, with qd = qdd = 0.
struct SampledJointTrajectory {
  // q, qd: (K x n), row k at t_k. Throws InvalidArgument naming "t" (fewer than 2, not finite,
  // not strictly increasing), "q" or "qd" (rows or columns that do not match, not finite).
  SampledJointTrajectory(VecIn t, MatIn q, MatIn qd);
  // The same with qd_k estimated from q: central differences inside, one-sided at both ends.
  SampledJointTrajectory(VecIn t, MatIn q);

  int dof() const { return static_cast<int>(q.cols()); }
  // q, qd, qdd must have dof() entries.
  void Evaluate(double t, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, Eigen::Ref<VectorXd> qdd) const;

  VectorXd t;
  MatrixXd q, qd;
};

}  // namespace chaindyn
