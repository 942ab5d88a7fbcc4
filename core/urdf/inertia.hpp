// chaindyn/core/urdf/inertia.hpp — the checks on a URDF <inertial> (internal to chaindyn_urdf).
//
// CAD exports round, so the loader refuses only what makes the dynamics of the moving part
// undefined and warns about the rest (docs/urdf.md, "Inertias"). An inertia is judged against
// a physical scale, not only against itself: with principal moments l1 <= l2 <= l3 of the
// rotational inertia I (at the COM, in the <inertial> frame), the link's mass m and the robot's
// length scale L (RobotLengthScale, robot.cpp), the noise level is
//   eps = max(1e-9 l3, 1e-9 m L^2 + 1e-12 kg m^2).
// A moving link (or one merged into a moving body):
//   refused:  a non-finite value, mass < 0, l1 < -eps;
//   clamped:  -eps <= l1 < 0 -> I = V diag(max(l, 0)) V^T, or I = 0 when l3 <= eps too (the
//             whole tensor is rounding dust), warning kWarnInertiaClamped;
//   warned:   l3 > l1 + l2 + 1e-4 (l1 + l2 + l3) (triangle inequality), kWarnTriangleInequality;
//             a zero moment with a non-zero one (a rod), kWarnInertiaZeroMoment;
//   silent:   I = 0 (a point mass, as the book's 2R arm).
// A link welded to the fixed base (merged into it through fixed joints) never enters the
// dynamics: its inertia is not judged; one that would be refused gets kWarnInertiaIgnored.
// strict = true refuses, as before, everywhere (welded links too): a non-finite value, mass < 0,
// l1 <= 0 unless I = 0, and the triangle inequality broken.
#pragma once

#include <string>
#include <vector>

#include "core/spatial_inertia.hpp"
#include "core/urdf/robot.hpp"

namespace chaindyn::urdf::detail {

// mass m and rotational inertia I_c about the COM, in the inertial frame.
struct InertialValues {
  double mass = 0;
  Matrix3d I = Matrix3d::Zero();
};

// How one link's inertia is judged.
struct InertiaContext {
  bool strict = false;
  bool welded = false;      // merged into the fixed base: never enters the dynamics
  double length_scale = 0;  // L (m): the robot's extent at q = 0
};

// Absolute floor of the noise level (kg m^2).
inline constexpr double kInertiaNoiseFloor = 1e-12;
// Relative noise level, of l3 and of m L^2.
inline constexpr double kInertiaNoiseRelative = 1e-9;

// The noise level eps above for mass m, largest principal moment l3 and length scale L.
double InertiaNoiseLevel(double mass, double l3, double length_scale);

// The checked (and possibly clamped) inertia: mass and I (a welded link that would be refused
// comes back as zero). Throws UrdfError naming link `link`; appends warnings.
InertialValues CheckInertia(const InertialValues& in, const std::string& link, const InertiaContext& context,
                            std::vector<Warning>& warnings);

}  // namespace chaindyn::urdf::detail
