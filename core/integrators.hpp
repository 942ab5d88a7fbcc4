// chaindyn/core/integrators.hpp — time steppers for the joint state (q, qd)
// (Modern Robotics 8.5, "Forward Dynamics of Open Chains" / numerical integration).
//
// Given the forward dynamics qdd = f(q, qd, tau), one step of length dt (s) advances the state.
//   kEuler              (book 8.5, first-order Euler written with the acceleration term):
//                         q  <- q + qd dt + 1/2 qdd dt^2
//                         qd <- qd + qdd dt
//                       NOTE: the book's code library (EulerStep) uses q <- q + qd dt; this
//                       project follows the brief's rule with the 1/2 qdd dt^2 term, which is
//                       exact for a constant acceleration over the step. Both are first order.
//   kSemiImplicitEuler  (symplectic Euler):   qd <- qd + qdd dt;  q <- q + qd_new dt
//   kRK4                classic 4th-order Runge-Kutta on x = (q, qd), xdot = (qd, qdd(q, qd)).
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

}  // namespace chaindyn
