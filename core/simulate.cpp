#include "core/simulate.hpp"

#include <cmath>
#include <string>

#include "core/checks.hpp"
#include "core/energy.hpp"
#include "core/forward_dynamics.hpp"
#include "core/inverse_dynamics.hpp"

namespace chaindyn {

namespace {

// One evaluation of the simulated dynamics at (t, q, qd):
//   tau = torque(t, q, qd);  tau_applied = tau - damping qd - friction sign(qd);
//   data.qdd = ABA(q, qd, tau_applied).
// Returns false (and sets `why`) if tau or qdd is not finite or M(q) is singular.
class Dynamics {
 public:
  Dynamics(const Model& model, Data& data, const SimulationOptions& opt, const TorqueFunction& torque, int tip)
      : model_(model), data_(data), opt_(opt), torque_(torque), tip_(tip) {}

  bool Eval(double t, const VectorXd& q, const VectorXd& qd, std::string& why) {
    const int n = model_.dof();
    VectorXd& tau = data_.sim_tau;
    if (tau.size() != n) tau.resize(n);
    tau.setZero();
    if (torque_) torque_(t, q, qd, tau);
    if (tau.size() != n)
      throw InvalidArgument("tau", "the torque function returned " + std::to_string(tau.size()) +
                                       " entries, the robot has " + std::to_string(n) + " joints");
    if (!tau.allFinite()) {
      why = "tau is not finite at t = " + std::to_string(t) + " s";
      return false;
    }
    // tau_applied = tau - damping qd - friction sign(qd)   (sign(0) = 0)
    VectorXd& tau_applied = data_.tau_total;
    tau_applied = tau;
    if (opt_.joint_friction) {
      for (int i = 0; i < n; ++i) {
        const Joint& j = model_.joints[i];
        const double s = qd[i] > 0 ? 1.0 : (qd[i] < 0 ? -1.0 : 0.0);
        tau_applied[i] -= j.damping * qd[i] + j.friction * s;
      }
    }
    try {
      detail::Aba(model_, data_, q, qd, tau_applied, opt_.loads.gravity, opt_.loads.f_tip, tip_);
    } catch (const NumericalError& e) {
      why = e.what();
      return false;
    }
    if (!data_.qdd.allFinite()) {
      why = "qdd is not finite at t = " + std::to_string(t) + " s";
      return false;
    }
    return true;
  }

