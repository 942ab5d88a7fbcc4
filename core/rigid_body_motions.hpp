// chaindyn/core/rigid_body_motions.hpp — the book's chapter 3 helpers (Modern Robotics 3.2-3.3),
// with the book's names. 4x4 homogeneous matrices and 6-vectors (angular first).
// These are the reference forms; the algorithms use core/se3.hpp's SE3 for speed.
#pragma once

#include "core/se3.hpp"

namespace chaindyn {

// |x| < eps (book: NearZero, eps = 1e-6).
bool NearZero(double x, double eps = 1e-6);

// [omega] (3x3 skew-symmetric) from omega (3.2.3.1).
Matrix3d VecToso3(const Vector3d& omg);
// omega from [omega].
Vector3d so3ToVec(const Matrix3d& so3mat);
// (omega_hat, theta) from exponential coordinates omega_hat*theta; theta >= 0.
void AxisAng3(const Vector3d& expc3, Vector3d& omghat, double& theta);
// exp([omega]theta) in SO(3), Rodrigues' formula (3.51).
Matrix3d MatrixExp3(const Matrix3d& so3mat);
// log(R) in so(3) (3.2.3.3), valid for every R in SO(3) including theta = pi.
Matrix3d MatrixLog3(const Matrix3d& R);

// T = [R p; 0 1] and back.
Matrix4d RpToTrans(const Matrix3d& R, const Vector3d& p);
void TransToRp(const Matrix4d& T, Matrix3d& R, Vector3d& p);
// T^-1 without a general inverse.
Matrix4d TransInv(const Matrix4d& T);
// [V] in se(3) (4x4) from V = (omega, v), and back.
Matrix4d VecTose3(const Vector6d& V);
Vector6d se3ToVec(const Matrix4d& se3mat);
// [Ad_T] (6x6).
Matrix6d Adjoint(const Matrix4d& T);
// [ad_V] (6x6) (8.38).
Matrix6d ad(const Vector6d& V);
// Screw axis S = (omega_hat, -omega_hat x q + h omega_hat) through point q with pitch h.
Vector6d ScrewToAxis(const Vector3d& q, const Vector3d& s, double h);
// (S, theta) from exponential coordinates S*theta.
void AxisAng6(const Vector6d& expc6, Vector6d& S, double& theta);
// exp([S]theta) in SE(3) (3.88).
Matrix4d MatrixExp6(const Matrix4d& se3mat);
// log(T) in se(3) (3.3.3.2).
Matrix4d MatrixLog6(const Matrix4d& T);
// Closest rotation matrix to M in the Frobenius norm (book: ProjectToSO3).
Matrix3d ProjectToSO3(const Matrix3d& M);
Matrix4d ProjectToSE3(const Matrix4d& M);
// Distance measures used by the book's TestIfSO3/SE3.
double DistanceToSO3(const Matrix3d& M);
double DistanceToSE3(const Matrix4d& T);

// exp([S] theta) for a screw axis S whose angular part is a unit vector or zero, returned as
// an SE3; used by the joint helper. Prismatic: ||omega|| = 0, ||v|| = 1.
SE3 ExpScrew(const Vector6d& S, double theta);

// Rotation from URDF roll-pitch-yaw: R = Rz(yaw) * Ry(pitch) * Rx(roll).
Matrix3d RpyToRotation(double roll, double pitch, double yaw);

}  // namespace chaindyn
