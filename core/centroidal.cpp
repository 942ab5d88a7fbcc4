#include "core/centroidal.hpp"

#include "core/checks.hpp"
#include "core/floating_base.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/mass_matrix.hpp"

namespace chaindyn {

const CentroidalState& Centroidal(const Model& model, Data& data, VecIn q, VecIn qd) {
  CheckConfiguration(model, q, "q");
  CheckVelocity(model, qd, "qd");
  const int n = model.dof();
  CentroidalState& out = data.centroidal;
  const int o = model.floating ? kBaseNv : 0;
  const auto qj = q.tail(n);

  // ---- A_b: the momentum about the origin of the CRBA's frame ({b} floating, {0} fixed) ----
  // column of joint i: Yc_i S_i; the root's six (floating): the whole robot's composite inertia.
  SE3 T_sb;  // the frame the CRBA ran in, seen from {s}
  if (model.floating) {
    T_sb = data.oMb = BasePose(q);
    detail::CrbaFloating(model, data, qj);
    out.matrix = data.Mq.topRows<6>();
  } else {
    detail::Crba(model, data, qj);
    BodyInertia& Y = data.Yc_root = model.base_G;
    for (int c : model.children_of_base) {
      Y.m += data.Yc[c].m;
      Y.h += data.Yc[c].h;
      Y.Io += data.Yc[c].Io;
    }
    for (int i = 0; i < n; ++i) out.matrix.col(i) = data.Yc[i] * data.S0[i];
  }
  const BodyInertia& Y = data.Yc_root;
  out.mass = Y.m;
  // p_G in the CRBA's frame: h / m (the composite first moment); in {s} through T_sb
  const Vector3d c_b = Y.m > 0 ? Vector3d(Y.h / Y.m) : Vector3d::Zero();
  out.com = T_sb.transformPoint(c_b);
  // {G}: at p_G with the axes of {s}; T_bG = (R_sb^T, c_b). h_G = [Ad_{T_bG}]^T h_b per column.
  const SE3 T_bG(T_sb.R.transpose(), c_b);
  for (int k = 0; k < n + o; ++k) out.matrix.col(k) = T_bG.AdT(out.matrix.col(k));
  out.momentum = out.matrix * qd;
  out.com_velocity = Y.m > 0 ? Vector3d(out.momentum.tail<3>() / Y.m) : Vector3d::Zero();

  // ---- bias: the world's wrench on the robot at qdd = 0, g = 0, moved to {G} ------------------
  Vector6d F_world;
  data.zeros.setZero();
  if (model.floating) {
    detail::RneaFloating(model, data, q, qd, data.zeros, Vector3d::Zero(), Vector6d::Zero(),
                         ResolveTipFrame(model, -1), nullptr);
    F_world = data.F_root;
  } else {
    detail::Rnea(model, data, qj, qd, data.zeros.head(n), Vector3d::Zero(), Vector6d::Zero(),
                 ResolveTipFrame(model, -1), nullptr);
    // the base carries sum over its children of [Ad_{T_{c,0}}]^T F_c
    F_world.setZero();
    for (int c : model.children_of_base) F_world += data.T[c].AdInvT(data.F[c]);
  }
  out.bias = T_bG.AdT(F_world);
  return out;
}

}  // namespace chaindyn
