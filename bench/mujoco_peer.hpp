// chaindyn/bench/mujoco_peer.hpp — MuJoCo 2.2.2 (Debian's libmujoco-dev) as a peer to benchmark
// against.
//
// The MJCF is written from the same chaindyn Model (PeerModel) per body i, nested as the tree:
//   <body pos quat>       = M_{lambda(i),i}   (translation, rotation as a unit quaternion)
//   <joint type=hinge axis=omega_i pos=omega_i x v_i>  (a point on the axis; A_i = (omega_i, v_i)),
//          type=slide axis=v_i for a prismatic joint, no limits, damping, armature or friction
//   <inertial pos=c quat diaginertia>: I_c = Q diag(d) Q^T diagonalised here (Eigen), so MuJoCo
//          gets the principal axes as numbers and never diagonalises a full inertia itself
//          (its own fullinertia path leaves ~5e-8 relative errors in M).
// Contacts and constraints are disabled; the timed calls run only the pipeline stages each
// quantity needs (mujoco.h):
//   M(q):   mj_kinematics, mj_comPos, mj_crb, then mj_fullM of the sparse qM
//   tau:    mj_kinematics, mj_comPos, mj_comVel, mj_rne(flg_acc = 1) with qacc = qdd
//   qdd:    mj_kinematics, mj_comPos, mj_crb, mj_factorM, mj_comVel, mj_rne(flg_acc = 0) = c + g,
//           then mj_solveM(tau - (c + g))
// Twists are not exchanged, only joint-space quantities: MuJoCo's (linear, angular) order
// does not matter here.
#pragma once

#include <memory>
#include <string>

#include "bench/peer_model.hpp"

namespace chaindyn::bench {

// All arrays are caller-owned, of length n (vectors) or n*n (column-major matrices).
class MujocoPeer {
 public:
  explicit MujocoPeer(const PeerModel& model);  // throws std::runtime_error if MuJoCo rejects the MJCF
  ~MujocoPeer();
  MujocoPeer(const MujocoPeer&) = delete;
  MujocoPeer& operator=(const MujocoPeer&) = delete;

  static std::string Version();  // mj_versionString()
  int dof() const;
  void InverseDynamics(const double* q, const double* qd, const double* qdd, double* tau);
  void MassMatrix(const double* q, double* M);
  void ForwardDynamics(const double* q, const double* qd, const double* tau, double* qdd);
  // `steps` classic RK4 steps of length dt over ForwardDynamics under the constant tau, from
  // (q, qd), updated in place (the integration is the benchmark's, the dynamics MuJoCo's).
  void SimulateRk4(double* q, double* qd, const double* tau, int steps, double dt);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace chaindyn::bench
