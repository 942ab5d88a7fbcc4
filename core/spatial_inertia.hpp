// chaindyn/core/spatial_inertia.hpp — the spatial inertia G_b of a rigid body in a frame {b}
// (Modern Robotics 8.2.1), stored by its ten parameters and applied without 6x6 products.
//
//   G_b = [ I_c + m [c]^T[c]   m [c] ]      c   : centre of mass in {b}            (m)
//         [ m [c]^T            m 1   ]      I_c : rotational inertia about c,
//                                                 axes parallel to {b}          (kg m^2)
//   (book 8.32 with the COM frame moved by c; the top-left block is I_c - m [c]^2.)
#pragma once

#include "core/types.hpp"
#include "core/se3.hpp"

namespace chaindyn {

struct SpatialInertia {
  double mass = 0;                          // m
  Vector3d com = Vector3d::Zero();          // c in {b}
  Matrix3d inertia_com = Matrix3d::Zero();  // I_c

  SpatialInertia() = default;
  SpatialInertia(double m, const Vector3d& c, const Matrix3d& Ic) : mass(m), com(c), inertia_com(Ic) {}

  // From a 6x6 G_b in the book's form; throws InvalidArgument if it does not have that structure.
  static SpatialInertia FromMatrix(const Matrix6d& G);

  // Rotational inertia about the origin of {b}: I_o = I_c + m [c]^T [c].
  Matrix3d InertiaAtOrigin() const;
  Matrix6d matrix() const;

  // The same body seen from frame {a}, with X = T_{ab} (pose of {b} in {a}).
  SpatialInertia Transformed(const SE3& X_ab) const;
  // Sum of two bodies' inertias expressed in the same frame (merging fixed joints).
  SpatialInertia operator+(const SpatialInertia& o) const;
};

// The inertia as applied in the algorithms: G V = (I_o w + h x v, m v - h x w) with h = m c.
// Precomputed once per model so the recursions never rebuild I_o.
struct BodyInertia {
  double m = 0;
  Vector3d h = Vector3d::Zero();      // m c
  Matrix3d Io = Matrix3d::Zero();     // I_o

  BodyInertia() = default;
  explicit BodyInertia(const SpatialInertia& I)
      : m(I.mass), h(I.mass * I.com), Io(I.InertiaAtOrigin()) {}

  Vector6d operator*(const Vector6d& V) const {
    Vector6d out;
    const auto w = V.head<3>();
    const auto v = V.tail<3>();
    out.head<3>() = Io * w + h.cross(v);
    out.tail<3>() = m * v - h.cross(w);
    return out;
  }
  Matrix6d matrix() const;
};

}  // namespace chaindyn
