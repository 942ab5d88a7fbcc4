// chaindyn/core/control.hpp — joint-space motion control (Modern Robotics ch. 11) and its
// simulation on top of core/simulate.hpp.
//
// Errors: e = q_d - q, edot = qd_d - qd (n x 1), eint = the integral of e over time.
//
// Computed torque (book 11.4.1, eq. 11.35), in the form of the book's code library
// (ComputedTorque):
//   tau = M~(q) (qdd_d + Kp e + Ki (eint + e) + Kd edot) + h~(q, qd)
// with the controller's model M~, h~ = c~ + g~ (no tip wrench). NOTE (departure from 11.35, as in
// the book's code): the integral term is Ki (eint + e), i.e. the current error is added to the
// running integral eint of the previous steps; with Ki = 0 both forms agree. Since InverseDynamics
// is linear in qdd, this is ONE Newton-Euler call:
//   tau = InverseDynamics~(q, qd, qdd_d + Kp e + Ki (eint + e) + Kd edot)
// Gains (scalars, the same for every joint): Kp (1/s^2), Ki (1/s^3), Kd (1/s).
// In SimulateControl (with the plant's joint_friction on) computed torque also cancels the
// controller model's joint friction, as it models it:
//   tau += damping~ .* qd + friction~ .* sign(qd)
// (PD / PID do not: they have no model of the dynamics beyond g~.)
//
// PID / PD control (book 11.3.1, with gravity compensation 11.3.1.4 / eq. 11.33):
//   tau = Kp e + Ki eint + Kd edot [+ g~(q)]        (PD: Ki = 0)
// Gains: Kp (N m/rad | N/m), Ki (N m/(rad s) | N/(m s)), Kd (N m s/rad | N s/m).
// Units: q (rad | m), qd (rad/s | m/s), qdd (rad/s^2 | m/s^2), tau (N m | N), t (s).
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "core/data.hpp"
#include "core/simulate.hpp"
#include "core/trajectory.hpp"

