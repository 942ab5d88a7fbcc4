// chaindyn/bench/dart_peer.hpp — DART 6.12 (Debian's libdart) as a peer to benchmark against.
//
// This header deliberately has no Eigen and no DART types: dart_peer.cpp is compiled with
// DART's Eigen ABI (16-byte alignment, see docs/benchmarks.md), the
// rest of the benchmark with chaindyn's flags, and only plain doubles cross the boundary.
//
// The DART skeleton is built from a chaindyn Model (book 8.3.2 quantities) per body i:
//   X_i = (R_i, q_i), R_i z = omega_i, q_i = omega_i x v_i (a point on the joint axis,
//         A_i = (omega_i, v_i)); for a prismatic joint R_i z = v_i, q_i = 0;
//   parent -> joint frame: M_{lambda(i),i} X_i,  child -> joint frame: X_i,
//   joint: revolute (or prismatic) about z, so T_{lambda(i),i}(q) = M_{lambda(i),i} exp([A_i] q);
//   inertia from G_i: mass m, COM c, I_c (about the COM, axes of {i}).
#pragma once

#include <memory>

#include "bench/peer_model.hpp"

namespace chaindyn::bench {

// All arrays are caller-owned, of length n (vectors) or n*n (column-major matrices).
class DartPeer {
 public:
  explicit DartPeer(const PeerModel& model);
  ~DartPeer();
  DartPeer(const DartPeer&) = delete;
  DartPeer& operator=(const DartPeer&) = delete;

  int dof() const;

  // tau = M qdd + c + g (DART Skeleton::computeInverseDynamics, no external/damping/spring forces).
  void InverseDynamics(const double* q, const double* qd, const double* qdd, double* tau);
  // M(q) by DART's own algorithm (Skeleton::getMassMatrix).
  void MassMatrix(const double* q, double* M);
  // The book's naive way on DART: column i = computeInverseDynamics with qdd = e_i, qd = 0, g = 0.
  void MassMatrixNaive(const double* q, double* M);
  // qdd by DART's articulated body algorithm (Skeleton::computeForwardDynamics).
  void ForwardDynamics(const double* q, const double* qd, const double* tau, double* qdd);
  // The book's naive way on DART: n + 1 inverse-dynamics calls and an LDL^T solve.
  void ForwardDynamicsNaive(const double* q, const double* qd, const double* tau, double* qdd);
  // `steps` steps of length dt under the constant torque tau with computeForwardDynamics and
  //   Euler: q += qd dt + 1/2 qdd dt^2, qd += qdd dt      (rk4 = false; chaindyn's EulerStep)
  //   classic RK4 on (q, qd)                             (rk4 = true)
  // from (q, qd), which are updated in place.
  void Simulate(double* q, double* qd, const double* tau, int steps, double dt, bool rk4);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace chaindyn::bench
