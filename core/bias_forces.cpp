#include "core/bias_forces.hpp"

#include "core/checks.hpp"
#include "core/floating_base.hpp"
#include "core/inverse_dynamics.hpp"

namespace chaindyn {

const VectorXd& VelQuadraticForces(const Model& model, Data& data, VecIn q, VecIn qd) {
  if (model.floating) {
    CheckConfiguration(model, q, "q");
    CheckVelocity(model, qd, "qd");
    data.zeros.setZero();
    detail::RneaFloating(model, data, q, qd, data.zeros, Vector3d::Zero(), Vector6d::Zero(), ResolveTipFrame(model, -1),
                         nullptr);
    return data.tau;
  }
  const int n = model.dof();
  CheckJointVector("q", q, n);
  CheckJointVector("qd", qd, n);
  // c(q, qd) = ID(q, qd, 0) with g = 0, F_tip = 0
  data.zeros.setZero();
  detail::Rnea(model, data, q, qd, data.zeros, Vector3d::Zero(), Vector6d::Zero(), ResolveTipFrame(model, -1), nullptr);
  return data.tau;
}

const VectorXd& GravityForces(const Model& model, Data& data, VecIn q, const Vector3d& gravity) {
  if (model.floating) {
    CheckConfiguration(model, q, "q");
    CheckFinite3("gravity", gravity);
    data.zeros.setZero();
    detail::RneaFloating(model, data, q, data.zeros, data.zeros, gravity, Vector6d::Zero(), ResolveTipFrame(model, -1),
                         nullptr);
    return data.tau;
  }
  CheckJointVector("q", q, model.dof());
  CheckFinite3("gravity", gravity);
  // g(q) = ID(q, 0, 0) with gravity, F_tip = 0
  data.zeros.setZero();
  detail::Rnea(model, data, q, data.zeros, data.zeros, gravity, Vector6d::Zero(), ResolveTipFrame(model, -1), nullptr);
  return data.tau;
}

const VectorXd& EndEffectorForces(const Model& model, Data& data, VecIn q, const Vector6d& f_tip, int tip_frame) {
  if (model.floating) {
    CheckConfiguration(model, q, "q");
    CheckFinite6("f_tip", f_tip);
    const int tip = ResolveTipFrame(model, tip_frame);
    data.zeros.setZero();
    detail::RneaFloating(model, data, q, data.zeros, data.zeros, Vector3d::Zero(), f_tip, tip, nullptr);
    return data.tau;
  }
  CheckJointVector("q", q, model.dof());
  CheckFinite6("f_tip", f_tip);
  const int tip = ResolveTipFrame(model, tip_frame);
  // J^T F_tip = ID(q, 0, 0) with g = 0 and F_tip
  data.zeros.setZero();
  detail::Rnea(model, data, q, data.zeros, data.zeros, Vector3d::Zero(), f_tip, tip, nullptr);
  return data.tau;
}

}  // namespace chaindyn
