// chaindyn/core/integrators.hpp — time steppers for the joint state (q, qd)
// (Modern Robotics 8.5, "Forward Dynamics of Open Chains" / numerical integration).
//
// Given the forward dynamics qdd = f(q, qd, tau), one step of length dt (s) advances the state.
//   kEuler              (book 8.5, first-order Euler written with the acceleration term):
//                         q  <- q + qd dt + 1/2 qdd dt^2
//                         qd <- qd + qdd dt
//                       NOTE: the book's code library (EulerStep) uses q <- q + qd dt; this
//                       project follows the step as the book's text writes it, with the 1/2 qdd dt^2 term, which is
//                       exact for a constant acceleration over the step. Both are first order.
//   kSemiImplicitEuler  (symplectic Euler):   qd <- qd + qdd dt;  q <- q + qd_new dt
//   kRK4                classic 4th-order Runge-Kutta on x = (q, qd), xdot = (qd, qdd(t, q, qd)):
//                         k1 = f(t, x), k2 = f(t + dt/2, x + dt/2 k1), k3 = f(t + dt/2, x + dt/2 k2),
//                         k4 = f(t + dt, x + dt k3),  x <- x + dt/6 (k1 + 2 k2 + 2 k3 + k4)
// Euler and semi-implicit Euler use the acceleration at the start of the step only; RK4 asks a
// StateDerivative for three more (at its stages). Step() is the one dispatch Simulate uses.
// Units: q (rad | m), qd (rad/s | m/s), qdd (rad/s^2 | m/s^2); all (n x 1); dt (s).
//
// On a floating model (core/floating_base.hpp: q has nq = n + 7 entries, qd and qdd nv = n + 6)
// the same steps are carried onto the configuration group, T_sb in SE(3) and the joints in R^n;
// q (+) dq is IntegrateConfiguration: T_sb exp([dq_root]), joints + dq_joints:
//   kEuler              q <- q (+) (qd dt + 1/2 qdd dt^2),         qd <- qd + qdd dt
//                       (T_{k+1} = T_k exp([V_b dt + 1/2 Vdot_b dt^2]), V_{k+1} = V_b + Vdot_b dt)
//   kSemiImplicitEuler  qd <- qd + qdd dt,                         q <- q (+) qd_new dt
//   kRK4                Runge-Kutta-Munthe-Kaas of order 4: the root moves as T_0 exp([xi]), with
//                       T^-1 Tdot = V_b gives xi' = dexp^-1_{-xi}(V_b) = V_b + 1/2 [ad_xi] V_b +
//                       1/12 [ad_xi]^2 V_b (the next term is of order 5); the classic RK4 tableau
//                       on (xi, joints, qd):
//                         stage s: xi_s = c_s dt k_{s-1}, state T_0 exp([xi_s]), qd_s = qd + c_s dt a_{s-1},
//                                  k_s = dexp^-1_{xi_s}(V_b,s) (joints: their rates), a_s = qdd(stage)
//                         q <- q (+) dt/6 (k1 + 2 k2 + 2 k3 + k4),  qd <- qd + dt/6 (a1 + 2 a2 + 2 a3 + a4)
// so the quaternion stays unit (to rounding, renormalised every step) whatever the step.
#pragma once

#include <string>

#include "core/model.hpp"

namespace chaindyn {

enum class Integrator { kEuler, kSemiImplicitEuler, kRK4 };

// "euler" | "semi_implicit_euler" | "rk4"; anything else throws InvalidArgument("integrator", ...).
Integrator ParseIntegrator(const std::string& name);
// The inverse of ParseIntegrator.
const char* IntegratorName(Integrator integrator);

// One Euler step in place:  q += qd dt + 1/2 qdd dt^2;  qd += qdd dt   (q, qd, qdd: n x 1).
// Unchecked except for sizes (throws InvalidArgument naming qd / qdd / dt).
void EulerStep(Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, VecIn qdd, double dt);

// One semi-implicit (symplectic) Euler step in place:  qd += qdd dt;  q += qd dt.
void SemiImplicitEulerStep(Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, VecIn qdd, double dt);

// The acceleration qdd(t, q, qd) of a second-order system, for the RK4 stages. Acceleration()
// fills qdd (n x 1, already sized) and returns false if it cannot (the step is then abandoned).
class StateDerivative {
 public:
  virtual ~StateDerivative() = default;
  virtual bool Acceleration(double t, const VectorXd& q, const VectorXd& qd, VectorXd& qdd) = 0;
};

// The stage vectors of one RK4 step (n x 1 each), sized once so that a step does not allocate.
struct Rk4Workspace {
  explicit Rk4Workspace(int n);
  // For a floating model: qtmp has nq entries, the rest nv (the stages are velocities).
  Rk4Workspace(int nq, int nv);
  VectorXd k1q, k1v, k2q, k2v, k3q, k3v, k4q, k4v, qtmp, vtmp;
};

// One classic RK4 step in place from (t, q, qd), given qdd = f(t, q, qd) at its start (the
// stage k1, already computed by the caller). Returns false, leaving q and qd unchanged, if a
// stage's Acceleration() returns false. Unchecked except for sizes and dt (as EulerStep).
bool Rk4Step(Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, VecIn qdd, double t, double dt, StateDerivative& f,
             Rk4Workspace& w);

// One step of `integrator` (Euler, semi-implicit Euler or RK4) from (t, q, qd) with qdd the
// acceleration at the start; f and w are used by RK4 only. Returns Rk4Step's verdict (true for
// the Euler steps).
bool Step(Integrator integrator, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, VecIn qdd, double t, double dt,
          StateDerivative& f, Rk4Workspace& w);

// The same three steps on the model's configuration space: for a fixed model exactly the ones
// above; for a floating one on the group, as described at the top (q: nq, qd and qdd: nv).
// Throws InvalidArgument naming q, qd, qdd or dt on a size mismatch.
void EulerStep(const Model& model, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, VecIn qdd, double dt);
void SemiImplicitEulerStep(const Model& model, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, VecIn qdd, double dt);
bool Rk4Step(const Model& model, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, VecIn qdd, double t, double dt,
             StateDerivative& f, Rk4Workspace& w);
bool Step(const Model& model, Integrator integrator, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, VecIn qdd,
          double t, double dt, StateDerivative& f, Rk4Workspace& w);

}  // namespace chaindyn