 private:
  const Model& model_;
  Data& data_;
  const SimulationOptions& opt_;
  const TorqueFunction& torque_;
  int tip_;
};

void CheckSimulationOptions(const SimulationOptions& opt) {
  CheckTimeStep(opt.dt);
  if (opt.steps < 0) throw InvalidArgument("steps", "steps must be >= 0 (got " + std::to_string(opt.steps) + ")");
  if (opt.record_every < 1)
    throw InvalidArgument("record_every", "record_every must be >= 1 (got " + std::to_string(opt.record_every) + ")");
}

}  // namespace

SimulationResult Simulate(const Model& model, Data& data, VecIn q0, VecIn qd0, const SimulationOptions& opt,
                          const TorqueFunction& torque) {
  const int n = model.dof();
  CheckJointVector("q", q0, n);
  CheckJointVector("qd", qd0, n);
  CheckSimulationOptions(opt);
  const int tip = detail::CheckLoads(model, opt.loads);

  SimulationResult res;
  const int records = opt.steps / opt.record_every + 1;
  res.t.reserve(records);
  res.energy.reserve(records);
  res.q.resize(records, n);
  res.qd.resize(records, n);
  res.qdd.resize(records, n);
  res.tau.resize(records, n);

  VectorXd& q = data.sim_q;
  VectorXd& qd = data.sim_qd;
  q = q0;
  qd = qd0;
  Dynamics dyn(model, data, opt, torque, tip);
  const double dt = opt.dt;
  int rec = 0;
  std::string why;

  for (int k = 0;; ++k) {
    const bool record = k % opt.record_every == 0;
    if (k == opt.steps && !record) break;
    const double t = k * dt;
    // derivative at the start of step k: qdd_k = FD(q_k, qd_k, tau(t_k, q_k, qd_k))
    if (!dyn.Eval(t, q, qd, why)) {
      res.ok = false;
      res.failed_step = k;
      res.message = "step " + std::to_string(k) + ": " + why;
      break;
    }
    if (record) {
      res.t.push_back(t);
      res.q.row(rec) = q.transpose();
      res.qd.row(rec) = qd.transpose();
      res.qdd.row(rec) = data.qdd.transpose();
      res.tau.row(rec) = data.sim_tau.transpose();
      // E = K + P from the twists and inertias the ABA just computed for (q_k, qd_k)
      res.energy.push_back(detail::EnergyAfterAba(model, data, opt.loads.gravity));
      ++rec;
    }
    if (k == opt.steps) break;

    bool ok = true;
    switch (opt.integrator) {
      case Integrator::kEuler:
        // q += qd dt + 1/2 qdd dt^2;  qd += qdd dt
        q += dt * qd + (0.5 * dt * dt) * data.qdd;
        qd += dt * data.qdd;
        break;
      case Integrator::kSemiImplicitEuler:
        // qd += qdd dt;  q += qd dt
        qd += dt * data.qdd;
        q += dt * qd;
        break;
      case Integrator::kRK4: {
        // x = (q, qd), xdot = (qd, qdd(t, q, qd)); classic Runge-Kutta:
        //   k1 = f(t, x), k2 = f(t + dt/2, x + dt/2 k1), k3 = f(t + dt/2, x + dt/2 k2),
        //   k4 = f(t + dt, x + dt k3),  x += dt/6 (k1 + 2 k2 + 2 k3 + k4)
        data.k1q = qd;
        data.k1v = data.qdd;
        data.qtmp = q + (0.5 * dt) * data.k1q;
        data.vtmp = qd + (0.5 * dt) * data.k1v;
        ok = dyn.Eval(t + 0.5 * dt, data.qtmp, data.vtmp, why);
        if (ok) {
          data.k2q = data.vtmp;
          data.k2v = data.qdd;
          data.qtmp = q + (0.5 * dt) * data.k2q;
          data.vtmp = qd + (0.5 * dt) * data.k2v;
          ok = dyn.Eval(t + 0.5 * dt, data.qtmp, data.vtmp, why);
        }
        if (ok) {
          data.k3q = data.vtmp;
          data.k3v = data.qdd;
          data.qtmp = q + dt * data.k3q;
          data.vtmp = qd + dt * data.k3v;
          ok = dyn.Eval(t + dt, data.qtmp, data.vtmp, why);
        }
        if (ok) {
          data.k4q = data.vtmp;
          data.k4v = data.qdd;
          q += (dt / 6) * (data.k1q + 2 * data.k2q + 2 * data.k3q + data.k4q);
          qd += (dt / 6) * (data.k1v + 2 * data.k2v + 2 * data.k3v + data.k4v);
        }
        break;
      }
    }
    if (ok && !(q.allFinite() && qd.allFinite())) {
      ok = false;
      why = "the state is not finite after the step";
    }
    if (!ok) {
      res.ok = false;
      res.failed_step = k;
      res.message = "step " + std::to_string(k) + ": " + why;
      break;
    }
  }

  if (rec < records) {  // stopped early: keep the records computed so far
    res.q.conservativeResize(rec, n);
    res.qd.conservativeResize(rec, n);
    res.qdd.conservativeResize(rec, n);
    res.tau.conservativeResize(rec, n);
  }
  return res;
}

namespace {
void CheckTrajectoryMatrix(const char* name, const MatrixXd& m, Eigen::Index rows, Eigen::Index cols) {
  if (m.rows() != rows || m.cols() != cols)
    throw InvalidArgument(name, std::string(name) + " is " + std::to_string(m.rows()) + " x " +
                                    std::to_string(m.cols()) + ", expected " + std::to_string(rows) + " x " +
                                    std::to_string(cols));
  if (!m.allFinite()) throw InvalidArgument(name, std::string(name) + " is not finite");
}
}  // namespace

MatrixXd InverseDynamicsTrajectory(const Model& model, Data& data, const MatrixXd& thetamat,
                                   const MatrixXd& dthetamat, const MatrixXd& ddthetamat, const Vector3d& g,
                                   const MatrixXd& Ftipmat) {
  const int n = model.dof();
  const Eigen::Index N = thetamat.rows();
  CheckTrajectoryMatrix("thetamat", thetamat, N, n);
  CheckTrajectoryMatrix("dthetamat", dthetamat, N, n);
  CheckTrajectoryMatrix("ddthetamat", ddthetamat, N, n);
  CheckTrajectoryMatrix("Ftipmat", Ftipmat, N, 6);
  CheckFinite3("g", g);
  const int tip = model.tip_frame < 0 ? 0 : model.tip_frame;
  MatrixXd taumat(N, n);
  VectorXd th(n), dth(n), ddth(n);
  for (Eigen::Index k = 0; k < N; ++k) {
    // taumat[k] = InverseDynamics(thetamat[k], dthetamat[k], ddthetamat[k], g, Ftipmat[k])
    th = thetamat.row(k).transpose();
    dth = dthetamat.row(k).transpose();
    ddth = ddthetamat.row(k).transpose();
    const Vector6d Ftip = Ftipmat.row(k).transpose();
    detail::Rnea(model, data, th, dth, ddth, g, Ftip, tip, nullptr);
    taumat.row(k) = data.tau.transpose();
  }
  return taumat;
}

void ForwardDynamicsTrajectory(const Model& model, Data& data, VecIn q0, VecIn qd0, const MatrixXd& taumat,
                               const Vector3d& g, const MatrixXd& Ftipmat, double dt, int intRes,
                               MatrixXd& thetamat, MatrixXd& dthetamat) {
  const int n = model.dof();
  CheckJointVector("thetalist", q0, n);
  CheckJointVector("dthetalist", qd0, n);
  const Eigen::Index N = taumat.rows();
  CheckTrajectoryMatrix("taumat", taumat, N, n);
  CheckTrajectoryMatrix("Ftipmat", Ftipmat, N, 6);
  CheckFinite3("g", g);
  CheckTimeStep(dt);
  if (intRes < 1) throw InvalidArgument("intRes", "intRes must be >= 1 (got " + std::to_string(intRes) + ")");
  const int tip = model.tip_frame < 0 ? 0 : model.tip_frame;

  thetamat.resize(N, n);
  dthetamat.resize(N, n);
  if (N == 0) return;
  VectorXd q = q0, qd = qd0, tau(n);
  thetamat.row(0) = q.transpose();
  dthetamat.row(0) = qd.transpose();
  const double h = dt / intRes;
  for (Eigen::Index k = 0; k + 1 < N; ++k) {
    tau = taumat.row(k).transpose();
    const Vector6d Ftip = Ftipmat.row(k).transpose();
    // intRes Euler substeps of dt / intRes under taumat[k], Ftipmat[k]
    for (int s = 0; s < intRes; ++s) {
      detail::Aba(model, data, q, qd, tau, g, Ftip, tip);
      EulerStep(q, qd, data.qdd, h);
    }
    if (!(q.allFinite() && qd.allFinite()))
      throw NumericalError("ForwardDynamicsTrajectory: the state is not finite at row " + std::to_string(k + 1));
    thetamat.row(k + 1) = q.transpose();
    dthetamat.row(k + 1) = qd.transpose();
  }
}

}  // namespace chaindyn
