// chaindyn/core/contact.hpp — rigid contact with Coulomb friction, solved at the velocity level
// once per time step (the contact step of Simulate, core/simulate.hpp).
//
// Contact belongs to the simulation, not to the dynamics: this file sees only M(q), the free
// velocity and the contact Jacobians. Where the contacts are (the narrow phase) comes from a
// CollisionDetector, the one small interface the geometry library (contact/) implements.
//
// The scheme (a Stewart-Trinkle / Anitescu time step, solved by projected Gauss-Seidel):
//   v_free = qd_k + dt qdd_k                       the smooth step (qdd_k = FD(q_k, qd_k, tau))
//   v+     = v_free + M^-1 J^T lambda              the contact impulses lambda (3 per contact)
//   q_k+1  = q_k + dt v+,  qd_k+1 = v+             (the semi-implicit Euler position update)
// Per contact c (frame: normal n_c, tangents t1_c, t2_c; J_c = the 3 x n Jacobian of the
// relative velocity u_c = v_a(p_c) - v_b(p_c) in that frame; W = J M^-1 J^T the Delassus
// operator, from the LDL^T factorisation of M):
//   normal:   lambda_n >= 0,  u_n+ >= target_n,  lambda_n (u_n+ - target_n) = 0
//   friction: |lambda_t| <= mu lambda_n (the Coulomb cone), lambda_t opposing u_t+ when sliding
// target_n (m/s), the normal velocity the step must reach:
//   - gap g = -depth > 0 (a speculative contact within `margin`): -g / dt (the body may close
//     the gap in this step, not more: no penetration from an impact);
//   - an impact (the step would close the gap, and the approach speed -u_n_free is above
//     2 dt |gravity|, restitution e > 0): max(that, e (-u_n_k - dt |g|)), the restitution's normal
//     velocity ratio on the approach speed at the start of the step; the dt |g| keeps a bounce
//     at e = 1 from gaining the energy gravity adds in the step (semi-implicit Euler moves the
//     body up with the new velocity);
//   - penetration d = depth > slop: a Baumgarte bias min(beta (d - slop) / dt, -u_n_free):
//     a body pushed out moves at most as fast as it came in.
// Energy: the impulses may not add kinetic energy, K(v+) <= K(v_free) (K = 1/2 v^T M v at q_k).
// When the bias or the restitution would (several simultaneous impacts can), the step is solved
// again without them, and if still above, lambda is scaled down until it holds.
// Units: lambda (N s), forces = lambda / dt (N), velocities (m/s), depth (m).
#pragma once

#include <string>
#include <vector>

#include "core/data.hpp"

namespace chaindyn {

// The environment id of the ground plane (ContactPoint::other when other_body < 0).
inline constexpr int kGround = -1;

// One contact point between robot body `body` and either another robot body (`other_body` >= 0:
// self contact) or the environment (`other_body` = -1, `other` = kGround or an obstacle index).
struct ContactPoint {
  int body = 0;
  int other_body = -1;
  int other = kGround;
  Vector3d point = Vector3d::Zero();    // in {s}
  Vector3d normal = Vector3d::UnitZ();  // unit, in {s}: the direction `body` is pushed
  double depth = 0;                     // penetration (m, > 0), or minus the gap (< 0, speculative)
};

// The narrow phase: where the robot touches itself and its world at a configuration.
class CollisionDetector {
 public:
  virtual ~CollisionDetector() = default;
  // data.oMi holds T_{0,i}(q) of every body (ForwardKinematics at q). Appends every contact
  // whose depth is above -margin (gaps up to `margin` are reported as negative depths).
  virtual void Detect(const Model& model, const Data& data, double margin, std::vector<ContactPoint>& contacts) = 0;
};

struct ContactSettings {
  CollisionDetector* detector = nullptr;  // null: no contact (Simulate as without this)
  double friction = 0.8;                  // Coulomb coefficient mu >= 0, between any two surfaces
  double restitution = 0;                 // normal velocity ratio of an impact, in [0, 1]
  double margin = 0.01;                   // speculative contact distance (m), >= 0
  double slop = 5e-4;                     // penetration left uncorrected (m), >= 0
  double baumgarte = 0.2;                 // penetration correction per step (fraction), in [0, 1]
  int max_iterations = 300;               // projected Gauss-Seidel sweeps, >= 1
  double tolerance = 1e-7;                // sweep convergence: max |d lambda| <= tolerance max |lambda|
  double warn_penetration = 5e-3;         // a `penetration` warning above this depth (m)
  double fail_penetration = 0.1;          // the run stops above this depth (m)
  bool record_contacts = false;           // keep each record's contact list
};

// One solved contact: its point and the force the other body (or the world) applies on `body`.
struct ContactForce {
  int body = 0, other_body = -1, other = kGround;
  Vector3d point = Vector3d::Zero();           // {s}
  Vector3d normal = Vector3d::UnitZ();         // {s}
  double depth = 0;                            // m (negative: a gap)
  double normal_force = 0;                     // lambda_n / dt (N), >= 0
  Vector3d friction_force = Vector3d::Zero();  // (lambda_t1 t1 + lambda_t2 t2) / dt (N), in {s}
};

// The workspace and the result of one contact step.
struct ContactStep {
  std::vector<ContactPoint> points;  // from the detector
  std::vector<ContactForce> forces;  // the active ones (normal force > 0, or a gap below 0.01 mm)
  MatrixXd J, MiJT, W;               // (3m x n), (n x 3m), (3m x 3m)
  VectorXd lambda, u_free, target, v;
  int iterations = 0;
  bool converged = true;
  double max_depth = 0;  // deepest penetration this step (m)
  double loss = 0;       // -lambda . J (qd_k + v+) / 2: the impulses' work (J), >= 0 in practice
};

// One contact step at q_k (oMi in data, M(q_k) in Mq): detects, builds J, W, solves for lambda and
// returns v+ in step.v. qd_k is the velocity at the start of the step (for the energy account),
// v_free the smooth step's. Returns false if the solver's result is not finite.
bool SolveContactStep(const Model& model, Data& data, const MatrixXd& Mq, VecIn qd_k, VecIn v_free, double dt,
                      const Vector3d& gravity, const ContactSettings& settings, ContactStep& step);

// Throws InvalidArgument("contact", ...) naming the setting out of range.
void CheckContactSettings(const ContactSettings& settings);

}  // namespace chaindyn
