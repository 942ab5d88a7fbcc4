#include "core/integrators.hpp"

#include "core/checks.hpp"

namespace chaindyn {

Integrator ParseIntegrator(const std::string& name) {
  if (name == "euler") return Integrator::kEuler;
  if (name == "semi_implicit_euler") return Integrator::kSemiImplicitEuler;
  if (name == "rk4") return Integrator::kRK4;
  throw InvalidArgument("integrator", "integrator '" + name +
                                          "' is unknown (expected \"euler\", \"semi_implicit_euler\" or \"rk4\")");
}

const char* IntegratorName(Integrator integrator) {
  switch (integrator) {
    case Integrator::kEuler: return "euler";
    case Integrator::kSemiImplicitEuler: return "semi_implicit_euler";
    case Integrator::kRK4: return "rk4";
  }
  return "unknown";
}

namespace {
void CheckStep(Eigen::Index nq, Eigen::Index nqd, Eigen::Index nqdd, double dt) {
  if (nqd != nq)
    throw InvalidArgument("qd", "qd has " + std::to_string(nqd) + " entries, q has " + std::to_string(nq));
  if (nqdd != nq)
    throw InvalidArgument("qdd", "qdd has " + std::to_string(nqdd) + " entries, q has " + std::to_string(nq));
  CheckTimeStep(dt);
}
}  // namespace

void EulerStep(Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, VecIn qdd, double dt) {
  CheckStep(q.size(), qd.size(), qdd.size(), dt);
  // q <- q + qd dt + 1/2 qdd dt^2   (uses qd before its update)
  q += dt * qd + (0.5 * dt * dt) * qdd;
  // qd <- qd + qdd dt
  qd += dt * qdd;
}

void SemiImplicitEulerStep(Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, VecIn qdd, double dt) {
  CheckStep(q.size(), qd.size(), qdd.size(), dt);
  // qd <- qd + qdd dt;  q <- q + qd_new dt
  qd += dt * qdd;
  q += dt * qd;
}

Rk4Workspace::Rk4Workspace(int n)
    : k1q(n), k1v(n), k2q(n), k2v(n), k3q(n), k3v(n), k4q(n), k4v(n), qtmp(n), vtmp(n) {}

bool Rk4Step(Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, VecIn qdd, double t, double dt, StateDerivative& f,
             Rk4Workspace& w) {
  CheckStep(q.size(), qd.size(), qdd.size(), dt);
  if (w.k1q.size() != q.size())
    throw InvalidArgument("workspace", "the RK4 workspace has " + std::to_string(w.k1q.size()) + " entries, q has " +
                                           std::to_string(q.size()));
  // k1 = f(t, x) = (qd, qdd)
  w.k1q = qd;
  w.k1v = qdd;
  // k2 = f(t + dt/2, x + dt/2 k1)
  w.qtmp = q + (0.5 * dt) * w.k1q;
  w.vtmp = qd + (0.5 * dt) * w.k1v;
  if (!f.Acceleration(t + 0.5 * dt, w.qtmp, w.vtmp, w.k2v)) return false;
  w.k2q = w.vtmp;
  // k3 = f(t + dt/2, x + dt/2 k2)
  w.qtmp = q + (0.5 * dt) * w.k2q;
  w.vtmp = qd + (0.5 * dt) * w.k2v;
  if (!f.Acceleration(t + 0.5 * dt, w.qtmp, w.vtmp, w.k3v)) return false;
  w.k3q = w.vtmp;
  // k4 = f(t + dt, x + dt k3)
  w.qtmp = q + dt * w.k3q;
  w.vtmp = qd + dt * w.k3v;
  if (!f.Acceleration(t + dt, w.qtmp, w.vtmp, w.k4v)) return false;
  w.k4q = w.vtmp;
  // x <- x + dt/6 (k1 + 2 k2 + 2 k3 + k4)
  q += (dt / 6) * (w.k1q + 2 * w.k2q + 2 * w.k3q + w.k4q);
  qd += (dt / 6) * (w.k1v + 2 * w.k2v + 2 * w.k3v + w.k4v);
  return true;
}

bool Step(Integrator integrator, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, VecIn qdd, double t, double dt,
          StateDerivative& f, Rk4Workspace& w) {
  switch (integrator) {
    case Integrator::kEuler: EulerStep(q, qd, qdd, dt); return true;
    case Integrator::kSemiImplicitEuler: SemiImplicitEulerStep(q, qd, qdd, dt); return true;
    case Integrator::kRK4: return Rk4Step(q, qd, qdd, t, dt, f, w);
  }
  throw InvalidArgument("integrator", "unknown integrator");
}

}  // namespace chaindyn
