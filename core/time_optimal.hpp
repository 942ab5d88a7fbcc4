// chaindyn/core/time_optimal.hpp — the minimum-time time scaling of a path under actuator limits
// (Modern Robotics 9.4), by reachability analysis (TOPP-RA's formulation: Pham & Pham, "A New
// Approach to Time-Optimal Path Parameterization Based on Reachability Analysis", IEEE T-RO 2018).
//
// A path theta(s), s in [0, 1], is timed by s(t) from rest to rest. Along the path (book 9.4)
//   qd  = theta'(s) sdot,   qdd = theta'(s) sddot + theta''(s) sdot^2
//   tau = m(s) sddot + c(s) sdot^2 + g(s)                                              (9.34)
// with m(s) = M(theta) theta', c(s) = M(theta) theta'' + theta'^T Gamma(theta) theta' and g(s) the
// gravity torque. They come from the inverse dynamics ID(q, qd, qdd) = M qdd + c(q, qd) + g(q),
// whose velocity term is quadratic in qd:
//   m(s) = ID(theta, 0, theta')       with no gravity
//   c(s) = ID(theta, theta', theta'')  with no gravity
//   g(s) = ID(theta, 0, 0)             with the gravity
// The limits are tau_min <= tau <= tau_max per joint and, optionally, |qd_j| <= qd_max_j.
//
// Method (reachability analysis). With x = sdot^2 and u = sddot, x' = dx/ds = 2 u, so on a grid
// s_0 = 0 < ... < s_N = 1 (uniform, step Delta) x_{i+1} = x_i + 2 Delta u_i exactly for a
// piecewise-constant u. Stage i's constraints are linear in (x_i, u_i):
//   tau_min - g_i <= m_i u_i + c_i x_i <= tau_max - g_i,   0 <= x_i <= min_j (qd_max_j / |theta'_j|)^2.
// Backward pass: the controllable sets K_N = {0} (rest at the end) and
//   K_i = {x_i : some u_i satisfies stage i's constraints and x_i + 2 Delta u_i is in K_{i+1}},
// each an interval [lo_i, hi_i]. Eliminating u_i (Fourier-Motzkin: every lower bound on u_i must be
// at most every upper bound) leaves linear inequalities in x_i alone, so each stage is an exact
// one-variable LP: no iteration, no tolerance loop, no hang.
// Forward pass: x_0 = 0 (rest at the start, infeasible unless 0 is in K_0), then the greedy
// u_i = the largest acceleration with x_i + 2 Delta u_i in K_{i+1}: maximal acceleration until the
// boundary of the controllable sets (the maximal-deceleration curve of the book's phase-plane
// algorithm) is reached, then along it: bang-bang.
// Time: between grid points sdot is linear in t for constant u, so t_{i+1} - t_i = 2 Delta /
// (sdot_i + sdot_{i+1}).
//
// The torques at the grid points are inside the limits by construction (stage i's constraints
// hold for (x_i, u_i); the last stage's u_{N-1} is also held inside the limits at the last sample,
// where x_N = 0); between the grid points they are inside to the discretisation error, O(Delta).
//
// Units: s dimensionless; t (s); sdot (1/s), sddot (1/s^2); q (rad | m), tau (N m | N).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "core/loads.hpp"
#include "core/model.hpp"

namespace chaindyn {

// A joint path theta(s) on s in [0, 1] with its first two derivatives in s.
class JointPath {
 public:
  virtual ~JointPath() = default;
  virtual int dof() const = 0;
  // theta(s), theta'(s), theta''(s), each (dof x 1); s is clamped to [0, 1].
  virtual void Evaluate(double s, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> dq, Eigen::Ref<VectorXd> ddq) const = 0;
};

// theta(s) = start + s (end - start): the path of JointTrajectory (book 9.1).
class StraightJointPath : public JointPath {
 public:
  // Throws InvalidArgument naming "start" / "end" (sizes differ, not finite).
  StraightJointPath(VecIn start, VecIn end);
  int dof() const override { return static_cast<int>(start_.size()); }
  void Evaluate(double s, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> dq, Eigen::Ref<VectorXd> ddq) const override;

