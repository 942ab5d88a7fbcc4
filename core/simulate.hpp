// chaindyn/core/simulate.hpp — simulation of the forward dynamics in time
// (Modern Robotics 8.5 and its code library: ForwardDynamicsTrajectory /
// InverseDynamicsTrajectory; 11 SimulateControl is core/control.hpp), on kinematic trees.
//
// The simulated dynamics per step (t, q, qd):
//   tau          = torque(t, q, qd)                                  (user function, n x 1;
//                                                                     core/torque_source.hpp)
//   tau          = clamp(tau, -effort, effort)                       (joint_limits = enforce)
//   tau_applied  = tau - damping .* qd - friction .* sign(qd)        (joint_friction; sign(0) = 0)
//   qdd          = ForwardDynamics(q, qd, tau_applied, loads)        (dynamics: aba | newton_euler)
//   (q, qd)     <- integrator step of length dt                     (core/integrators.hpp: Step)
//   (q, qd)     <- hard stops at the position limits                 (joint_limits = enforce;
//                                                                     core/joint_limits.hpp)
// With contact (options.contact, core/contact.hpp) the integrator step is the contact time step:
//   v_free = qd + dt qdd;  v+ = v_free + M^-1 J^T lambda (the contact impulses at q_k);
//   q <- q + dt v+;  qd <- v+           (the smooth part by semi-implicit Euler, the only
//                                        integrator offered with contact: Euler's q += qd dt +
//                                        1/2 qdd dt^2 and RK4's stages would move through the
//                                        contacts with velocities the impulses have not seen)
// With mimic joints the same runs over the independent coordinates (the overload on a
// JointCoupling below). Damping and Coulomb friction act only here, never in InverseDynamics.
// Every run keeps an energy account (core/energy.hpp: EnergyBalance) and reports limit events.
// Units: q (rad | m), qd (rad/s | m/s), qdd (rad/s^2 | m/s^2), tau (N m | N), t and dt (s),
// energy (J).
//
// Floating base (core/floating_base.hpp): q0 and the q records have nq = n + 7 entries, qd, qdd
// and tau nv = n + 6; the integrators step on the group (core/integrators.hpp) and the records
// keep unit quaternions. The torque function fills n entries (the joints: a zero root wrench) or
// nv (the root's wrench in {b} first); tau is sized nv on entry with the root part zero, and a
// function may resize it to n. Limits, efforts, damping, friction and events act over the joints
// only (events name joint k = 0..n-1); the root is free. The result adds `momentum` (records x 6:
// h_G, core/centroidal.hpp). Mimic couplings on floating models are not simulated
// (InvalidArgument("coupling")).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/contact.hpp"
#include "core/coupled_dynamics.hpp"
#include "core/data.hpp"
#include "core/energy.hpp"
#include "core/integrators.hpp"
#include "core/joint_limits.hpp"
#include "core/loads.hpp"

