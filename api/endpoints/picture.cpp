// chaindyn/api/endpoints/picture.cpp — camera, image size and visuals checks of a picture.
#include "api/endpoints/picture.hpp"

#include <cmath>
#include <functional>

#include "api/wire/request.hpp"
#include "api/http/service.hpp"
#include "api/wire/writer.hpp"

namespace chaindyn::api::endpoints {

std::string ValueToJson(const Value& v) {
  Writer w(Format::kJson);
  std::function<void(const Value&)> emit = [&](const Value& x) {
    switch (x.kind) {
      case Kind::kNull: w.Null(); break;
      case Kind::kBool: w.Bool(x.boolean); break;
      case Kind::kNumber: w.Number(x.number); break;
      case Kind::kString: w.String(x.str()); break;
      case Kind::kArray:
        w.BeginArray();
        for (std::uint32_t i = 0; i < x.size; ++i) emit(x[i]);
        w.End();
        break;
      case Kind::kObject:
        w.BeginObject();
        for (std::uint32_t i = 0; i < x.size; ++i) {
          w.Key(x.members()[i].key);
          emit(x.members()[i].value);
        }
        w.End();
        break;
    }
  };
  emit(v);
  return w.Take();
}

render::Camera ReadCamera(const Value& v, const std::string& ptr) {
  ObjectReader c(v, ptr);
  render::Camera cam;
  if (const Value* p = c.Get("position")) cam.position = ReadVector3(*p, c.Pointer("position"), "position");
  if (const Value* t = c.Get("target")) cam.target = ReadVector3(*t, c.Pointer("target"), "target");
  if (const Value* u = c.Get("up")) cam.up = ReadVector3(*u, c.Pointer("up"), "up");
  cam.fov_deg = c.Number("fov_deg", cam.fov_deg);
  c.Finish();
  // Finite but far apart (1e308 m) overflows the viewing direction to inf/NaN, which the
  // camera checks would report as "up is parallel to the viewing direction".
  if (!std::isfinite((cam.target - cam.position).norm()))
    throw Invalid(c.Pointer("position"), "camera position and target are too far apart (their distance is not a finite number)");
  try {
    render::CheckCamera(cam);
  } catch (const chaindyn::InvalidArgument& e) {
    std::string arg = e.argument();
    if (arg.rfind("camera/", 0) == 0) arg = arg.substr(7);
    throw Invalid(ptr + "/" + arg, e.what());
  }
  return cam;
}

// A picture draws every <visual> with its own draw call (~1.4 ms each with llvmpipe), so robots
// with more visuals than --max-visuals are computed with but not drawn.
void CheckVisuals(const Limits& l, const urdf::Robot& robot, const std::string& ptr) {
  if (robot.visuals.size() > l.max_visuals)
    throw LimitExceeded(ptr, "the robot has " + std::to_string(robot.visuals.size()) +
                                 " visuals, more than the limit of " + std::to_string(l.max_visuals) +
                                 " for a picture (each is drawn on its own)",
                        "max-visuals", static_cast<double>(l.max_visuals));
}

void SetPictureBudget(const Call& call, render::RenderOptions& options) {
  options.max_triangles = call.service.limits().max_triangles;
  options.deadline = call.deadline;
}

void CheckImageSize(const Limits& l, int width, int height, const std::string& ptr) {
  for (auto [v, name] : {std::pair{width, "width"}, std::pair{height, "height"}})
    if (v < 1 || v > l.max_image_side)
      throw LimitExceeded(ptr + "/" + name, std::string(name) + " must be between 1 and " +
                                                std::to_string(l.max_image_side) + " pixels",
                          "max-image-side", l.max_image_side);
  if (static_cast<std::size_t>(width) * static_cast<std::size_t>(height) > l.max_pixels)
    throw LimitExceeded(ptr + "/width", std::to_string(width) + " x " + std::to_string(height) +
                                            " pixels is more than the limit of " + std::to_string(l.max_pixels),
                        "max-pixels", static_cast<double>(l.max_pixels));
}

}  // namespace chaindyn::api::endpoints
