#include "core/control.hpp"

#include <cmath>
#include <memory>

#include "core/checks.hpp"
#include "core/floating_base.hpp"
#include "core/coupled_dynamics.hpp"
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

namespace {

// The controller's own model of the robot (M~, h~, g~, its joints' damping and friction), on
// the same coordinates as the plant: without a coupling the tree's joints, with one the
// independent coordinates (core/coupled_dynamics.hpp: tau = G^T tau_full~).
class ControllerModel {
 public:
  ControllerModel(const Model& model, const JointCoupling* coupling, const Vector3d& gravity)
      : model_(model), coupling_(coupling && !coupling->identity() ? coupling : nullptr), data_(model),
        joints_(coupling_ ? CoordinateJoints(model, *coupling_) : model.joints), a_(VectorXd::Zero(dof())) {
    if (coupling_) cd_ = std::make_unique<CoupledData>(model, *coupling_);
    loads_.gravity = gravity;
    tip_ = CheckGravity(model, gravity);
  }
  int dof() const { return coupling_ ? coupling_->dof() : model_.dof(); }
  const std::vector<Joint>& joints() const { return joints_; }
  // The gravity the controller's model sees (a floating plant: g in the root frame, R_sb^T g).
  void SetGravity(const Vector3d& g) { loads_.gravity = g; }

  // tau = M~(q) a + h~(q, qd),  a = qdd_d + Kp e + Ki (eint + e) + Kd edot
  const VectorXd& ComputedTorque(VecIn q, VecIn qd, VecIn eint, VecIn q_d, VecIn qd_d, VecIn qdd_d, double Kp,
                                 double Ki, double Kd) {
    if (!coupling_) {
      ComputedTorqueUnchecked(model_, data_, q, qd, eint, loads_.gravity, q_d, qd_d, qdd_d, Kp, Ki, Kd, tip_);
      return data_.tau;
    }
    for (int i = 0; i < dof(); ++i) {
      const double e = q_d[i] - q[i], edot = qd_d[i] - qd[i];
      a_[i] = qdd_d[i] + Kp * e + Ki * (eint[i] + e) + Kd * edot;
    }
    return CoupledInverseDynamics(model_, *coupling_, *cd_, q, qd, a_, loads_);
  }
  // tau = Kp e + Ki eint + Kd edot [+ g~(q)]
  const VectorXd& PIDTorque(VecIn q, VecIn qd, VecIn eint, VecIn q_d, VecIn qd_d, double Kp, double Ki, double Kd,
                            bool gravity_compensation) {
    if (!coupling_) {
      PIDUnchecked(model_, data_, q, qd, eint, q_d, qd_d, Kp, Ki, Kd, gravity_compensation, loads_.gravity, tip_);
      return data_.tau;
    }
    VectorXd& tau = cd_->tau;
    if (gravity_compensation) CoupledGravityForces(model_, *coupling_, *cd_, q, loads_.gravity);
    else tau.setZero();
    for (int i = 0; i < dof(); ++i) tau[i] += Kp * (q_d[i] - q[i]) + Ki * eint[i] + Kd * (qd_d[i] - qd[i]);
    return tau;
  }

