// chaindyn/core/urdf/inertia.cpp — see inertia.hpp.
#include "core/urdf/inertia.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <sstream>

namespace chaindyn::urdf::detail {

namespace {

std::string Moments(const Vector3d& l) {
  std::ostringstream s;
  s.precision(6);
  s << "(principal moments " << l[0] << ", " << l[1] << ", " << l[2] << ")";
  return s.str();
}

}  // namespace

Matrix3d CheckInertia(const InertialValues& in, const std::string& link, bool strict, std::vector<Warning>& warnings) {
  const std::string owner = "link '" + link + "'";
  if (!std::isfinite(in.mass)) throw UrdfError(owner, "mass is not finite");
  if (in.mass < 0) throw UrdfError(owner, "mass " + std::to_string(in.mass) + " is negative");
  if (!in.I.allFinite()) throw UrdfError(owner, "inertia is not finite");
  if (!(in.I.cwiseAbs().maxCoeff() > 0)) return in.I;  // I = 0: a point mass
  const Eigen::SelfAdjointEigenSolver<Matrix3d> es(in.I);
  const Vector3d l = es.eigenvalues();  // increasing
  const std::string moments = Moments(l);
  if (strict) {
    if (!(l[0] > 0)) throw UrdfError(owner, "inertia is not positive definite " + moments);
    if (l[2] > l[0] + l[1] + 1e-4 * l.sum())
      throw UrdfError(owner, "inertia breaks the triangle inequality " + moments);
    return in.I;
  }
  // The physics needs I positive semi-definite; below -1e-9 of the largest moment it is not
  // rounding but a wrong tensor.
  if (l[0] < -1e-9 * std::max(l[2], 0.0) || (l[0] < 0 && !(l[2] > 0)))
    throw UrdfError(owner, "inertia has a negative principal moment " + moments +
                               ": below -1e-9 of the largest, so not rounding");
  Matrix3d I = in.I;
  Vector3d lc = l;
  if (l[0] < 0) {
    lc = l.cwiseMax(0.0);
    // I = V diag(max(l, 0)) V^T
    I = es.eigenvectors() * lc.asDiagonal() * es.eigenvectors().transpose();
    warnings.push_back({link, kWarnInertiaClamped,
                        owner + ": inertia has a slightly negative principal moment " + moments + ": clamped to 0"});
  }
  else if (l[0] <= 1e-12 * l[2])
    warnings.push_back({link, kWarnInertiaZeroMoment,
                        owner + ": inertia has a zero principal moment " + Moments(lc) +
                            ": a rod or point-like body, fine unless it is the only inertia about a joint axis"});
  if (lc[2] > lc[0] + lc[1] + 1e-4 * lc.sum())
    warnings.push_back({link, kWarnTriangleInequality,
                        owner + ": inertia breaks the triangle inequality " + Moments(lc) +
                            " (no rigid body has it; the dynamics stay defined)"});
  return I;
}

}  // namespace chaindyn::urdf::detail
