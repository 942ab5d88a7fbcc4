// chaindyn/core/loads.hpp — the environment of a dynamics query: gravity and the tip wrench.
#pragma once

#include "core/types.hpp"

namespace chaindyn {

class Model;

struct Loads {
  // g in the base frame (m/s^2). Vdot_0 = (0, -g) in the recursion.
  Vector3d gravity{0, 0, -9.81};
  // F_tip = (m, f): the wrench the end-effector applies to the environment, in the tip frame
  // {n+1} (N m, N). The recursion starts the backward pass with F_{n+1} = F_tip.
  Vector6d f_tip = Vector6d::Zero();
  // Index of the tip frame {n+1} in model.frames; -1 = the model's default tip frame.
  int tip_frame = -1;

  // The model's gravity, no tip wrench.
  static Loads Of(const Model& model);
  static Loads NoGravity() {
    Loads l;
    l.gravity.setZero();
    return l;
  }
};

}  // namespace chaindyn
