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
#pragma once

#include <string>

#include "core/types.hpp"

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

}  // namespace chaindyn
