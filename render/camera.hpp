// chaindyn/render/camera.hpp — a pinhole camera in the base (world) frame, Z-up, and the
// automatic 3/4 view that frames a box.
//
// View (look-at): forward f = (target - position)/|.|, right r = f x up / |.|, true up u = r x f;
//   world -> eye:  R_ew = [r; u; -f] (rows), p_e = R_ew (p_w - position)  (OpenGL eye: -z forward).
// Projection: symmetric perspective, vertical field of view fov_deg, aspect = width / height:
//   x_ndc = (x_e / -z_e) / (aspect tan(fov/2)),  y_ndc = (y_e / -z_e) / tan(fov/2).
#pragma once

#include <vector>

#include <Eigen/Geometry>

#include "core/types.hpp"

namespace chaindyn::render {

struct Camera {
  Vector3d position{2, 1.5, 1.2};  // metres, world frame
  Vector3d target{0, 0, 0.4};      // the point at the image centre
  Vector3d up{0, 0, 1};            // world direction shown upwards
  double fov_deg = 40;             // vertical field of view, degrees, in [1, 170]
};

// The 3/4 view used by default: camera azimuth 35 deg from +x towards +y, elevation 22 deg.
inline constexpr double kAutoAzimuthDeg = 35;
inline constexpr double kAutoElevationDeg = 22;

// Throws InvalidArgument("camera/position", ...) etc. for non-finite values, position == target,
// up parallel to the viewing direction, fov_deg outside [1, 170].
void CheckCamera(const Camera& camera);

// The camera of the 3/4 view that shows every point (world, metres) with `margin` (fraction of
// the image width/height left free on each side, 0..0.5) at this aspect ratio, the points'
// projected extent centred in the image and touching the margins on one axis.
Camera AutoCamera(const std::vector<Vector3d>& points, double aspect, double fov_deg = 40, double margin = 0.08);
// Same for the 8 corners of a box.
Camera AutoCamera(const Eigen::AlignedBox3d& bounds, double aspect, double fov_deg = 40, double margin = 0.08);

// R_ew and p_e as a 4x4 world -> eye matrix (column-major, as OpenGL wants).
Eigen::Matrix4d ViewMatrix(const Camera& camera);
// The OpenGL perspective matrix for [near, far] (metres, 0 < near < far).
Eigen::Matrix4d ProjectionMatrix(double fov_deg, double aspect, double near, double far);
// Pixel (x right, y down, origin top-left; continuous coordinates) where world point p appears,
// or (NaN, NaN) behind the camera. For tests and captions.
Eigen::Vector2d ProjectToPixel(const Camera& camera, int width, int height, const Vector3d& p);

}  // namespace chaindyn::render
