#include "core/checks.hpp"

#include <cmath>

namespace chaindyn {

void CheckJointVector(const char* argument, VecIn v, int n) {
  if (v.size() != n)
    throw InvalidArgument(argument, std::string(argument) + " has " + std::to_string(v.size()) +
                                        " entries, the robot has " + std::to_string(n) + " joints");
  for (Eigen::Index k = 0; k < v.size(); ++k)
    if (!std::isfinite(v[k]))
      throw InvalidArgument(argument, std::string(argument) + "[" + std::to_string(k) + "] is not finite");
}

void CheckFinite3(const char* argument, const Vector3d& v) {
  if (!v.allFinite()) throw InvalidArgument(argument, std::string(argument) + " is not finite");
}

void CheckFinite6(const char* argument, const Vector6d& v) {
  if (!v.allFinite()) throw InvalidArgument(argument, std::string(argument) + " is not finite");
}

void CheckFrameIndex(const char* argument, const Model& model, int frame) {
  if (frame < 0 || frame >= static_cast<int>(model.frames.size()))
    throw InvalidArgument(argument, std::string(argument) + " index " + std::to_string(frame) +
                                        " is out of range (the robot has " +
                                        std::to_string(model.frames.size()) + " frames)");
}

void CheckTimeStep(double dt) {
  if (!(dt > 0) || !std::isfinite(dt)) throw InvalidArgument("dt", "dt must be finite and > 0");
}

}  // namespace chaindyn