namespace chaindyn {

// Fills tau (n x 1, already sized) from the time t (s) and the state (q, qd). Called once per
// step (and once per RK4 stage, with the stage's time and state).
using TorqueFunction = std::function<void(double t, const VectorXd& q, const VectorXd& qd, VectorXd& tau)>;

// How qdd is computed: aba (ForwardDynamics, O(n)) | newton_euler (ForwardDynamicsNaive: the
// book's n + 1 inverse-dynamics calls and a Cholesky solve, O(n^3)). They agree to rounding.
enum class DynamicsMethod { kAba, kNewtonEuler };
// "aba" | "newton_euler"; anything else throws InvalidArgument("dynamics", ...).
DynamicsMethod ParseDynamicsMethod(const std::string& name);
const char* DynamicsMethodName(DynamicsMethod method);

// Called every progress_every steps with the number of steps done; returning false cancels
// the run (it stops there, keeping its records).
using ProgressFunction = std::function<bool(int steps_done)>;

struct SimulationOptions {
  double dt = 1e-3;            // step (s), > 0
  int steps = 1000;            // number of steps, >= 0
  Integrator integrator = Integrator::kEuler;
  Loads loads;                 // gravity, f_tip, tip_frame (f_tip constant over the run)
  int record_every = 1;        // record stride, >= 1
  bool joint_friction = true;  // apply the model's viscous damping and Coulomb friction
  DynamicsMethod dynamics = DynamicsMethod::kAba;
  // enforce: stops at the position limits, tau saturated at the effort limits; q0 must be within
  // the limits. ignore: the equations above without limits (position and velocity events are
  // still reported; effort events are not, nothing is saturated). The core's default is ignore,
  // the book's equations (8.5); the API's default is enforce.
  JointLimitMode joint_limits = JointLimitMode::kIgnore;
  double restitution = 0;      // stop restitution e in [0, 1]: 0 inelastic, 1 elastic
  int max_events = 1000;       // events kept (>= 0); the rest are counted in events_dropped
  ProgressFunction progress;   // optional
  int progress_every = 1000;   // >= 1
  // Contact (core/contact.hpp): null or a null detector = no contact. Needs
  // integrator = semi_implicit_euler and a robot without mimic joints (InvalidArgument otherwise).
  const ContactSettings* contact = nullptr;
};

// A contact pair starts or stops touching: the first state of a run of states at which the two
// have an active contact (ContactStep::forces: a normal force > 0, or touching), and the first state after it.
struct ContactEvent {
  int step = 0;
  double t = 0;
  bool begin = true;                               // contact_begin | contact_end
  int body = 0, other_body = -1, other = kGround;  // as ContactPoint
};

// Something a run met that deserves a look, once per kind: `step` is the first, `count` the
// number of steps it happened at. Kinds: "penetration" (deeper than the warning depth),
// "contact_not_converged" (the solver's sweeps ran out).
struct SimulationWarning {
  std::string kind;
  int step = 0;
  int count = 0;
  std::string detail;
};

enum class LimitEventKind { kPosition, kEffort, kVelocity };
// "position_limit" | "effort_limit" | "velocity_limit"
const char* LimitEventKindName(LimitEventKind kind);

// A joint meets a limit: the first step of each run of consecutive steps it does so.
//   position_limit: the state `step` (t = step dt) is on a stop: the step before it crossed the
//                   limit (enforce: it was clamped and the impulse applied; ignore: it is past).
//   effort_limit:   the torque of step `step` exceeded the effort limit (enforce: saturated).
//   velocity_limit: |qd| at state `step` exceeds the velocity limit.
struct LimitEvent {
  int step = 0;
  double t = 0;
  int joint = 0;
  LimitEventKind kind = LimitEventKind::kPosition;
};

enum class SimulationStatus {
  kDone,             // every step taken
  kDiverged,         // the state, qdd or E became non-finite (or the dynamics failed at an extreme state)
  kSingular,         // M(q) is singular at a finite state (a moving subtree without mass)
  kNonFiniteTorque,  // the torque function returned a non-finite value
  kCancelled,        // the progress function returned false
  kContactFailed,    // a penetration deeper than fail_penetration, or the contact solver failed
};
// "done" | "diverged" | "singular_mass_matrix" | "non_finite_torque" | "cancelled" | "contact_failed"
const char* SimulationStatusName(SimulationStatus status);

// The scale-aware regularity test of a mass matrix (what a simulation reads as "singular"):
// M = L^T D L eliminated from the last coordinate to the first (for a tree numbered parents
// first, the ABA's order), so that D_i is the articulated inertia about joint i's axis,
// S_i^T IA_i S_i, and M_ii = S_i^T Ic_i S_i the inertia of the subtree joint i moves about its
// own axis. Regular when every D_i > 1e-12 M_ii: each joint is measured against its own
// subtree, not against the largest entry of M, so a light body far from the base (where M of
// the arm is huge) is not taken for a massless one. A zero or non-finite pivot is singular.
bool MassMatrixRegular(MatrixXd M);

struct SimulationResult {
  std::vector<double> t;       // recorded times (s), t[0] = 0
  // rows = records, cols = n; q.row(0) = q0; row k = state after k * record_every steps.
  // qdd.row(k) and tau.row(k) are the acceleration and the applied torque at that state
  // (tau = the torque function's value after effort saturation, before damping/friction).
  MatrixXd q, qd, qdd, tau;
  std::vector<double> energy;  // kinetic + potential (J) at each record
  MatrixXd momentum;           // floating runs: rows = records, cols = 6 (h_G = (k_G, l_G)); else empty
  // ok = (status == kDone). Otherwise the run stopped at step failed_step (0-based) and message
  // says why (diverged: with the step, the time and the energy before); the records computed
  // until then are kept. energy_before_failure: E at the last finite state (J).
  bool ok = true;
  SimulationStatus status = SimulationStatus::kDone;
  int failed_step = -1;
  std::string message;
  // diverged: what blew up (the fastest joint at the last evaluated state, with q and qd) and
  // what would help this run (a smaller dt; a higher-order integrator than the one in use;
  // joint_limits enforce when they were ignored). Empty otherwise.
  std::string failed_quantity, advice;
  double energy_before_failure = 0;
  std::vector<LimitEvent> events;  // in step order, at most max_events
  int events_dropped = 0;          // events beyond max_events
  // joint_limits = ignore: the joints of q0 outside their position limits (enforce rejects them)
  std::vector<LimitViolation> initial_violations;
  EnergyBalance energy_balance;    // over the steps taken
  // With contact: per record the number of active contacts (a normal force > 0, or touching) of the step
  // taken from it (the last record: those its state would have); record_contacts: each
  // record's solved contacts; the begin/end events of each pair; the warnings.
  std::vector<int> contacts_active;
  std::vector<std::vector<ContactForce>> contacts;
  std::vector<ContactEvent> contact_events;  // at most max_events (the rest in events_dropped)
  std::vector<SimulationWarning> warnings;
};

// Simulates `options.steps` steps from (q0, qd0). An empty `torque` means tau = 0.
// Throws InvalidArgument naming q0 ("q"; also a joint of q0 outside its limits under enforce,
// naming the joint), qd0 ("qd"), "dt", "steps", "record_every", "gravity", "f_tip", "tip_frame",
// "restitution", "max_events", "progress_every", and "tau" (a torque of the wrong size).
SimulationResult Simulate(const Model& model, Data& data, VecIn q0, VecIn qd0, const SimulationOptions& options,
                          const TorqueFunction& torque);

// The same for a robot with mimic joints (core/joint_coupling.hpp): q0, qd0, tau and every
// record are over the independent coordinates (n = coupling.dof()); the dynamics are the
// coupled ones (core/coupled_dynamics.hpp: qdd = (G^T M_full G)^-1 (tau_applied - G^T b_full),
// by Cholesky for either `dynamics` method; the energy is the full tree's at
// q_full = G q + o, qd_full = G qd). The limits, damping and friction of each coordinate are
// those of CoordinateJoints(model, coupling): every joint's own position limits hold through the
// coupling, the independent joint's effort limit saturates tau_a, and the full joints' damping
// and friction act as G^T of theirs. Events name coordinates (index a). With the identity
// coupling this is Simulate(model, data.full, ...). Throws as Simulate, and InvalidArgument
// ("coupling") when model, coupling and data do not belong together.
SimulationResult Simulate(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q0, VecIn qd0,
                          const SimulationOptions& options, const TorqueFunction& torque);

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
