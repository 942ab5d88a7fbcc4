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

}  // namespace chaindyn