namespace chaindyn {

// Book code library ComputedTorque (see above). gravity g~ in the base frame (m/s^2).
// All vectors (n x 1). Returns data.tau (uses data.ctrl_a and the Newton-Euler buffers).
// Throws InvalidArgument naming "q", "qd", "eint", "gravity", "q_d", "qd_d", "qdd_d", "Kp", "Ki",
// "Kd" (gains finite and >= 0).
const VectorXd& ComputedTorque(const Model& model, Data& data, VecIn q, VecIn qd, VecIn eint,
                               const Vector3d& gravity, VecIn q_d, VecIn qd_d, VecIn qdd_d, double Kp, double Ki,
                               double Kd);

// tau = Kp e + Ki eint + Kd edot, plus g(q) under `gravity` if gravity_compensation.
// Returns data.tau. Throws InvalidArgument like ComputedTorque.
const VectorXd& PIDTorque(const Model& model, Data& data, VecIn q, VecIn qd, VecIn eint, VecIn q_d, VecIn qd_d,
                          double Kp, double Ki, double Kd, bool gravity_compensation, const Vector3d& gravity);
// PIDTorque with Ki = 0 (no integral).
const VectorXd& PDTorque(const Model& model, Data& data, VecIn q, VecIn qd, VecIn q_d, VecIn qd_d, double Kp,
                         double Kd, bool gravity_compensation, const Vector3d& gravity);

enum class ControllerKind { kComputedTorque, kPD, kPID };
// "computed_torque" | "pd" | "pid"; anything else throws InvalidArgument("controller", ...).
ControllerKind ParseControllerKind(const std::string& name);
const char* ControllerKindName(ControllerKind kind);

// The reference at time t (s): fills q_d, qd_d, qdd_d (n x 1, already sized).
using ReferenceFunction =
    std::function<void(double t, Eigen::Ref<VectorXd> q_d, Eigen::Ref<VectorXd> qd_d, Eigen::Ref<VectorXd> qdd_d)>;

struct ControlOptions {
  ControllerKind controller = ControllerKind::kComputedTorque;
  double Kp = 100, Ki = 0, Kd = 20;  // gains, units as above for each controller
  bool gravity_compensation = true;  // PD / PID: add g~(q)
  // The controller's model M~, G~ (book's Mtildelist/Gtildelist): nullptr = the simulated model
  // (a perfect model). Must have the same number of joints. Not owned; must outlive the call.
  const Model* controller_model = nullptr;
  // The coupling of controller_model when it has mimic joints (nullptr: none). Not owned. Without
  // a controller_model the controller uses the plant's coupling.
  const JointCoupling* controller_coupling = nullptr;
  // The controller's gravity g~ (book's gtilde); default: simulation.loads.gravity.
  std::optional<Vector3d> controller_gravity;
  // The plant: dt, steps, integrator, gravity and f_tip, recording stride, joint friction.
  SimulationOptions simulation;
};

struct ControlResult {
  SimulationResult simulation;  // the simulated motion (tau rows = the controller's torques,
                                // after effort saturation under joint_limits = enforce)
  MatrixXd q_ref;               // reference q_d at each record (records x n)
  MatrixXd qd_ref;              // reference qd_d at each record (records x n)
  MatrixXd error;               // e = q_d - q at each record (records x n)
  double max_error = 0;         // max |e| over the records and joints (rad | m)
  VectorXd eint;                // the integral of e at the end of the run (n x 1)
};

// Simulates the robot from (q0, qd0) tracking `reference` with the chosen controller, through
// Simulate (core/simulate.hpp). The controller is evaluated at every torque request of the
// integrator (once per Euler step; at each RK4 stage with that stage's time and state), so it
// acts as a continuous-time control law. eint(t) = integral of e from 0 to t, accumulated as a
// left Riemann sum over the (non-decreasing) request times. The controller uses its own Data
// (allocated once here); `data` serves the simulation.
// Throws InvalidArgument naming "q", "qd", "reference", "controller_model", "gravity", the gains,
// or Simulate's options.
// Floating robots (core/floating_base.hpp): q0 has nq entries and qd0 nv; the reference and the
// controller are over the n joints (a caller with an nq goal passes its joints, the root part is
// ignored); the controller's model is the fixed variant of the robot (WithBase(model, false))
// with the root held where it is and gravity seen in the root frame, R_sb^T g: its gravity
// compensation is the joint rows of g(q) with the root at rest (an approximation: the free root
// is not compensated). The torques are the joints' (the root wrench is zero); q_ref, qd_ref and
// error stay n wide (error = q_ref - the joint part of the q records).
ControlResult SimulateControl(const Model& model, Data& data, VecIn q0, VecIn qd0, const ReferenceFunction& reference,
                              const ControlOptions& options);
// The same, tracking a quintic rest-to-rest joint trajectory (held at q_end after Tf).
ControlResult SimulateControl(const Model& model, Data& data, VecIn q0, VecIn qd0,
                              const QuinticJointTrajectory& reference, const ControlOptions& options);

// A robot with mimic joints (core/joint_coupling.hpp): everything above over the independent
// coordinates q (n = coupling.dof()), the plant through the coupled Simulate
// (core/simulate.hpp), the controller's model through the coupled dynamics
// (core/coupled_dynamics.hpp): computed torque tau = G^T tau_full~(G q + o, G qd, G a),
// gravity compensation G^T g_full~, its friction cancelled with CoordinateJoints' damping and
// friction. The controller's own model (controller_model) needs controller_coupling if it has
// mimic joints, and the same number of coordinates.
ControlResult SimulateControl(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q0,
                              VecIn qd0, const ReferenceFunction& reference, const ControlOptions& options);
ControlResult SimulateControl(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q0,
                              VecIn qd0, const QuinticJointTrajectory& reference, const ControlOptions& options);

}  // namespace chaindyn