 private:
  VectorXd start_, end_;
};

// Waypoints joined by a natural cubic spline in s, per joint: C2, theta''(0) = theta''(1) = 0,
// through waypoint k at the knot s_k. Knots default to s_k = k / (K - 1); two waypoints give the
// straight line. Per interval [s_k, s_{k+1}] of length h with t = (s - s_k) / h, A = 1 - t, B = t
// and the knot second derivatives M_k (a tridiagonal solve):
//   theta = A y_k + B y_{k+1} + ((A^3 - A) M_k + (B^3 - B) M_{k+1}) h^2 / 6
// The waypoints are the rows of a (K x dof) matrix, K >= 2.
class CubicSplinePath : public JointPath {
 public:
  // Throws InvalidArgument naming "waypoints" (fewer than 2 rows, no columns, not finite) or
  // "knots" (not K strictly increasing values from 0 to 1).
  explicit CubicSplinePath(MatIn waypoints);
  CubicSplinePath(MatIn waypoints, VecIn knots);
  int dof() const override { return static_cast<int>(y_.cols()); }
  void Evaluate(double s, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> dq, Eigen::Ref<VectorXd> ddq) const override;

 private:
  VectorXd knots_;
  MatrixXd y_;    // (K x dof) waypoints
  MatrixXd ydd_;  // (K x dof) second derivatives at the knots
};

struct TimeOptimalOptions {
  VectorXd tau_max;  // (n x 1), each > 0 or +inf
  VectorXd tau_min;  // (n x 1), each < 0 or -inf; empty = -tau_max
  VectorXd qd_max;   // (n x 1), each > 0 or +inf; empty = no velocity limit
  Vector3d gravity{0, 0, -9.81};
  int grid = 1000;           // grid points s_0 .. s_{grid-1}, >= 3
  bool joint_limits = true;  // refuse a path that leaves the model's joint position limits
};

struct TimeOptimalResult {
  double duration = 0;         // t at the end (s)
  VectorXd t, s, sdot, sddot;  // (grid x 1): sample i at the grid point s_i
  MatrixXd q, qd, qdd, tau;    // (grid x n): row i = sample i
  // s at which the bound that limits the acceleration changes (a torque bound of another joint
  // or side, the velocity limit, or the boundary of the controllable sets: the switch from
  // maximal acceleration to maximal deceleration of the book's bang-bang solution).
  std::vector<double> switches;
};

// Thrown when no time scaling satisfies the limits: at `s`, joint `joint` (an index, -1 if no one
// joint is to blame) cannot be held inside its limit (torque; or, with `position`, the path leaves
// the joint's position limits there).
class PathInfeasible : public std::runtime_error {
 public:
  PathInfeasible(double s, int joint, bool position, const std::string& what)
      : std::runtime_error(what), s_(s), joint_(joint), position_(position) {}
  double s() const noexcept { return s_; }
  int joint() const noexcept { return joint_; }
  bool position() const noexcept { return position_; }

 private:
  double s_;
  int joint_;
  bool position_;
};

// The minimum-time rest-to-rest time scaling of `path` on a uniform grid of options.grid points.
// Throws InvalidArgument naming "path" (dof differs from the model's; not finite; does not move),
// "tau_max", "tau_min", "qd_max" (size, sign, NaN), "grid" (< 3 or > 1,000,000), "gravity";
// PathInfeasible as above.
TimeOptimalResult TimeOptimalScaling(const Model& model, const JointPath& path, const TimeOptimalOptions& options);

// The name of the method, for documents and answers: "reachability analysis (TOPP-RA)".
const char* TimeOptimalMethod();

}  // namespace chaindyn
