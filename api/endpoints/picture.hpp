// chaindyn/api/endpoints/picture.hpp — what every request that draws checks: the camera,
// the image size and the robot's number of visuals (POST /render, POST /simulate "render",
// the frames of a simulation).
#pragma once

#include <string>

#include "api/limits.hpp"
#include "api/route.hpp"
#include "api/wire/value.hpp"
#include "core/urdf/robot.hpp"
#include "render/renderer.hpp"

namespace chaindyn::api::endpoints {

// {"position", "target", "up", "fov_deg"} at `ptr`; 400 naming the field when the camera is
// not usable (position at the target, up parallel to the viewing direction, ...).
render::Camera ReadCamera(const Value& v, const std::string& ptr);
// 400 limit-exceeded (max-visuals) for a robot with more <visual>s than a picture draws.
void CheckVisuals(const Limits& l, const urdf::Robot& robot, const std::string& ptr);
// The picture's bounds for `call`: --max-triangles (422 above, counted before drawing) and the
// request's compute deadline (503 past it, checked before each drawable).
void SetPictureBudget(const Call& call, render::RenderOptions& options);
// 400 limit-exceeded (max-image-side, max-pixels) for width x height at `ptr`.
void CheckImageSize(const Limits& l, int width, int height, const std::string& ptr);
// A request value written back as JSON text (the camera object is stored verbatim).
std::string ValueToJson(const Value& v);

}  // namespace chaindyn::api::endpoints
