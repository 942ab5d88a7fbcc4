// chaindyn/core/urdf/inertia.hpp — the checks on a URDF <inertial> (internal to chaindyn_urdf).
//
// CAD exports round, so the loader refuses only what makes the dynamics undefined and warns
// about the rest (docs/urdf.md, "Inertias"). With principal moments l1 <= l2 <= l3 of the
// rotational inertia I (at the COM, in the <inertial> frame):
//   refused:  a non-finite value, mass < 0, l1 < -1e-9 * l3 (or any l < 0 with l3 <= 0);
//   clamped:  -1e-9 * l3 <= l1 < 0 -> I = V diag(max(l, 0)) V^T, warning kWarnInertiaClamped;
//   warned:   l3 > l1 + l2 + 1e-4 (l1 + l2 + l3) (triangle inequality), kWarnTriangleInequality;
//             a zero moment with a non-zero one (a rod), kWarnInertiaZeroMoment;
//   silent:   I = 0 (a point mass, as the book's 2R arm).
// strict = true refuses, as before: l1 <= 0 unless I = 0, and the triangle inequality broken.
#pragma once

#include <string>
#include <vector>

#include "core/spatial_inertia.hpp"
#include "core/urdf/robot.hpp"

namespace chaindyn::urdf::detail {

// mass m, COM c and rotational inertia I_c about the COM, all in the inertial frame.
struct InertialValues {
  double mass = 0;
  Matrix3d I = Matrix3d::Zero();
};

// The checked (and possibly clamped) I; throws UrdfError naming link `link`; appends warnings.
Matrix3d CheckInertia(const InertialValues& in, const std::string& link, bool strict, std::vector<Warning>& warnings);

}  // namespace chaindyn::urdf::detail
