#include "core/joint_range.hpp"

#include <cmath>

#include "core/checks.hpp"

namespace chaindyn {

namespace {

constexpr double kTwoPi = 6.283185307179586;

// q on [lower, upper] if it is within kJointRangeTolerance of it; `inside` says whether it is.
double OntoRange(const JointLimits& l, double q, bool& inside) {
  inside = !(HasLowerLimit(l) && q < l.lower - kJointRangeTolerance) &&
           !(HasUpperLimit(l) && q > l.upper + kJointRangeTolerance);
  if (inside && HasLowerLimit(l) && q < l.lower) return l.lower;
  if (inside && HasUpperLimit(l) && q > l.upper) return l.upper;
  return q;
}

}  // namespace

double WrapJointValue(const Joint& joint, double q, double q0, bool& inside) {
  const JointLimits& l = joint.limits;
  if (joint.type == JointType::kPrismatic) return OntoRange(l, q, inside);
  const double P = kTwoPi / joint.scale;  // period of exp([A] q) in q
  if (joint.type == JointType::kContinuous || (!HasLowerLimit(l) && !HasUpperLimit(l))) {
    inside = true;
    // q - P ceil((q - P/2) / P), in (-P/2, P/2]
    return q - P * std::ceil((q - 0.5 * P) / P);
  }
  const double lo = l.lower - kJointRangeTolerance, hi = l.upper + kJointRangeTolerance;
  // the representative nearest the seed: q + k P, k = round((q0 - q) / P) ...
  double r = q + P * std::round((q0 - q) / P);
  // ... else the nearest one to it inside [lo, hi]: the smallest >= lo or the largest <= hi
  if (r < lo) r = q + P * std::ceil((lo - q) / P);
  else if (r > hi) r = q + P * std::floor((hi - q) / P);
  if (r >= lo && r <= hi) return OntoRange(l, r, inside);
  // None inside (the range is narrower than P): the representative nearest the range, the
  // largest below it or the smallest above it.
  const double k_below = std::floor((lo - q) / P);
  const double below = q + P * k_below, above = q + P * (k_below + 1);
  inside = false;
  return (l.lower - below <= above - l.upper) ? below : above;
}

std::vector<LimitViolation> WrapIntoJointRanges(const Model& model, VecIn q0, Eigen::Ref<VectorXd> q) {
  const int n = model.dof();
  CheckJointVector("q", q, n);
  CheckJointVector("q0", q0, n);
  std::vector<LimitViolation> outside;
  for (int i = 0; i < n; ++i) {
    const Joint& j = model.joints[static_cast<std::size_t>(i)];
    bool inside = true;
    q[i] = WrapJointValue(j, q[i], q0[i], inside);
    if (!inside) outside.push_back({i, q[i], j.limits.lower, j.limits.upper});
  }
  return outside;
}

namespace {

// Whether a whole turn of coordinate a is a whole number of turns of every joint it drives.
bool Periodic(const Joint& coordinate, int a, const Model& model, const JointCoupling& coupling) {
  if (coordinate.type == JointType::kPrismatic) return false;
  for (int k = 0; k < coupling.full_dof(); ++k) {
    if (coupling.independent_of(k) != a || coupling.multiplier(k) == 0) continue;
    const Joint& jk = model.joints[static_cast<std::size_t>(k)];
    if (jk.type == JointType::kPrismatic) return false;
    const double turns = coupling.multiplier(k) * jk.scale / coordinate.scale;  // turns of k per turn of a
    if (std::abs(turns - std::round(turns)) > 1e-12) return false;
  }
  return true;
}

}  // namespace

std::vector<LimitViolation> WrapIntoJointRanges(const std::vector<Joint>& coordinates, const Model& model,
                                                const JointCoupling& coupling, VecIn q0, Eigen::Ref<VectorXd> q) {
  const int n = coupling.dof();
  CheckJointVector("q", q, n);
  CheckJointVector("q0", q0, n);
  std::vector<LimitViolation> outside;
  for (int a = 0; a < n; ++a) {
    Joint j = coordinates[static_cast<std::size_t>(a)];
    if (j.type == JointType::kContinuous && (HasLowerLimit(j.limits) || HasUpperLimit(j.limits)))
      j.type = JointType::kRevolute;
    bool inside = true;
    q[a] = Periodic(j, a, model, coupling) ? WrapJointValue(j, q[a], q0[a], inside) : OntoRange(j.limits, q[a], inside);
    if (!inside) outside.push_back({a, q[a], j.limits.lower, j.limits.upper});
  }
  return outside;
}

}  // namespace chaindyn
