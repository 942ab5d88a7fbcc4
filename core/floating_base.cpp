#include "core/floating_base.hpp"

#include <cmath>

#include "core/checks.hpp"
#include "core/rigid_body_motions.hpp"

namespace chaindyn {

namespace {

// (built by appending: GCC 12 warns falsely (-Wrestrict) on chains of operator+ here)
std::string Layout(const Model& model, const char* root, const char* joints) {
  std::string s = "[";
  if (*root) s.append(root).append(", ");
  s.append(std::to_string(model.dof())).append(" ").append(joints).append("]");
  return s;
}

// "qd has 12 entries; a floating solo12 takes 18: [...]"
void CheckFloatingVector(const Model& model, VecIn v, const char* argument, int size, const std::string& layout) {
  if (v.size() != size) {
    std::string s = argument;
    s.append(" has ").append(std::to_string(v.size())).append(" entries; a floating ").append(model.name);
    s.append(" takes ").append(std::to_string(size)).append(": ").append(layout);
    throw InvalidArgument(argument, s);
  }
  for (Eigen::Index k = 0; k < v.size(); ++k)
    if (!std::isfinite(v[k]))
      throw InvalidArgument(argument, std::string(argument) + "[" + std::to_string(k) + "] is not finite");
}

}  // namespace

namespace detail {

// The exponential of a twist xi = (w, v) (book 3.3.3.2): with theta = |w|,
//   R = 1 + A [w] + B [w]^2,  p = (1 + B [w] + C [w]^2) v,
//   A = sin(theta)/theta, B = (1 - cos(theta))/theta^2, C = (theta - sin(theta))/theta^3,
// by their Taylor series below theta = 1e-3 (to theta^4: the next term is below 1e-18), so a
// rotation however small is never dropped.
SE3 ExpTwist(const Vector6d& xi) {
  const Vector3d w = xi.head<3>(), v = xi.tail<3>();
  const double t2 = w.squaredNorm(), t = std::sqrt(t2);
  double A, B, C;
  if (t < 1e-3) {
    A = 1 - t2 / 6 + t2 * t2 / 120;
    B = 0.5 - t2 / 24 + t2 * t2 / 720;
    C = 1.0 / 6 - t2 / 120 + t2 * t2 / 5040;
  } else {
    A = std::sin(t) / t;
    B = (1 - std::cos(t)) / t2;
    C = (t - std::sin(t)) / (t2 * t);
  }
  const Matrix3d W = VecToso3(w), W2 = W * W;
  SE3 X;
  X.R = Matrix3d::Identity() + A * W + B * W2;
  X.p = v + B * (W * v) + C * (W2 * v);
  return X;
}

}  // namespace detail

std::string ConfigurationLayout(const Model& model) {
  if (!model.floating) return Layout(model, "", "joints");
  return Layout(model, "p_x, p_y, p_z, q_w, q_x, q_y, q_z", "joints");
}
std::string VelocityLayout(const Model& model) {
  if (!model.floating) return Layout(model, "", "joint rates");
  return Layout(model, "omega_x, omega_y, omega_z, v_x, v_y, v_z", "joint rates");
}
std::string AccelerationLayout(const Model& model) {
  if (!model.floating) return Layout(model, "", "joint accelerations");
  return Layout(model, "omegadot_x, omegadot_y, omegadot_z, vdot_x, vdot_y, vdot_z", "joint accelerations");
}
std::string ForceLayout(const Model& model) {
  if (!model.floating) return Layout(model, "", "joint forces");
  return Layout(model, "m_x, m_y, m_z, f_x, f_y, f_z", "joint forces");
}

Matrix3d QuaternionToRotation(double w, double x, double y, double z) {
  const double norm = std::sqrt(w * w + x * x + y * y + z * z);
  if (!std::isfinite(norm) || !(norm > 0))
    throw InvalidArgument("q/3", "the root's quaternion q[3..6] = (q_w, q_x, q_y, q_z) is " +
                                     std::string(std::isfinite(norm) ? "zero" : "not finite") +
                                     ": it must be a rotation (a unit quaternion, w first)");
  const Eigen::Quaterniond quat(w / norm, x / norm, y / norm, z / norm);
  return quat.toRotationMatrix();
}

SE3 BasePose(VecIn q) {
  return SE3(QuaternionToRotation(q[3], q[4], q[5], q[6]), Vector3d(q[0], q[1], q[2]));
}

void SetBasePose(Eigen::Ref<VectorXd> q, const SE3& T) {
  Eigen::Quaterniond quat(T.R);
  quat.normalize();
  if (quat.w() < 0) quat.coeffs() = -quat.coeffs();
  q.head<3>() = T.p;
  q[3] = quat.w();
  q[4] = quat.x();
  q[5] = quat.y();
  q[6] = quat.z();
}

void CheckConfiguration(const Model& model, VecIn q, const char* argument) {
  if (!model.floating) return CheckJointVector(argument, q, model.dof());
  CheckFloatingVector(model, q, argument, model.nq(), ConfigurationLayout(model));
  QuaternionToRotation(q[3], q[4], q[5], q[6]);  // throws "q/3" for a zero quaternion
}
void CheckVelocity(const Model& model, VecIn qd, const char* argument) {
  if (!model.floating) return CheckJointVector(argument, qd, model.dof());
  CheckFloatingVector(model, qd, argument, model.nv(), VelocityLayout(model));
}
void CheckAcceleration(const Model& model, VecIn qdd, const char* argument) {
  if (!model.floating) return CheckJointVector(argument, qdd, model.dof());
  CheckFloatingVector(model, qdd, argument, model.nv(), AccelerationLayout(model));
}
void CheckForce(const Model& model, VecIn tau, const char* argument) {
  if (!model.floating) return CheckJointVector(argument, tau, model.dof());
  CheckFloatingVector(model, tau, argument, model.nv(), ForceLayout(model));
}

bool QuaternionOffUnit(const Model& model, VecIn q) {
  if (!model.floating || q.size() < kBaseNq) return false;
  const double norm = q.segment<4>(3).norm();
  return std::abs(norm - 1) > kQuaternionTolerance;
}

bool NormaliseBaseQuaternion(const Model& model, Eigen::Ref<VectorXd> q) {
  if (!model.floating) return false;
  if (q.size() < kBaseNq) CheckConfiguration(model, q);  // throws the size message
  QuaternionToRotation(q[3], q[4], q[5], q[6]);         // throws for a zero or non-finite one
  const bool off = QuaternionOffUnit(model, q);
  q.segment<4>(3) /= q.segment<4>(3).norm();
  return off;
}

VectorXd NeutralConfiguration(const Model& model) {
  VectorXd q = VectorXd::Zero(model.nq());
  if (model.floating) q[3] = 1;
  return q;
}

void IntegrateConfiguration(const Model& model, VecIn q, VecIn dq, Eigen::Ref<VectorXd> out) {
  if (!model.floating) {
    out = q + dq;
    return;
  }
  const int n = model.dof();
  // T_sb exp([dq_root]); the joints add
  const SE3 T = BasePose(q) * detail::ExpTwist(dq.head<6>());
  out.tail(n) = q.tail(n) + dq.tail(n);
  SetBasePose(out, T);
}

VectorXd DifferenceConfiguration(const Model& model, VecIn q0, VecIn q1) {
  if (!model.floating) return q1 - q0;
  const int n = model.dof();
  VectorXd dq(model.nv());
  dq.head<6>() = se3ToVec(MatrixLog6((BasePose(q0).inverse() * BasePose(q1)).matrix()));
  dq.tail(n) = q1.tail(n) - q0.tail(n);
  return dq;
}

}  // namespace chaindyn