 private:
  const Model& model_;
  const JointCoupling* coupling_;  // nullptr: no coupling
  Data data_;
  std::unique_ptr<CoupledData> cd_;
  std::vector<Joint> joints_;      // the coordinates: damping~, friction~
  VectorXd a_;
  Loads loads_;
  int tip_ = -1;
};

// SimulateControl on the model's joints (coupling nullptr) or on a coupling's coordinates.
ControlResult SimulateControlOn(const Model& model, const JointCoupling* coupling, Data& data, CoupledData* coupled,
                                VecIn q0, VecIn qd0, const ReferenceFunction& reference, const ControlOptions& options) {
  const int n = coupling ? coupling->dof() : model.dof();
  // A floating plant (core/floating_base.hpp): the controller acts on the joints with the fixed
  // variant of its model, the root held where it is and gravity seen in the root frame
  // (R_sb^T g): the joint rows of the floating robot's terms with the root at rest.
  const bool floating = model.floating && !coupling;
  if (floating) {
    CheckConfiguration(model, q0, "q");
    CheckVelocity(model, qd0, "qd");
  } else {
    CheckJointVector("q", q0, n);
    CheckJointVector("qd", qd0, n);
  }
  if (!reference) throw InvalidArgument("reference", "reference is empty");
  CheckGains(options.Kp, options.Ki, options.Kd);
  // The controller's model: its own (and its coupling), or the plant's.
  const Model& cmodel_given = options.controller_model ? *options.controller_model : model;
  const Model cmodel_fixed = cmodel_given.floating ? WithBase(cmodel_given, false) : Model();
  const Model& cmodel = cmodel_given.floating ? cmodel_fixed : cmodel_given;
  const JointCoupling* ccoupling = options.controller_model ? options.controller_coupling : coupling;
  const int cdof = ccoupling ? ccoupling->dof() : cmodel.dof();
  if (ccoupling && ccoupling->full_dof() != cmodel.dof())
    throw InvalidArgument("controller_model", "the controller model's coupling does not belong to it");
  if (cdof != n)
    throw InvalidArgument("controller_model", "controller_model has " + std::to_string(cdof) +
                                                  " joints, the robot has " + std::to_string(n));
  const Vector3d gtilde = options.controller_gravity.value_or(options.simulation.loads.gravity);
  ControllerModel controller(cmodel, ccoupling, gtilde);
  const double Kp = options.Kp, Ki = options.Ki, Kd = options.Kd;
  const ControllerKind kind = options.controller;

  // Controller state, allocated once: the reference, the error integral.
  VectorXd q_d = VectorXd::Zero(n), qd_d = VectorXd::Zero(n), qdd_d = VectorXd::Zero(n);
  VectorXd eint = VectorXd::Zero(n), e_prev = VectorXd::Zero(n);
  double t_prev = 0;
  bool started = false;

  VectorXd qj(n), qdj(n);  // a floating plant's joint part
  const TorqueFunction joint_torque = [&](double t, const VectorXd& q, const VectorXd& qd, VectorXd& tau) {
    // eint(t) = integral_0^t e dt: left Riemann sum over the request times (non-decreasing)
    if (started && t > t_prev) eint += (t - t_prev) * e_prev;
    reference(t, q_d, qd_d, qdd_d);
    if (kind == ControllerKind::kComputedTorque)
      tau = controller.ComputedTorque(q, qd, eint, q_d, qd_d, qdd_d, Kp, Ki, Kd);
    else
      tau = controller.PIDTorque(q, qd, eint, q_d, qd_d, Kp, kind == ControllerKind::kPID ? Ki : 0.0, Kd,
                                 options.gravity_compensation);
    if (kind == ControllerKind::kComputedTorque && options.simulation.joint_friction) {
      // + damping~ qd + friction~ sign(qd): cancels the joint friction the plant applies
      for (int i = 0; i < n; ++i) {
        const Joint& j = controller.joints()[i];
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
  const TorqueFunction floating_torque = [&](double t, const VectorXd& q, const VectorXd& qd, VectorXd& tau) {
    qj = q.tail(n);
    qdj = qd.tail(n);
    controller.SetGravity(BasePose(q).R.transpose() * gtilde);
    joint_torque(t, qj, qdj, tau);  // n entries: the root wrench is zero
  };
  const TorqueFunction& torque = floating ? floating_torque : joint_torque;

  ControlResult result;
  result.simulation = coupling ? Simulate(model, *coupling, *coupled, q0, qd0, options.simulation, torque)
                               : Simulate(model, data, q0, qd0, options.simulation, torque);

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
    result.error.row(k) = q_d.transpose() - sim.q.row(k).tail(n);
  }
  result.max_error = records > 0 ? result.error.cwiseAbs().maxCoeff() : 0.0;
  result.eint = eint;
  return result;
}

ReferenceFunction QuinticReference(const QuinticJointTrajectory& reference, int n) {
  if (reference.dof() != n)
    throw InvalidArgument("reference", "the reference trajectory has " + std::to_string(reference.dof()) +
                                           " joints, the robot has " + std::to_string(n));
  return [&reference](double t, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd, Eigen::Ref<VectorXd> qdd) {
    reference.Evaluate(t, q, qd, qdd);
  };
}

}  // namespace

ControlResult SimulateControl(const Model& model, Data& data, VecIn q0, VecIn qd0, const ReferenceFunction& reference,
                              const ControlOptions& options) {
  return SimulateControlOn(model, nullptr, data, nullptr, q0, qd0, reference, options);
}

ControlResult SimulateControl(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q0,
                              VecIn qd0, const ReferenceFunction& reference, const ControlOptions& options) {
  if (coupling.identity()) return SimulateControlOn(model, nullptr, data.full, nullptr, q0, qd0, reference, options);
  return SimulateControlOn(model, &coupling, data.full, &data, q0, qd0, reference, options);
}

ControlResult SimulateControl(const Model& model, const JointCoupling& coupling, CoupledData& data, VecIn q0,
                              VecIn qd0, const QuinticJointTrajectory& reference, const ControlOptions& options) {
  return SimulateControl(model, coupling, data, q0, qd0, QuinticReference(reference, coupling.dof()), options);
}

ControlResult SimulateControl(const Model& model, Data& data, VecIn q0, VecIn qd0,
                              const QuinticJointTrajectory& reference, const ControlOptions& options) {
  return SimulateControl(model, data, q0, qd0, QuinticReference(reference, model.dof()), options);
}

}  // namespace chaindyn
