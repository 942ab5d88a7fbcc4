#include "core/rigid_body_motions.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace chaindyn {

Matrix6d SE3::AdMatrix() const {
  Matrix6d Ad = Matrix6d::Zero();
  Ad.topLeftCorner<3, 3>() = R;
  Ad.bottomRightCorner<3, 3>() = R;
  Ad.bottomLeftCorner<3, 3>() = VecToso3(p) * R;
  return Ad;
}

bool NearZero(double x, double eps) { return std::abs(x) < eps; }

Matrix3d VecToso3(const Vector3d& w) {
  Matrix3d m;
  m << 0, -w.z(), w.y(),  //
      w.z(), 0, -w.x(),   //
      -w.y(), w.x(), 0;
  return m;
}

Vector3d so3ToVec(const Matrix3d& m) { return Vector3d(m(2, 1), m(0, 2), m(1, 0)); }

void AxisAng3(const Vector3d& expc3, Vector3d& omghat, double& theta) {
  theta = expc3.norm();
  omghat = theta > 0 ? Vector3d(expc3 / theta) : Vector3d::Zero();
}

Matrix3d MatrixExp3(const Matrix3d& so3mat) {
  const Vector3d omgtheta = so3ToVec(so3mat);
  const double theta = omgtheta.norm();
  if (NearZero(theta, 1e-12)) return Matrix3d::Identity() + so3mat;
  const Matrix3d omgmat = so3mat / theta;
  // R = I + sin(theta)[w] + (1 - cos(theta))[w]^2   (3.51)
  return Matrix3d::Identity() + std::sin(theta) * omgmat + (1 - std::cos(theta)) * omgmat * omgmat;
}

Matrix3d MatrixLog3(const Matrix3d& R) {
  // From Rodrigues (3.51): cos(theta) = (tr R - 1) / 2 and sin(theta) w = vec(R - R^T) / 2.
  // theta = atan2(sin, cos) is accurate over all of [0, pi]; the book's acos((tr R - 1) / 2) loses
  // half the digits near 0 and near pi (DEPARTURE from the book's code, same result).
  const double c = std::clamp((R.trace() - 1) / 2.0, -1.0, 1.0);
  const Vector3d sw = 0.5 * Vector3d(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  const double s = sw.norm();
  if (s == 0 && c > 0) return Matrix3d::Zero();  // R = I
  const double theta = std::atan2(s, c);
  if (c > 0) {
    // theta < pi/2: [w] theta = theta / sin(theta) * (R - R^T) / 2
    return VecToso3((theta / s) * sw);
  }
  // theta >= pi/2 (the book's theta = pi case, generalised): the symmetric part of (3.51) gives
  //   (R + R^T) / 2 - cos(theta) I = (1 - cos(theta)) w w^T;
  // take w from its column with the largest diagonal entry, and its sign from sin(theta) w.
  const Matrix3d B = 0.5 * (R + R.transpose()) - c * Matrix3d::Identity();
  Eigen::Index k;
  B.diagonal().maxCoeff(&k);
  Vector3d w = B.col(k).normalized();
  if (w.dot(sw) < 0) w = -w;
  return VecToso3(theta * w);
}

Matrix4d RpToTrans(const Matrix3d& R, const Vector3d& p) { return SE3(R, p).matrix(); }

void TransToRp(const Matrix4d& T, Matrix3d& R, Vector3d& p) {
  R = T.topLeftCorner<3, 3>();
  p = T.topRightCorner<3, 1>();
}

Matrix4d TransInv(const Matrix4d& T) { return SE3(T).inverse().matrix(); }

Matrix4d VecTose3(const Vector6d& V) {
  Matrix4d m = Matrix4d::Zero();
  m.topLeftCorner<3, 3>() = VecToso3(V.head<3>());
  m.topRightCorner<3, 1>() = V.tail<3>();
  return m;
}

Vector6d se3ToVec(const Matrix4d& m) {
  Vector6d V;
  V << m(2, 1), m(0, 2), m(1, 0), m(0, 3), m(1, 3), m(2, 3);
  return V;
}

Matrix6d Adjoint(const Matrix4d& T) { return SE3(T).AdMatrix(); }

Matrix6d ad(const Vector6d& V) {
  Matrix6d m = Matrix6d::Zero();
  const Matrix3d w = VecToso3(V.head<3>());
  m.topLeftCorner<3, 3>() = w;
  m.bottomRightCorner<3, 3>() = w;
  m.bottomLeftCorner<3, 3>() = VecToso3(V.tail<3>());
  return m;
}

Vector6d ScrewToAxis(const Vector3d& q, const Vector3d& s, double h) {
  Vector6d S;
  S.head<3>() = s;
  S.tail<3>() = q.cross(s) + h * s;  // -s x q + h s
  return S;
}

void AxisAng6(const Vector6d& expc6, Vector6d& S, double& theta) {
  theta = expc6.head<3>().norm();
  if (NearZero(theta, 1e-12)) theta = expc6.tail<3>().norm();
  S = theta > 0 ? Vector6d(expc6 / theta) : Vector6d::Zero();
}

Matrix4d MatrixExp6(const Matrix4d& se3mat) {
  const Matrix3d omgtheta_mat = se3mat.topLeftCorner<3, 3>();
  const Vector3d vtheta = se3mat.topRightCorner<3, 1>();
  const double theta = so3ToVec(omgtheta_mat).norm();
  if (NearZero(theta, 1e-12)) return RpToTrans(Matrix3d::Identity(), vtheta);
  const Matrix3d omgmat = omgtheta_mat / theta;
  // p = (I theta + (1 - cos theta)[w] + (theta - sin theta)[w]^2) v   (3.88)
  const Matrix3d G = Matrix3d::Identity() * theta + (1 - std::cos(theta)) * omgmat +
                     (theta - std::sin(theta)) * omgmat * omgmat;
  return RpToTrans(MatrixExp3(omgtheta_mat), G * (vtheta / theta));
}

Matrix4d MatrixLog6(const Matrix4d& T) {
  Matrix3d R;
  Vector3d p;
  TransToRp(T, R, p);
  const Matrix3d omgmat = MatrixLog3(R);
  Matrix4d m = Matrix4d::Zero();
  if (omgmat.isZero(0)) {
    m.topRightCorner<3, 1>() = p;
    return m;
  }
  const double theta = so3ToVec(omgmat).norm();
  const Matrix3d w = omgmat / theta;
  // v theta = G^-1(theta) p theta with (3.92)
  //   G^-1(theta) theta = I - [w] theta / 2 + (1 - (theta / 2) cot(theta / 2)) [w]^2
  const double half = theta / 2.0;
  const Matrix3d Ginv_theta = Matrix3d::Identity() - omgmat / 2.0 + (1.0 - half / std::tan(half)) * w * w;
  m.topLeftCorner<3, 3>() = omgmat;
  m.topRightCorner<3, 1>() = Ginv_theta * p;
  return m;
}

Matrix3d ProjectToSO3(const Matrix3d& M) {
  Eigen::JacobiSVD<Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) {
    Matrix3d U = svd.matrixU();
    U.col(2) *= -1;
    R = U * svd.matrixV().transpose();
  }
  return R;
}

