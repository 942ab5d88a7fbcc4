#include "core/trajectory.hpp"

#include <algorithm>
#include <cmath>

#include "core/rigid_body_motions.hpp"

namespace chaindyn {

namespace {

void CheckTf(double Tf) {
  if (!(Tf > 0) || !std::isfinite(Tf)) throw InvalidArgument("Tf", "Tf must be finite and > 0");
}
void CheckT(double t) {
  if (!std::isfinite(t)) throw InvalidArgument("t", "t is not finite");
}
void CheckN(int N) {
  if (N < 2) throw InvalidArgument("N", "N must be >= 2 (got " + std::to_string(N) + ")");
}
void CheckMethod(int method) {
  if (method != 3 && method != 5)
    throw InvalidArgument("method", "method must be 3 (cubic) or 5 (quintic), got " + std::to_string(method));
}
void CheckRigid(const char* argument, const Matrix4d& X) {
  if (!X.allFinite()) throw InvalidArgument(argument, std::string(argument) + " is not finite");
  if (!(DistanceToSE3(X) < 1e-6))
    throw InvalidArgument(argument, std::string(argument) +
                                        " is not a rigid transform (rotation not orthonormal "
                                        "or bottom row not [0 0 0 1])");
}
void CheckEndpoints(VecIn a, VecIn b, const char* name_a, const char* name_b) {
  if (a.size() != b.size())
    throw InvalidArgument(name_b, std::string(name_b) + " has " + std::to_string(b.size()) + " entries, " + name_a +
                                      " has " + std::to_string(a.size()));
  if (!a.allFinite()) throw InvalidArgument(name_a, std::string(name_a) + " is not finite");
  if (!b.allFinite()) throw InvalidArgument(name_b, std::string(name_b) + " is not finite");
}

// The unchecked polynomials, tau = t / Tf in [0, 1].
TimeScalingSample Polynomial(int method, double Tf, double t) {
  TimeScalingSample out;
  if (t <= 0) return out;
  if (t >= Tf) {
    out.s = 1;
    return out;
  }
  const double tau = t / Tf, tau2 = tau * tau;
  if (method == 3) {
    // s = 3 tau^2 - 2 tau^3;  sdot = (6 tau - 6 tau^2) / Tf;  sddot = (6 - 12 tau) / Tf^2
    out.s = tau2 * (3 - 2 * tau);
    out.sd = 6 * tau * (1 - tau) / Tf;
    out.sdd = (6 - 12 * tau) / (Tf * Tf);
  } else {
    // s = 10 tau^3 - 15 tau^4 + 6 tau^5;  sdot = 30 tau^2 (1 - tau)^2 / Tf;
    // sddot = 60 tau (1 - 3 tau + 2 tau^2) / Tf^2
    out.s = tau2 * tau * (10 + tau * (-15 + 6 * tau));
    out.sd = 30 * tau2 * (1 - tau) * (1 - tau) / Tf;
    out.sdd = 60 * tau * (1 - tau) * (1 - 2 * tau) / (Tf * Tf);
  }
  return out;
}

// t_i = i Tf / (N - 1); the last sample exactly at Tf.
double SampleTime(double Tf, int N, int i) { return i == N - 1 ? Tf : Tf * i / (N - 1); }

}  // namespace

double CubicTimeScaling(double Tf, double t) {
  CheckTf(Tf);
  CheckT(t);
  return Polynomial(3, Tf, t).s;
}

double QuinticTimeScaling(double Tf, double t) {
  CheckTf(Tf);
  CheckT(t);
  return Polynomial(5, Tf, t).s;
}

TimeScalingSample TimeScaling(int method, double Tf, double t) {
  CheckMethod(method);
  CheckTf(Tf);
  CheckT(t);
  return Polynomial(method, Tf, t);
}

MatrixXd JointTrajectory(VecIn thetastart, VecIn thetaend, double Tf, int N, int method) {
  CheckEndpoints(thetastart, thetaend, "thetastart", "thetaend");
  CheckTf(Tf);
  CheckN(N);
  CheckMethod(method);
  MatrixXd traj(N, thetastart.size());
  for (int i = 0; i < N; ++i) {
    // theta_i = theta_start + s(t_i) (theta_end - theta_start)
    const double s = Polynomial(method, Tf, SampleTime(Tf, N, i)).s;
    traj.row(i) = (thetastart + s * (thetaend - thetastart)).transpose();
  }
  return traj;
}

std::vector<Matrix4d> ScrewTrajectory(const Matrix4d& Xstart, const Matrix4d& Xend, double Tf, int N, int method) {
  CheckRigid("Xstart", Xstart);
  CheckRigid("Xend", Xend);
  CheckTf(Tf);
  CheckN(N);
  CheckMethod(method);
  std::vector<Matrix4d> traj(N);
  // X(s) = X_start exp(log(X_start^-1 X_end) s)
  const Matrix4d logX = MatrixLog6(TransInv(Xstart) * Xend);
  for (int i = 0; i < N; ++i) {
    const double s = Polynomial(method, Tf, SampleTime(Tf, N, i)).s;
    traj[i] = Xstart * MatrixExp6(logX * s);
  }
  return traj;
}

std::vector<Matrix4d> CartesianTrajectory(const Matrix4d& Xstart, const Matrix4d& Xend, double Tf, int N, int method) {
  CheckRigid("Xstart", Xstart);
  CheckRigid("Xend", Xend);
  CheckTf(Tf);
  CheckN(N);
  CheckMethod(method);
  std::vector<Matrix4d> traj(N);
  const Matrix3d Rs = Xstart.topLeftCorner<3, 3>(), Re = Xend.topLeftCorner<3, 3>();
  const Vector3d ps = Xstart.topRightCorner<3, 1>(), pe = Xend.topRightCorner<3, 1>();
  const Matrix3d logR = MatrixLog3(Rs.transpose() * Re);
  for (int i = 0; i < N; ++i) {
    const double s = Polynomial(method, Tf, SampleTime(Tf, N, i)).s;
    // R(s) = R_start exp(log(R_start^T R_end) s);  p(s) = p_start + s (p_end - p_start)
    traj[i] = RpToTrans(Rs * MatrixExp3(logR * s), ps + s * (pe - ps));
  }
  return traj;
}

Matrix4d ScrewPath(const Matrix4d& Xstart, const Matrix4d& Xend, double s) {
  CheckRigid("Xstart", Xstart);
  CheckRigid("Xend", Xend);
  if (!std::isfinite(s)) throw InvalidArgument("s", "s is not finite");
  // X(s) = X_start exp(log(X_start^-1 X_end) s)
  return Xstart * MatrixExp6(MatrixLog6(TransInv(Xstart) * Xend) * s);
}

Matrix4d CartesianPath(const Matrix4d& Xstart, const Matrix4d& Xend, double s) {
  CheckRigid("Xstart", Xstart);
  CheckRigid("Xend", Xend);
  if (!std::isfinite(s)) throw InvalidArgument("s", "s is not finite");
  const Matrix3d Rs = Xstart.topLeftCorner<3, 3>(), Re = Xend.topLeftCorner<3, 3>();
  const Vector3d ps = Xstart.topRightCorner<3, 1>(), pe = Xend.topRightCorner<3, 1>();
  // R(s) = R_start exp(log(R_start^T R_end) s);  p(s) = p_start + s (p_end - p_start)
  return RpToTrans(Rs * MatrixExp3(MatrixLog3(Rs.transpose() * Re) * s), ps + s * (pe - ps));
}

QuinticJointTrajectory::QuinticJointTrajectory(VecIn qs, VecIn qe, double T) : q_start(qs), q_end(qe), Tf(T) {
  CheckEndpoints(qs, qe, "q_start", "q_end");
  CheckTf(T);
}

void QuinticJointTrajectory::Evaluate(double t, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd,
                                      Eigen::Ref<VectorXd> qdd) const {
  eigen_assert(q.size() == dof() && qd.size() == dof() && qdd.size() == dof());
  // clamped (+-inf to the ends); a NaN time is treated as the start
  const TimeScalingSample ts = Polynomial(5, Tf, std::isnan(t) ? 0.0 : t);
  // q = q_start + s dq, qd = sdot dq, qdd = sddot dq with dq = q_end - q_start
  for (int i = 0; i < dof(); ++i) {
    const double dq = q_end[i] - q_start[i];
    q[i] = q_start[i] + ts.s * dq;
    qd[i] = ts.sd * dq;
    qdd[i] = ts.sdd * dq;
  }
}

namespace {

void CheckSamples(VecIn t, MatIn q) {
  if (t.size() < 2) throw InvalidArgument("t", "a sampled trajectory needs at least 2 samples");
  if (!t.allFinite()) throw InvalidArgument("t", "t is not finite");
  for (Eigen::Index k = 1; k < t.size(); ++k)
    if (!(t[k] > t[k - 1]))
      throw InvalidArgument("t", "t must be strictly increasing (sample " + std::to_string(k) + ")");
  if (q.rows() != t.size())
    throw InvalidArgument("q", "q has " + std::to_string(q.rows()) + " rows, t has " + std::to_string(t.size()));
  if (q.cols() < 1 || !q.allFinite()) throw InvalidArgument("q", "q must have finite entries and at least one column");
}

}  // namespace

SampledJointTrajectory::SampledJointTrajectory(VecIn times, MatIn qs, MatIn qds) : t(times), q(qs), qd(qds) {
  CheckSamples(times, qs);
  if (qds.rows() != qs.rows() || qds.cols() != qs.cols())
    throw InvalidArgument(
        "qd", "qd must have the shape of q (" + std::to_string(qs.rows()) + " x " + std::to_string(qs.cols()) + ")");
  if (!qds.allFinite()) throw InvalidArgument("qd", "qd is not finite");
}

SampledJointTrajectory::SampledJointTrajectory(VecIn times, MatIn qs) : t(times), q(qs) {
  CheckSamples(times, qs);
  const Eigen::Index K = qs.rows();
  qd.resize(K, qs.cols());
  // qd_k = (q_{k+1} - q_{k-1}) / (t_{k+1} - t_{k-1}); one-sided at the ends
  qd.row(0) = (qs.row(1) - qs.row(0)) / (times[1] - times[0]);
  qd.row(K - 1) = (qs.row(K - 1) - qs.row(K - 2)) / (times[K - 1] - times[K - 2]);
  for (Eigen::Index k = 1; k + 1 < K; ++k) qd.row(k) = (qs.row(k + 1) - qs.row(k - 1)) / (times[k + 1] - times[k - 1]);
}

void SampledJointTrajectory::Evaluate(double time, Eigen::Ref<VectorXd> qo, Eigen::Ref<VectorXd> qdo,
                                      Eigen::Ref<VectorXd> qddo) const {
  eigen_assert(qo.size() == dof() && qdo.size() == dof() && qddo.size() == dof());
  const Eigen::Index K = t.size();
  if (!(time > t[0]) || time >= t[K - 1]) {  // held at the ends (a NaN time: the start)
    qo = (time >= t[K - 1] ? q.row(K - 1) : q.row(0)).transpose();
    qdo.setZero();
    qddo.setZero();
    return;
  }
  const Eigen::Index k = std::upper_bound(t.data(), t.data() + K, time) - t.data() - 1;
  const double h = t[k + 1] - t[k], u = (time - t[k]) / h, u2 = u * u, u3 = u2 * u;
  // Hermite basis and its derivatives in u
  const double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = 3 * u2 - 2 * u3, h11 = u3 - u2;
  const double d00 = 6 * u2 - 6 * u, d10 = 3 * u2 - 4 * u + 1, d01 = 6 * u - 6 * u2, d11 = 3 * u2 - 2 * u;
  const double e00 = 12 * u - 6, e10 = 6 * u - 4, e01 = 6 - 12 * u, e11 = 6 * u - 2;
  for (int j = 0; j < dof(); ++j) {
    const double q0 = q(k, j), q1 = q(k + 1, j), v0 = h * qd(k, j), v1 = h * qd(k + 1, j);
    qo[j] = h00 * q0 + h10 * v0 + h01 * q1 + h11 * v1;
    qdo[j] = (d00 * q0 + d10 * v0 + d01 * q1 + d11 * v1) / h;
    qddo[j] = (e00 * q0 + e10 * v0 + e01 * q1 + e11 * v1) / (h * h);
  }
}

}  // namespace chaindyn
