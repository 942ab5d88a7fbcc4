#include "core/control.hpp"

#include <cmath>

#include "core/checks.hpp"
#include "core/inverse_dynamics.hpp"

namespace chaindyn {

namespace {

void CheckGain(const char* name, double k) {
  if (!(k >= 0) || !std::isfinite(k)) throw InvalidArgument(name, std::string(name) + " must be finite and >= 0");
}

void CheckGains(double Kp, double Ki, double Kd) {
  CheckGain("Kp", Kp);
  CheckGain("Ki", Ki);
  CheckGain("Kd", Kd);
}

// Validates g and resolves the tip frame the recursion needs (no tip wrench is applied).
int CheckGravity(const Model& model, const Vector3d& gravity) {
  Loads loads;
  loads.gravity = gravity;
  return detail::CheckLoads(model, loads);
}

// tau = InverseDynamics(q, qd, a) with a = qdd_d + Kp e + Ki (eint + e) + Kd edot. Unchecked.
void ComputedTorqueUnchecked(const Model& model, Data& data, VecIn q, VecIn qd, VecIn eint, const Vector3d& gravity,
                             VecIn q_d, VecIn qd_d, VecIn qdd_d, double Kp, double Ki, double Kd, int tip) {
  for (int i = 0; i < model.dof(); ++i) {
    const double e = q_d[i] - q[i], edot = qd_d[i] - qd[i];
    // a_i = qdd_d,i + Kp e_i + Ki (eint_i + e_i) + Kd edot_i   (book code library)
    data.ctrl_a[i] = qdd_d[i] + Kp * e + Ki * (eint[i] + e) + Kd * edot;
  }
  // tau = M~(q) a + h~(q, qd): one Newton-Euler pass
  detail::Rnea(model, data, q, qd, data.ctrl_a, gravity, Vector6d::Zero(), tip, nullptr);
}

// tau = Kp e + Ki eint + Kd edot [+ g(q)]. Unchecked.
void PIDUnchecked(const Model& model, Data& data, VecIn q, VecIn qd, VecIn eint, VecIn q_d, VecIn qd_d, double Kp,
                  double Ki, double Kd, bool gravity_compensation, const Vector3d& gravity, int tip) {
  if (gravity_compensation) {
    // g(q) = InverseDynamics(q, 0, 0) without a tip wrench
    data.zeros.setZero();
    detail::Rnea(model, data, q, data.zeros, data.zeros, gravity, Vector6d::Zero(), tip, nullptr);
  } else {
    data.tau.setZero();
  }
  for (int i = 0; i < model.dof(); ++i)
    data.tau[i] += Kp * (q_d[i] - q[i]) + Ki * eint[i] + Kd * (qd_d[i] - qd[i]);
}

}  // namespace

const VectorXd& ComputedTorque(const Model& model, Data& data, VecIn q, VecIn qd, VecIn eint,
                               const Vector3d& gravity, VecIn q_d, VecIn qd_d, VecIn qdd_d, double Kp, double Ki,
                               double Kd) {
  const int n = model.dof();
  CheckJointVector("q", q, n);
  CheckJointVector("qd", qd, n);
  CheckJointVector("eint", eint, n);
  CheckJointVector("q_d", q_d, n);
  CheckJointVector("qd_d", qd_d, n);
  CheckJointVector("qdd_d", qdd_d, n);
  CheckGains(Kp, Ki, Kd);
  const int tip = CheckGravity(model, gravity);
  ComputedTorqueUnchecked(model, data, q, qd, eint, gravity, q_d, qd_d, qdd_d, Kp, Ki, Kd, tip);
  return data.tau;
}

const VectorXd& PIDTorque(const Model& model, Data& data, VecIn q, VecIn qd, VecIn eint, VecIn q_d, VecIn qd_d,
                          double Kp, double Ki, double Kd, bool gravity_compensation, const Vector3d& gravity) {
  const int n = model.dof();
  CheckJointVector("q", q, n);
  CheckJointVector("qd", qd, n);
  CheckJointVector("eint", eint, n);
  CheckJointVector("q_d", q_d, n);
  CheckJointVector("qd_d", qd_d, n);
  CheckGains(Kp, Ki, Kd);
  const int tip = CheckGravity(model, gravity);
  PIDUnchecked(model, data, q, qd, eint, q_d, qd_d, Kp, Ki, Kd, gravity_compensation, gravity, tip);
  return data.tau;
}

const VectorXd& PDTorque(const Model& model, Data& data, VecIn q, VecIn qd, VecIn q_d, VecIn qd_d, double Kp,
                         double Kd, bool gravity_compensation, const Vector3d& gravity) {
  data.ctrl_a.setZero();  // eint = 0
  return PIDTorque(model, data, q, qd, data.ctrl_a, q_d, qd_d, Kp, 0.0, Kd, gravity_compensation, gravity);
}

ControllerKind ParseControllerKind(const std::string& name) {
  if (name == "computed_torque") return ControllerKind::kComputedTorque;
  if (name == "pd") return ControllerKind::kPD;
  if (name == "pid") return ControllerKind::kPID;
  throw InvalidArgument("controller",
                        "controller must be \"computed_torque\", \"pd\" or \"pid\", got \"" + name + "\"");
}

const char* ControllerKindName(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::kComputedTorque: return "computed_torque";
    case ControllerKind::kPD: return "pd";
    case ControllerKind::kPID: return "pid";
  }
  return "unknown";
}

