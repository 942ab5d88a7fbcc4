// chaindyn/core/simulate.hpp — simulation of the forward dynamics in time
// (Modern Robotics 8.5 and its code library: ForwardDynamicsTrajectory /
// InverseDynamicsTrajectory), on kinematic trees.
//
// The simulated dynamics per step (t, q, qd):
//   tau          = torque(t, q, qd)                                  (user function, n x 1)
//   tau_applied  = tau - damping .* qd - friction .* sign(qd)        (joint_friction; sign(0) = 0)
//   qdd          = ForwardDynamics(q, qd, tau_applied, loads)        (articulated body algorithm)
//   (q, qd)     <- integrator step of length dt                     (core/integrators.hpp)
// Damping and Coulomb friction act only here, never in InverseDynamics.
// Units: q (rad | m), qd (rad/s | m/s), qdd (rad/s^2 | m/s^2), tau (N m | N), t and dt (s),
// energy (J).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/data.hpp"
#include "core/integrators.hpp"
#include "core/loads.hpp"

namespace chaindyn {

// Fills tau (n x 1, already sized) from the time t (s) and the state (q, qd). Called once per
// step (and once per RK4 stage, with the stage's time and state).
using TorqueFunction = std::function<void(double t, const VectorXd& q, const VectorXd& qd, VectorXd& tau)>;

struct SimulationOptions {
  double dt = 1e-3;            // step (s), > 0
  int steps = 1000;            // number of steps, >= 0
  Integrator integrator = Integrator::kEuler;
  Loads loads;                 // gravity, f_tip, tip_frame (f_tip constant over the run)
  int record_every = 1;        // record stride, >= 1
  bool joint_friction = true;  // apply the model's viscous damping and Coulomb friction
};

struct SimulationResult {
  std::vector<double> t;       // recorded times (s), t[0] = 0
  // rows = records, cols = n; q.row(0) = q0; row k = state after k * record_every steps.
  // qdd.row(k) and tau.row(k) are the acceleration and the user torque at that state
  // (tau = the torque function's value, before damping/friction).
  MatrixXd q, qd, qdd, tau;
  std::vector<double> energy;  // kinetic + potential (J) at each record
  // A non-finite state or torque (or a singular mass matrix) stops the run: ok = false,
  // failed_step = the step (0-based) that failed, message says why; the records computed
  // until then are kept.
  bool ok = true;
  int failed_step = -1;
  std::string message;
};

// Simulates `options.steps` steps from (q0, qd0). An empty `torque` means tau = 0.
// Throws InvalidArgument naming q0 ("q"), qd0 ("qd"), "dt", "steps", "record_every",
// "gravity", "f_tip", "tip_frame".
SimulationResult Simulate(const Model& model, Data& data, VecIn q0, VecIn qd0, const SimulationOptions& options,
                          const TorqueFunction& torque);

// Book-style wrappers, on a Model (rows = time samples, cols = n).
// InverseDynamicsTrajectory: row k of taumat = InverseDynamics(thetamat.row(k), dthetamat.row(k),
// ddthetamat.row(k)) under gravity g and tip wrench Ftipmat.row(k) (N x 6). Returns N x n.
MatrixXd InverseDynamicsTrajectory(const Model& model, Data& data, const MatrixXd& thetamat,
                                   const MatrixXd& dthetamat, const MatrixXd& ddthetamat, const Vector3d& g,
                                   const MatrixXd& Ftipmat);
// ForwardDynamicsTrajectory (book semantics): row 0 of thetamat/dthetamat = (q0, qd0); for each
// row k of taumat (N x n) and Ftipmat (N x 6), intRes Euler substeps of dt / intRes with that
// torque and tip wrench give row k+1. Outputs are N x n (the last input row is not used, as in
// the book's code). No damping/friction (the book's dynamics).
void ForwardDynamicsTrajectory(const Model& model, Data& data, VecIn q0, VecIn qd0, const MatrixXd& taumat,
                               const Vector3d& g, const MatrixXd& Ftipmat, double dt, int intRes,
                               MatrixXd& thetamat, MatrixXd& dthetamat);

}  // namespace chaindyn
