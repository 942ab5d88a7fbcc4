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

std::string Number(double x) {
  std::ostringstream s;
  s.precision(3);
  s << x;
  return s.str();
}

// Today's strict rule: finite, m >= 0, positive definite (or zero), triangle inequality.
void CheckStrict(const InertialValues& in, const std::string& owner) {
  if (!(in.I.cwiseAbs().maxCoeff() > 0)) return;  // I = 0: a point mass
  const Vector3d l = Eigen::SelfAdjointEigenSolver<Matrix3d>(in.I, Eigen::EigenvaluesOnly).eigenvalues();
  if (!(l[0] > 0)) throw UrdfError(owner, "inertia is not positive definite " + Moments(l));
  if (l[2] > l[0] + l[1] + 1e-4 * l.sum())
    throw UrdfError(owner, "inertia breaks the triangle inequality " + Moments(l));
}

}  // namespace

double InertiaNoiseLevel(double mass, double l3, double length_scale) {
  return std::max(kInertiaNoiseRelative * std::max(l3, 0.0),
                  kInertiaNoiseRelative * mass * length_scale * length_scale + kInertiaNoiseFloor);
}

InertialValues CheckInertia(const InertialValues& in, const std::string& link, const InertiaContext& context,
                            std::vector<Warning>& warnings) {
  const std::string owner = "link '" + link + "'";
  if (!std::isfinite(in.mass)) throw UrdfError(owner, "mass is not finite");
  if (!in.I.allFinite()) throw UrdfError(owner, "inertia is not finite");
  if (context.strict) {
    if (in.mass < 0) throw UrdfError(owner, "mass " + std::to_string(in.mass) + " is negative");
    CheckStrict(in, owner);
    return in;
  }
  const bool zero = !(in.I.cwiseAbs().maxCoeff() > 0);  // I = 0: a point mass
  const Eigen::SelfAdjointEigenSolver<Matrix3d> es(in.I);
  const Vector3d l = zero ? Vector3d::Zero() : Vector3d(es.eigenvalues());  // increasing
  const double eps = InertiaNoiseLevel(std::max(in.mass, 0.0), l[2], context.length_scale);
  const bool negative_mass = in.mass < 0, wrong_tensor = l[0] < -eps;
  if (context.welded) {
    // Merged into the fixed base: no joint moves it, so it is in no term of the dynamics.
    if (negative_mass || wrong_tensor)
      warnings.push_back({link, kWarnInertiaIgnored,
                          owner + " is welded to the fixed base: its " +
                              (negative_mass ? "negative mass " + Number(in.mass) : "inertia " + Moments(l)) +
                              " would be refused, but it never enters the dynamics; ignored"});
    return (negative_mass || wrong_tensor) ? InertialValues{} : in;
  }
  if (negative_mass) throw UrdfError(owner, "mass " + std::to_string(in.mass) + " is negative");
  if (zero) return in;
  const std::string moments = Moments(l);
  if (wrong_tensor)
    throw UrdfError(owner, "inertia has a negative principal moment " + moments + ": below -" + Number(eps) +
                               " kg m^2, the noise level of this link (docs/urdf.md, \"Inertias\"), so not rounding");
  InertialValues out = in;
  Vector3d lc = l;
  if (l[0] < 0) {
    if (l[2] <= eps) {
      // Every moment is within the noise level: rounding dust on a (nearly) massless link.
      out.I.setZero();
      warnings.push_back({link, kWarnInertiaClamped,
                          owner + ": inertia " + moments + " is rounding noise (every moment within " + Number(eps) +
                              " kg m^2 of 0): taken as 0"});
      return out;
    }
    lc = l.cwiseMax(0.0);
    // I = V diag(max(l, 0)) V^T
    out.I = es.eigenvectors() * lc.asDiagonal() * es.eigenvectors().transpose();
    warnings.push_back({link, kWarnInertiaClamped,
                        owner + ": inertia has a slightly negative principal moment " + moments + ": clamped to 0"});
  } else if (l[0] <= 1e-12 * l[2]) {
    warnings.push_back({link, kWarnInertiaZeroMoment,
                        owner + ": inertia has a zero principal moment " + Moments(lc) +
                            ": a rod or point-like body, fine unless it is the only inertia about a joint axis"});
  }
  if (lc[2] > lc[0] + lc[1] + 1e-4 * lc.sum())
    warnings.push_back({link, kWarnTriangleInequality,
                        owner + ": inertia breaks the triangle inequality " + Moments(lc) +
                            " (no rigid body has it; the dynamics stay defined)"});
  return out;
}

}  // namespace chaindyn::urdf::detail
