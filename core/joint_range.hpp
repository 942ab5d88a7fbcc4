// chaindyn/core/joint_range.hpp — a joint vector brought into the joint ranges by whole turns
// (for a numerical inverse-kinematics solution, book 6.2: the Newton iterates do not see the
// limits, so a revolute joint may end any number of turns away from its range).
//
// A rotating joint's motion exp([A] q) (book 3.51, 3.88; |omega| = scale) is periodic in q with
// the period P = 2 pi / scale (2 pi for every URDF joint): q and q + k P (k integer) give the same
// pose. Per joint i, with the seed q0_i (where the search started):
//   prismatic                 never wrapped: q_i stays as it is
//   continuous, or revolute   q_i <- the representative in (-P/2, P/2]:
//   without a finite limit         q_i - P ceil((q_i - P/2) / P)            ((-pi, pi] for P = 2 pi)
//   (lower == upper counts as none, core/joint_limits.hpp)
//   revolute with a range     q_i <- among the representatives q_i + k P within [lower, upper],
//   (or one finite limit)
//                                  the one nearest the seed: k = round((q0_i - q_i) / P), moved
//                                  to the nearest k whose representative lies in the range
//                                  (a range narrower than P holds at most one; a wider one
//                                  several, and the nearest keeps the solution near the seed)
//                             none in the range: q_i <- the representative nearest the range,
//                                  and the joint is reported outside its limits
// A value within kJointRangeTolerance of a limit counts as on it and is put on it (rounding of
// the iterates, not a violation); any joint still outside [lower, upper] is reported.
// Units: q, q0 in rad (revolute, continuous) or m (prismatic); P in rad.
#pragma once

#include <vector>

#include "core/joint_coupling.hpp"
#include "core/joint_limits.hpp"
#include "core/model.hpp"

namespace chaindyn {

inline constexpr double kJointRangeTolerance = 1e-9;  // rad or m

// One joint: the representative of q by the rule above for the seed q0; `inside` is false if
// the value returned is outside the joint's position limits.
double WrapJointValue(const Joint& joint, double q, double q0, bool& inside);

// Wraps every joint of q (n x 1) in place, by the rule above with the seed q0 (n x 1).
// Returns the joints outside their position limits afterwards (index, value returned, limits),
// in joint order; empty when q is within every range.
// Throws InvalidArgument("q" | "q0") for a wrong size or a non-finite entry.
std::vector<LimitViolation> WrapIntoJointRanges(const Model& model, VecIn q0, Eigen::Ref<VectorXd> q);

// A robot with mimic joints (core/joint_coupling.hpp, q_full = G q + o): wraps its independent
// coordinates q (n x 1) the same way, against `coordinates` = CoordinateJoints(model, coupling)
// (every driven joint's own limits mapped through the coupling). A whole turn of coordinate a
// must be a whole number of turns of every joint k it drives: m_k scale_k / scale_a an integer
// and no prismatic follower; otherwise the coordinate has no period and is only checked (put on
// a limit within kJointRangeTolerance, reported outside it). A continuous coordinate that its
// followers give a range is wrapped into that range like a revolute one.
std::vector<LimitViolation> WrapIntoJointRanges(const std::vector<Joint>& coordinates, const Model& model,
                                                const JointCoupling& coupling, VecIn q0, Eigen::Ref<VectorXd> q);

}  // namespace chaindyn
