// chaindyn/core/checks.hpp — argument checks at the public entry points. Each throws
// InvalidArgument naming the argument and the expected size, e.g.
//   "q has 5 entries, the robot has 6 joints".
#pragma once

#include "core/model.hpp"

namespace chaindyn {

// v has `n` entries, all finite.
void CheckJointVector(const char* argument, VecIn v, int n);
// v is finite.
void CheckFinite3(const char* argument, const Vector3d& v);
void CheckFinite6(const char* argument, const Vector6d& v);
// frame is a valid frame index of the model.
void CheckFrameIndex(const char* argument, const Model& model, int frame);
// dt > 0 and finite.
void CheckTimeStep(double dt);

}  // namespace chaindyn
