#include "core/spatial_inertia.hpp"

#include "core/rigid_body_motions.hpp"

#include <cmath>

namespace chaindyn {

SpatialInertia SpatialInertia::FromMatrix(const Matrix6d& G) {
  const double m = G(3, 3);
  if (!G.allFinite()) throw InvalidArgument("G", "spatial inertia has non-finite entries");
  const Matrix6d Gs = 0.5 * (G + G.transpose());
  const double scale = std::max(1.0, G.cwiseAbs().maxCoeff());
  if ((G - Gs).cwiseAbs().maxCoeff() > 1e-9 * scale)
    throw InvalidArgument("G", "spatial inertia is not symmetric");
  if (!((G.bottomRightCorner<3, 3>() - m * Matrix3d::Identity()).cwiseAbs().maxCoeff() <= 1e-9 * scale))
    throw InvalidArgument("G", "spatial inertia's bottom-right block is not m * I");
  Vector3d c = Vector3d::Zero();
  if (m > 0) c = so3ToVec(G.topRightCorner<3, 3>()) / m;
  const Matrix3d C = VecToso3(c);
  // G_tl = I_c - m [c]^2  =>  I_c = G_tl + m [c]^2
  const Matrix3d Ic = G.topLeftCorner<3, 3>() + m * C * C;
  return SpatialInertia(m, c, 0.5 * (Ic + Ic.transpose()));
}

Matrix3d SpatialInertia::InertiaAtOrigin() const {
  const Matrix3d C = VecToso3(com);
  return inertia_com - mass * C * C;
}

Matrix6d SpatialInertia::matrix() const { return BodyInertia(*this).matrix(); }

Matrix6d BodyInertia::matrix() const {
  Matrix6d G;
  const Matrix3d H = VecToso3(h);
  G.topLeftCorner<3, 3>() = Io;
  G.topRightCorner<3, 3>() = H;
  G.bottomLeftCorner<3, 3>() = H.transpose();
  G.bottomRightCorner<3, 3>() = m * Matrix3d::Identity();
  return G;
}

SpatialInertia SpatialInertia::Transformed(const SE3& X_ab) const {
  // COM moves as a point; the COM inertia rotates as R I_c R^T.
  return SpatialInertia(mass, X_ab.transformPoint(com), X_ab.R * inertia_com * X_ab.R.transpose());
}

SpatialInertia SpatialInertia::operator+(const SpatialInertia& o) const {
  const double m = mass + o.mass;
  if (m <= 0) return SpatialInertia(0, Vector3d::Zero(), inertia_com + o.inertia_com);
  const Vector3d c = (mass * com + o.mass * o.com) / m;
  // Parallel-axis theorem: each body's COM inertia moved to the combined COM.
  auto shifted = [&](const SpatialInertia& b) {
    const Matrix3d D = VecToso3(b.com - c);
    return Matrix3d(b.inertia_com - b.mass * D * D);
  };
  return SpatialInertia(m, c, shifted(*this) + shifted(o));
}

}  // namespace chaindyn
