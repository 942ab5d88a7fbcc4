// chaindyn/core/inverse_dynamics.hpp — recursive Newton-Euler inverse dynamics
// (Modern Robotics 8.3.2, "Newton-Euler Inverse Dynamics Algorithm", here on trees).
//
//   tau = M(q) qdd + c(q, qd) + g(q) + J^T(q) F_tip                                 (8.1)
//
// Initialisation: V_0 = 0, Vdot_0 = (0, -g), F_{n+1} = F_tip in the tip frame {n+1}.
// Forward iterations, base to tip (i = 1..n):
//   T_{i,i-1} = exp(-[A_i] q_i) M_{i,i-1}
//   V_i       = [Ad_{T_{i,i-1}}] V_{i-1} + A_i qd_i
//   Vdot_i    = [Ad_{T_{i,i-1}}] Vdot_{i-1} + [ad_{V_i}] A_i qd_i + A_i qdd_i
// Backward iterations, tip to base (i = n..1):
//   F_i   = [Ad_{T_{i+1,i}}]^T F_{i+1} + G_i Vdot_i - [ad_{V_i}]^T G_i V_i
//   tau_i = F_i^T A_i
// On a tree, "i-1" is the parent lambda(i) and the outboard term sums over the children of i;
// F_tip enters at the body that carries the tip frame.
//
// Units: q (rad | m), qd (rad/s | m/s), qdd (rad/s^2 | m/s^2), tau (N m | N); all (n x 1).
//
// Floating base (core/floating_base.hpp: q nq = n + 7, qd / qdd / tau nv = n + 6): the root
// link {b} is body 0 of the recursion with a given twist and acceleration,
//   V_root = V_b,   Vdot_root = Vdot_b + (0, -R_sb^T g)     (gravity as the fake acceleration, in {b})
// the joints' forward pass starts from the root instead of a fixed base, and the backward pass
// ends at it:
//   F_root = G_root Vdot_root - [ad_{V_root}]^T G_root V_root + sum_{children c} [Ad_{T_{c,b}}]^T F_c
//            (+ F_tip carried to {b} when the tip frame is on the root link)
//   tau    = [F_root, tau_1..tau_n]: F_root is the wrench on the root in {b} (zero for a free robot).
#pragma once

#include <vector>

#include "core/data.hpp"
#include "core/loads.hpp"

namespace chaindyn {

// Every term of the recursion for one body, as the book names them (all in {i}).
struct LinkTerms {
  // V_i = twist_from_parent + twist_added
  Vector6d twist_from_parent;    // [Ad_{T_{i,i-1}}] V_{i-1}
  Vector6d twist_added;          // A_i qd_i
  Vector6d V;                    // V_i
  // Vdot_i = accel_from_parent + velocity_product + accel_added
  Vector6d accel_from_parent;    // [Ad_{T_{i,i-1}}] Vdot_{i-1}  (carries -g)
  Vector6d velocity_product;     // [ad_{V_i}] A_i qd_i
  Vector6d accel_added;          // A_i qdd_i
  Vector6d Vd;                   // Vdot_i
  // F_i = wrench_outboard + wrench_tip + rigid_body
  Vector6d wrench_outboard;      // sum over children j of [Ad_{T_{j,i}}]^T F_j
  Vector6d wrench_tip;           // [Ad_{T_{n+1,i}}]^T F_tip if the tip frame is on body i, else 0
  Vector6d inertial;             // G_i Vdot_i
  Vector6d gyroscopic;           // -[ad_{V_i}]^T G_i V_i
  Vector6d rigid_body;           // G_i Vdot_i - [ad_{V_i}]^T G_i V_i
  Vector6d F;                    // F_i
  double tau = 0;                // F_i^T A_i: the component of the wrench that does work
};

struct InverseDynamicsTerms {
  std::vector<LinkTerms> links;  // one per body, resized on first use
  // Floating models: the root's terms (twist_from_parent = 0, twist_added = V_b,
  // accel_from_parent = (0, -g_b), accel_added = Vdot_b, tau = 0; F = the root wrench).
  bool floating = false;
  LinkTerms root;
};

// tau for the model's gravity and no tip wrench. Returns data.tau.
const VectorXd& InverseDynamics(const Model& model, Data& data, VecIn q, VecIn qd, VecIn qdd);
// tau under `loads`; if `terms` is non-null, every term of the recursion is recorded there.
const VectorXd& InverseDynamics(const Model& model, Data& data, VecIn q, VecIn qd, VecIn qdd,
                                const Loads& loads, InverseDynamicsTerms* terms = nullptr);

namespace detail {
// Checks the loads against the model and resolves tip_frame = -1; used by every entry point.
int CheckLoads(const Model& model, const Loads& loads);
// The recursion itself, unchecked (sizes and finiteness are the caller's job).
// tip_frame must be a valid frame index. Fixed models only (q, qd, qdd: n entries).
void Rnea(const Model& model, Data& data, VecIn q, VecIn qd, VecIn qdd, const Vector3d& gravity,
          const Vector6d& f_tip, int tip_frame, InverseDynamicsTerms* terms);
// The joints' recursion from a root with twist *V0 (nullptr: at rest) and acceleration Vd0, both
// in the root frame; tau_i goes to data.tau[offset + i] (q, qd, qdd: the n joint entries).
void RneaFromRoot(const Model& model, Data& data, VecIn q, VecIn qd, VecIn qdd, const Vector6d* V0,
                  const Vector6d& Vd0, const Vector6d& f_tip, int tip_frame, InverseDynamicsTerms* terms,
                  int offset);
// Floating models, unchecked: q (nq), qd and qdd (nv) complete; data.tau (nv) = [F_root, tau].
// Also data.oMb = T_sb, data.V_root, data.Vd_root, data.F_root.
void RneaFloating(const Model& model, Data& data, VecIn q, VecIn qd, VecIn qdd, const Vector3d& gravity,
                  const Vector6d& f_tip, int tip_frame, InverseDynamicsTerms* terms);
}  // namespace detail

}  // namespace chaindyn
