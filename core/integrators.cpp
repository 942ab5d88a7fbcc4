#include "core/integrators.hpp"

#include "core/checks.hpp"
#include "core/floating_base.hpp"
#include "core/se3.hpp"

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

Rk4Workspace::Rk4Workspace(int nq, int nv)
    : k1q(nv), k1v(nv), k2q(nv), k2v(nv), k3q(nv), k3v(nv), k4q(nv), k4v(nv), qtmp(nq), vtmp(nv) {}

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

namespace {

void CheckGroupStep(const Model& model, Eigen::Index nq, Eigen::Index nqd, Eigen::Index nqdd, double dt) {
  if (nq != model.nq())
    throw InvalidArgument("q", "q has " + std::to_string(nq) + " entries; the robot takes " + std::to_string(model.nq()));
  if (nqd != model.nv())
    throw InvalidArgument("qd", "qd has " + std::to_string(nqd) + " entries; the robot takes " + std::to_string(model.nv()));
  if (nqdd != model.nv())
    throw InvalidArgument("qdd",
                          "qdd has " + std::to_string(nqdd) + " entries; the robot takes " + std::to_string(model.nv()));
  CheckTimeStep(dt);
}

// xi' for T = T_0 exp([xi]) moving with the body twist V: T^-1 Tdot = dexp_{-xi}(xi') = V, so
//   xi' = dexp^-1_{-xi}(V) = V + 1/2 [ad_xi] V + 1/12 [ad_xi]^2 V
// on the root's six entries (the next term, -1/720 [ad_xi]^4 V, is of order 5 in dt); the
// joints' entries pass through.
void DexpInv(const Vector6d& xi, VecIn v, Eigen::Ref<VectorXd> out) {
  out = v;
  const Vector6d V = v.head<6>();
  const Vector6d a1 = ad(xi, V);
  out.head<6>() = V + 0.5 * a1 + (1.0 / 12) * ad(xi, a1);
}

}  // namespace

void EulerStep(const Model& model, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, VecIn qdd, double dt) {
  if (!model.floating) return EulerStep(q, qd, qdd, dt);
  CheckGroupStep(model, q.size(), qd.size(), qdd.size(), dt);
  // T <- T exp([V dt + 1/2 Vdot dt^2]) (joints: q + qd dt + 1/2 qdd dt^2);  qd <- qd + qdd dt
  const VectorXd dq = dt * qd + (0.5 * dt * dt) * qdd;
  IntegrateConfiguration(model, q, dq, q);
  qd += dt * qdd;
}

void SemiImplicitEulerStep(const Model& model, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, VecIn qdd,
                           double dt) {
  if (!model.floating) return SemiImplicitEulerStep(q, qd, qdd, dt);
  CheckGroupStep(model, q.size(), qd.size(), qdd.size(), dt);
  // qd <- qd + qdd dt;  T <- T exp([V_new dt])
  qd += dt * qdd;
  const VectorXd dq = dt * qd;
  IntegrateConfiguration(model, q, dq, q);
}

bool Rk4Step(const Model& model, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, VecIn qdd, double t, double dt,
             StateDerivative& f, Rk4Workspace& w) {
  if (!model.floating) return Rk4Step(q, qd, qdd, t, dt, f, w);
  CheckGroupStep(model, q.size(), qd.size(), qdd.size(), dt);
  if (w.qtmp.size() != q.size() || w.k1q.size() != qd.size())
    throw InvalidArgument("workspace", "the RK4 workspace is not sized for this robot (Rk4Workspace(nq, nv))");
  // Runge-Kutta-Munthe-Kaas: stage s at T_0 exp([xi_s]), xi_s = c_s dt k_{s-1};
  // k_s = dexp^-1_{xi_s}(V_s) (joints: their rates), a_s = qdd at the stage
  w.k1q = qd;  // dexp^-1_0 = identity
  w.k1v = qdd;
  const auto stage = [&](double c, const VectorXd& kq, const VectorXd& kv, VectorXd& out_q, VectorXd& out_v) {
    const VectorXd dxi = (c * dt) * kq;
    IntegrateConfiguration(model, q, dxi, w.qtmp);
    w.vtmp = qd + (c * dt) * kv;
    if (!f.Acceleration(t + c * dt, w.qtmp, w.vtmp, out_v)) return false;
    DexpInv(dxi.head<6>(), w.vtmp, out_q);
    return true;
  };
  if (!stage(0.5, w.k1q, w.k1v, w.k2q, w.k2v)) return false;
  if (!stage(0.5, w.k2q, w.k2v, w.k3q, w.k3v)) return false;
  if (!stage(1.0, w.k3q, w.k3v, w.k4q, w.k4v)) return false;
  const VectorXd dq = (dt / 6) * (w.k1q + 2 * w.k2q + 2 * w.k3q + w.k4q);
  IntegrateConfiguration(model, q, dq, q);
  qd += (dt / 6) * (w.k1v + 2 * w.k2v + 2 * w.k3v + w.k4v);
  return true;
}

bool Step(const Model& model, Integrator integrator, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, VecIn qdd,
          double t, double dt, StateDerivative& f, Rk4Workspace& w) {
  switch (integrator) {
    case Integrator::kEuler: EulerStep(model, q, qd, qdd, dt); return true;
    case Integrator::kSemiImplicitEuler: SemiImplicitEulerStep(model, q, qd, qdd, dt); return true;
    case Integrator::kRK4: return Rk4Step(model, q, qd, qdd, t, dt, f, w);
  }
  throw InvalidArgument("integrator", "unknown integrator");
}

}  // namespace chaindyn
