// chaindyn/core/jacobian.hpp — the space and body Jacobians (Modern Robotics ch. 5, 5.1.1-5.1.3).
//
// Book chain forms (screw axes given as a 6 x n list, angular part first):
//   JacobianSpace (5.11):  J_s(theta) = [J_s1 ... J_sn],
//                          J_s1 = S_1,  J_si = [Ad_{e^[S_1]th_1 ... e^[S_{i-1}]th_{i-1}}] S_i
//   JacobianBody  (5.18):  J_b(theta) = [J_b1 ... J_bn],
//                          J_bn = B_n,  J_bi = [Ad_{e^-[B_n]th_n ... e^-[B_{i+1}]th_{i+1}}] B_i
// so that the end-effector twist is V_s = J_s(theta) thetadot (in the space frame, [V_s] = Tdot T^-1)
// and V_b = J_b(theta) thetadot (in the end-effector frame, [V_b] = T^-1 Tdot); J_b = [Ad_{T_bs}] J_s.
//
// On a Model (tree), for frame {f} attached to body b:
//   space  column i = [Ad_{T_{0,i}(q)}] A_i  if joint i lies on the path from b to the base, else 0
//          (the screw axis of joint i expressed in the base frame {0} at the configuration q)
//   body   J_b = [Ad_{T_{f,0}}] J_s, with T_{f,0} = T_{0,f}(q)^-1        (twist of {f} in {f})
// Units: revolute columns (rad/s -> (rad/s, m/s)) per (rad/s); prismatic columns (0, unit) per (m/s).
//
// Floating base (q: nq; J: 6 x nv, the root's six columns first, qd = [V_b, joint rates]):
//   space  J_s = [Ad_{T_sb}] [I_6, J_{s,fixed in {b}}]    (root columns [Ad_{T_sb}]; joint columns
//                                                        S_i = [Ad_{T_{s,i}}] A_i as above)
//   body   J_b = [Ad_{T_fb}] [I_6, J_{s,fixed in {b}}] = [Ad_{T_fs}] J_s
#pragma once

#include <string>

#include "core/data.hpp"

namespace chaindyn {

enum class JacobianKind { kSpace, kBody };

// "space" | "body"; anything else throws InvalidArgument("kind", ...).
JacobianKind ParseJacobianKind(const std::string& name);
// The inverse of ParseJacobianKind.
const char* JacobianKindName(JacobianKind kind);

// Book 5.1.1, (6 x n). Slist: screw axes in the space frame at the home position (6 x n),
// thetalist (n x 1). Throws InvalidArgument("thetalist") on a size mismatch or non-finite values.
Matrix6Xd JacobianSpace(const Matrix6Xd& Slist, VecIn thetalist);
// Book 5.1.3, (6 x n). Blist: screw axes in the end-effector frame at the home position (6 x n).
Matrix6Xd JacobianBody(const Matrix6Xd& Blist, VecIn thetalist);

// The Jacobian of frame `frame` (index into model.frames) at q (n x 1), kind kSpace or kBody as
// described above. Runs ForwardKinematics (fills data.T, data.oMi), writes data.J (6 x n) and
// returns it. Throws InvalidArgument naming "q" or "frame". No allocation.
const Matrix6Xd& FrameJacobian(const Model& model, Data& data, VecIn q, int frame, JacobianKind kind);

namespace detail {
// data.J for frame `frame` from the already computed data.oMi (unchecked). Returns T_{0,f}
// (floating: data.oMi and data.oMb in {s} from ForwardKinematics; J is 6 x nv).
SE3 FrameJacobianFromKinematics(const Model& model, Data& data, int frame, JacobianKind kind);
}  // namespace detail

}  // namespace chaindyn
