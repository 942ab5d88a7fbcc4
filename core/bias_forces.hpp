// chaindyn/core/bias_forces.hpp — the separate terms of the equations of motion
// (Modern Robotics 8.3.3, the book's names), each one inverse-dynamics call:
//
//   tau = M(q) qdd + c(q, qd) + g(q) + J^T(q) F_tip                                 (8.1)
//
//   VelQuadraticForces(q, qd)       c(q, qd)    = ID(q, qd, qdd = 0, g = 0, F_tip = 0)
//   GravityForces(q, gravity)       g(q)        = ID(q, 0, 0, gravity, F_tip = 0)
//   EndEffectorForces(q, F_tip)     J^T F_tip   = ID(q, 0, 0, g = 0, F_tip)
//
// J is the body Jacobian of the tip frame {n+1} (F_tip is the wrench the end-effector applies
// to the environment, in {n+1}, (m, f) in N m and N). Each returns (n x 1) in N m | N, held in
// data.tau (overwritten by the next algorithm call on the same Data).
// Floating base: q nq, qd nv, each returns nv entries [root wrench in {b}, joints]; g(q) depends on
// the root's orientation (gravity in {s}), c(q, qd) on V_b.
#pragma once

#include "core/data.hpp"

namespace chaindyn {

const VectorXd& VelQuadraticForces(const Model& model, Data& data, VecIn q, VecIn qd);
// gravity: g in the base frame (m/s^2).
const VectorXd& GravityForces(const Model& model, Data& data, VecIn q, const Vector3d& gravity);
// tip_frame: index into model.frames of {n+1}; -1 = the model's tip frame (ResolveTipFrame).
const VectorXd& EndEffectorForces(const Model& model, Data& data, VecIn q, const Vector6d& f_tip,
                                  int tip_frame = -1);

}  // namespace chaindyn