Matrix4d ProjectToSE3(const Matrix4d& M) {
  return RpToTrans(ProjectToSO3(M.topLeftCorner<3, 3>()), M.topRightCorner<3, 1>());
}

double DistanceToSO3(const Matrix3d& M) {
  if (M.determinant() <= 0) return 1e9;
  return (M.transpose() * M - Matrix3d::Identity()).norm();
}

double DistanceToSE3(const Matrix4d& T) {
  Matrix4d m = T;
  if (T.topLeftCorner<3, 3>().determinant() <= 0) return 1e9;
  m.topLeftCorner<3, 3>() = T.topLeftCorner<3, 3>().transpose() * T.topLeftCorner<3, 3>();
  m.topRightCorner<3, 1>().setZero();
  // || [R^T R, 0; bottom row of T] - I ||_F (book code library); the bottom row counts once.
  return (m - Matrix4d::Identity()).norm();
}

SE3 ExpScrew(const Vector6d& S, double theta) {
  const Vector3d w = S.head<3>();
  const Vector3d v = S.tail<3>();
  if (w.squaredNorm() == 0) return SE3(Matrix3d::Identity(), v * theta);
  // Unit w: R = Rodrigues; p = (I - R)(w x v) + w w^T v theta   (equivalent to 3.88)
  const double s = std::sin(theta), c = std::cos(theta);
  const Matrix3d W = VecToso3(w);
  const Matrix3d R = Matrix3d::Identity() + s * W + (1 - c) * W * W;
  const Vector3d p = (Matrix3d::Identity() - R) * w.cross(v) + w * (w.dot(v) * theta);
  return SE3(R, p);
}

Matrix3d RpyToRotation(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Vector3d::UnitX()))
      .toRotationMatrix();
}

}  // namespace chaindyn
