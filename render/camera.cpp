#include "render/camera.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace chaindyn::render {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

void CheckFinite(const char* name, const Vector3d& v) {
  if (!v.allFinite()) throw InvalidArgument(name, std::string(name) + " is not finite");
}

struct Basis {
  Vector3d r, u, f;
};

Basis MakeBasis(const Vector3d& position, const Vector3d& target, const Vector3d& up) {
  Basis b;
  b.f = (target - position).normalized();
  b.r = b.f.cross(up).normalized();
  b.u = b.r.cross(b.f);
  return b;
}

}  // namespace

void CheckCamera(const Camera& c) {
  CheckFinite("camera/position", c.position);
  CheckFinite("camera/target", c.target);
  CheckFinite("camera/up", c.up);
  if (!std::isfinite(c.fov_deg) || c.fov_deg < 1 || c.fov_deg > 170)
    throw InvalidArgument("camera/fov_deg", "camera fov_deg must be in [1, 170] degrees");
  const Vector3d d = c.target - c.position;
  if (d.norm() < 1e-9) throw InvalidArgument("camera/target", "camera target equals its position");
  if (c.up.norm() < 1e-12) throw InvalidArgument("camera/up", "camera up is zero");
  if (d.normalized().cross(c.up.normalized()).norm() < 1e-6)
    throw InvalidArgument("camera/up", "camera up is parallel to the viewing direction");
}

Camera AutoCamera(const std::vector<Vector3d>& points_in, double aspect, double fov_deg, double margin) {
  if (!(aspect > 0) || !std::isfinite(aspect)) throw InvalidArgument("aspect", "aspect must be positive");
  if (!std::isfinite(fov_deg) || fov_deg < 1 || fov_deg > 170)
    throw InvalidArgument("camera/fov_deg", "camera fov_deg must be in [1, 170] degrees");
  Eigen::AlignedBox3d box;
  for (const Vector3d& p : points_in)
    if (p.allFinite()) box.extend(p);
  if (box.isEmpty()) box = Eigen::AlignedBox3d(Vector3d::Zero(), Vector3d::Zero());
  std::vector<Vector3d> points;
  points.reserve(points_in.size() + 8);
  for (const Vector3d& p : points_in)
    if (p.allFinite()) points.push_back(p);
  // a robot smaller than 5 cm is still shown as a 5 cm scene
  if (box.sizes().maxCoeff() < 0.05) {
    const Eigen::AlignedBox3d pad(box.center() - Vector3d::Constant(0.025), box.center() + Vector3d::Constant(0.025));
    for (int c = 0; c < 8; ++c) points.push_back(pad.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)));
  }

  const double az = kAutoAzimuthDeg * kDeg, el = kAutoElevationDeg * kDeg;
  const Vector3d d(std::cos(az) * std::cos(el), std::sin(az) * std::cos(el), std::sin(el));  // target -> camera
  Camera cam;
  cam.up = Vector3d::UnitZ();
  cam.fov_deg = fov_deg;
  const double m = std::clamp(1.0 - 2.0 * margin, 0.1, 1.0);
  const double ty = std::tan(0.5 * fov_deg * kDeg) * m, tx = ty * aspect;
  const Basis b = MakeBasis(d, Vector3d::Zero(), cam.up);  // the basis depends on d only

  // Point p relative to the target: x = rel.r, y = rel.u, depth from the camera D + z, z = rel.f.
  // Inside the frustum: |x| <= tx (D + z), |y| <= ty (D + z)  =>  D >= |x|/tx - z, |y|/ty - z.
  auto distance = [&](const Vector3d& target) {
    double D = 1e-3;
    for (const Vector3d& p : points) {
      const Vector3d rel = p - target;
      const double x = rel.dot(b.r), y = rel.dot(b.u), z = rel.dot(b.f);
      D = std::max({D, std::abs(x) / tx - z, std::abs(y) / ty - z});
    }
    return D;
  };
  Vector3d target = box.center();
  for (int iter = 0; iter < 6; ++iter) {
    const double D = distance(target);
    // centre the projected extents: move the target in the image plane by their mid-point
    double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
    for (const Vector3d& p : points) {
      const Vector3d rel = p - target;
      const double depth = D + rel.dot(b.f);
      const double px = rel.dot(b.r) / depth, py = rel.dot(b.u) / depth;
      xmin = std::min(xmin, px), xmax = std::max(xmax, px), ymin = std::min(ymin, py), ymax = std::max(ymax, py);
    }
    target += b.r * (0.5 * (xmin + xmax) * D) + b.u * (0.5 * (ymin + ymax) * D);
  }
  cam.target = target;
  cam.position = target + distance(target) * d;
  return cam;
}

Camera AutoCamera(const Eigen::AlignedBox3d& bounds, double aspect, double fov_deg, double margin) {
  std::vector<Vector3d> corners;
  if (!bounds.isEmpty())
    for (int c = 0; c < 8; ++c) corners.push_back(bounds.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)));
  return AutoCamera(corners, aspect, fov_deg, margin);
}

Eigen::Matrix4d ViewMatrix(const Camera& c) {
  const Basis b = MakeBasis(c.position, c.target, c.up);
  Eigen::Matrix4d V = Eigen::Matrix4d::Identity();
  V.row(0).head<3>() = b.r.transpose();
  V.row(1).head<3>() = b.u.transpose();
  V.row(2).head<3>() = -b.f.transpose();
  V.topRightCorner<3, 1>() = -V.topLeftCorner<3, 3>() * c.position;
  return V;
}

Eigen::Matrix4d ProjectionMatrix(double fov_deg, double aspect, double n, double f) {
  const double t = 1.0 / std::tan(0.5 * fov_deg * kDeg);
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = t / aspect;
  P(1, 1) = t;
  P(2, 2) = -(f + n) / (f - n);
  P(2, 3) = -2 * f * n / (f - n);
  P(3, 2) = -1;
  return P;
}

Eigen::Vector2d ProjectToPixel(const Camera& c, int width, int height, const Vector3d& p) {
  const Eigen::Vector4d e = ViewMatrix(c) * p.homogeneous();
  if (e.z() >= 0) return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  const double t = std::tan(0.5 * c.fov_deg * kDeg), aspect = double(width) / height;
  const double xn = (e.x() / -e.z()) / (aspect * t), yn = (e.y() / -e.z()) / t;
  return Eigen::Vector2d(0.5 * (xn + 1) * width, 0.5 * (1 - yn) * height);
}

}  // namespace chaindyn::render