ControlResult SimulateControl(const Model& model, Data& data, VecIn q0, VecIn qd0, const ReferenceFunction& reference,
                              const ControlOptions& options) {
  const int n = model.dof();
  CheckJointVector("q", q0, n);
  CheckJointVector("qd", qd0, n);
  if (!reference) throw InvalidArgument("reference", "reference is empty");
  CheckGains(options.Kp, options.Ki, options.Kd);
  const Model& cmodel = options.controller_model ? *options.controller_model : model;
  if (cmodel.dof() != n)
    throw InvalidArgument("controller_model", "controller_model has " + std::to_string(cmodel.dof()) +
                                                  " joints, the robot has " + std::to_string(n));
  const Vector3d gtilde = options.controller_gravity.value_or(options.simulation.loads.gravity);
  const int tip = CheckGravity(cmodel, gtilde);
  const double Kp = options.Kp, Ki = options.Ki, Kd = options.Kd;
  const ControllerKind kind = options.controller;

  // Controller state, allocated once: its own workspace, the reference, the error integral.
  Data cdata(cmodel);
  VectorXd q_d = VectorXd::Zero(n), qd_d = VectorXd::Zero(n), qdd_d = VectorXd::Zero(n);
  VectorXd eint = VectorXd::Zero(n), e_prev = VectorXd::Zero(n);
  double t_prev = 0;
  bool started = false;

  const TorqueFunction torque = [&](double t, const VectorXd& q, const VectorXd& qd, VectorXd& tau) {
    // eint(t) = integral_0^t e dt: left Riemann sum over the request times (non-decreasing)
    if (started && t > t_prev) eint += (t - t_prev) * e_prev;
    reference(t, q_d, qd_d, qdd_d);
    switch (kind) {
      case ControllerKind::kComputedTorque:
        ComputedTorqueUnchecked(cmodel, cdata, q, qd, eint, gtilde, q_d, qd_d, qdd_d, Kp, Ki, Kd, tip);
        break;
      case ControllerKind::kPD:
        PIDUnchecked(cmodel, cdata, q, qd, eint, q_d, qd_d, Kp, 0.0, Kd, options.gravity_compensation, gtilde, tip);
        break;
      case ControllerKind::kPID:
        PIDUnchecked(cmodel, cdata, q, qd, eint, q_d, qd_d, Kp, Ki, Kd, options.gravity_compensation, gtilde, tip);
        break;
    }
    tau = cdata.tau;
    if (kind == ControllerKind::kComputedTorque && options.simulation.joint_friction) {
      // + damping~ qd + friction~ sign(qd): cancels the joint friction the plant applies
      for (int i = 0; i < n; ++i) {
        const Joint& j = cmodel.joints[i];
        if (j.damping == 0 && j.friction == 0) continue;
        tau[i] += j.damping * qd[i] + j.friction * (qd[i] > 0 ? 1.0 : (qd[i] < 0 ? -1.0 : 0.0));
      }
    }
    if (!started || t >= t_prev) {
      e_prev = q_d - q;
      t_prev = t;
      started = true;
    }
  };

  ControlResult result;
  result.simulation = Simulate(model, data, q0, qd0, options.simulation, torque);

  // The reference and the tracking error at the recorded times.
  const SimulationResult& sim = result.simulation;
  const int records = static_cast<int>(sim.t.size());
  result.q_ref.resize(records, n);
  result.qd_ref.resize(records, n);
  result.error.resize(records, n);
  for (int k = 0; k < records; ++k) {
    reference(sim.t[k], q_d, qd_d, qdd_d);
    result.q_ref.row(k) = q_d.transpose();
    result.qd_ref.row(k) = qd_d.transpose();
    result.error.row(k) = q_d.transpose() - sim.q.row(k);
  }
  result.max_error = records > 0 ? result.error.cwiseAbs().maxCoeff() : 0.0;
  result.eint = eint;
  return result;
}

ControlResult SimulateControl(const Model& model, Data& data, VecIn q0, VecIn qd0,
                              const QuinticJointTrajectory& reference, const ControlOptions& options) {
  if (reference.dof() != model.dof())
    throw InvalidArgument("reference", "the reference trajectory has " + std::to_string(reference.dof()) +
                                           " joints, the robot has " + std::to_string(model.dof()));
  return SimulateControl(
      model, data, q0, qd0,
      [&reference](double t, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, Eigen::Ref<VectorXd> qdd) {
        reference.Evaluate(t, q, qd, qdd);
      },
      options);
}

}  // namespace chaindyn
