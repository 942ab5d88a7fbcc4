#include "core/inverse_dynamics.hpp"

#include "core/checks.hpp"
#include "core/floating_base.hpp"

namespace chaindyn {

Loads Loads::Of(const Model& model) {
  Loads l;
  l.gravity = model.gravity;
  return l;
}

namespace detail {

int CheckLoads(const Model& model, const Loads& loads) {
  CheckFinite3("gravity", loads.gravity);
  CheckFinite6("f_tip", loads.f_tip);
  return ResolveTipFrame(model, loads.tip_frame);
}

void Rnea(const Model& model, Data& data, VecIn q, VecIn qd, VecIn qdd, const Vector3d& gravity,
          const Vector6d& f_tip, int tip_frame, InverseDynamicsTerms* terms) {
  Vector6d Vd0;  // Vdot_0 = (0, -g)
  Vd0 << Vector3d::Zero(), -gravity;
  if (terms) terms->floating = false;
  RneaFromRoot(model, data, q, qd, qdd, nullptr, Vd0, f_tip, tip_frame, terms, 0);
}

void RneaFromRoot(const Model& model, Data& data, VecIn q, VecIn qd, VecIn qdd, const Vector6d* V0,
                  const Vector6d& Vd0, const Vector6d& f_tip, int tip_frame, InverseDynamicsTerms* terms,
                  int offset) {
  const int n = model.dof();
  if (terms) terms->links.resize(n);

  // ---- forward iterations, base to tip --------------------------------------------------
  for (int i = 0; i < n; ++i) {
    const Joint& joint = model.joints[i];
    const int p = model.parent[i];

    // T_{i-1,i} = M_{i-1,i} exp([A_i] q_i); its inverse is the book's T_{i,i-1}
    const SE3& Ti = data.T[i] = JointPlacement(model.M[i], joint, q[i]);

    // V_i = [Ad_{T_{i,i-1}}] V_{i-1} + A_i qd_i
    Vector6d& Vi = data.V[i];
    if (p >= 0) Vi = Ti.AdInv(data.V[p]);
    else if (V0) Vi = Ti.AdInv(*V0);
    else Vi.setZero();
    if (terms) terms->links[i].twist_from_parent = Vi;
    AddAxis(joint, qd[i], Vi);

    // Vdot_i = [Ad_{T_{i,i-1}}] Vdot_{i-1} + [ad_{V_i}] A_i qd_i + A_i qdd_i
    Vector6d& Vdi = data.Vd[i];
    Vdi = Ti.AdInv(p < 0 ? Vd0 : data.Vd[p]);
    const Vector6d adVAqd = AdAxis(Vi, joint, qd[i]);
    if (terms) terms->links[i].accel_from_parent = Vdi;
    Vdi += adVAqd;
    AddAxis(joint, qdd[i], Vdi);

    // Rigid-body part of F_i: G_i Vdot_i - [ad_{V_i}]^T G_i V_i (outboard wrenches added below)
    const BodyInertia& Gi = model.G[i];
    data.F[i] = Gi * Vdi - adT(Vi, Gi * Vi);

    if (terms) {
      LinkTerms& t = terms->links[i];
      t.twist_added = joint.A * qd[i];
      t.V = Vi;
      t.velocity_product = adVAqd;
      t.accel_added = joint.A * qdd[i];
      t.Vd = Vdi;
      t.inertial = Gi * Vdi;
      t.gyroscopic = -adT(Vi, Gi * Vi);
      t.rigid_body = data.F[i];
      t.wrench_outboard.setZero();
      t.wrench_tip.setZero();
    }
  }

  // F_{n+1} = F_tip, carried to the body b that holds the tip frame: [Ad_{T_{n+1,b}}]^T F_tip
  const Frame& tip = model.frames[tip_frame];
  if (tip.body >= 0) {
    const Vector6d Ftip_b = tip.placement.AdInvT(f_tip);
    data.F[tip.body] += Ftip_b;
    if (terms) terms->links[tip.body].wrench_tip = Ftip_b;
  }

  // ---- backward iterations, tip to base -------------------------------------------------
  for (int i = n - 1; i >= 0; --i) {
    // F_i is complete: its children have added [Ad_{T_{i+1,i}}]^T F_{i+1} to it
    // tau_i = F_i^T A_i
    data.tau[offset + i] = AxisDot(model.joints[i], data.F[i]);
    const int p = model.parent[i];
    if (p >= 0) {
      const Vector6d AdTF = data.T[i].AdInvT(data.F[i]);
      data.F[p] += AdTF;
      if (terms) terms->links[p].wrench_outboard += AdTF;
    }
    if (terms) {
      terms->links[i].F = data.F[i];
      terms->links[i].tau = data.tau[offset + i];
    }
  }
}

void RneaFloating(const Model& model, Data& data, VecIn q, VecIn qd, VecIn qdd, const Vector3d& gravity,
                  const Vector6d& f_tip, int tip_frame, InverseDynamicsTerms* terms) {
  const int n = model.dof();
  const SE3 Tsb = data.oMb = BasePose(q);
  // V_root = V_b;  Vdot_root = Vdot_b + (0, -g_b),  g_b = R_sb^T g
  const Vector6d Vb = qd.head<6>();
  const Vector6d a_g = RootGravityAcceleration(Tsb, gravity);
  data.V_root = Vb;
  data.Vd_root = qdd.head<6>() + a_g;
  RneaFromRoot(model, data, q.tail(n), qd.tail(n), qdd.tail(n), &data.V_root, data.Vd_root, f_tip, tip_frame,
               terms, kBaseNv);
  // F_root = G_root Vdot_root - [ad_{V_root}]^T G_root V_root + sum_c [Ad_{T_{c,b}}]^T F_c (+ F_tip)
  const BodyInertia& G = model.base_G;
  const Vector6d inertial = G * data.Vd_root, gyroscopic = -adT(Vb, G * Vb);
  Vector6d outboard = Vector6d::Zero();
  for (int c : model.children_of_base) outboard += data.T[c].AdInvT(data.F[c]);
  Vector6d tip = Vector6d::Zero();
  const Frame& ft = model.frames[tip_frame];
  if (ft.body < 0) tip = ft.placement.AdInvT(f_tip);
  data.F_root = inertial + gyroscopic + outboard + tip;
  data.tau.head<6>() = data.F_root;
  if (terms) {
    terms->floating = true;
    LinkTerms& t = terms->root;
    t.twist_from_parent.setZero();
    t.twist_added = Vb;
    t.V = Vb;
    t.accel_from_parent = a_g;
    t.velocity_product.setZero();
    t.accel_added = qdd.head<6>();
    t.Vd = data.Vd_root;
    t.wrench_outboard = outboard;
    t.wrench_tip = tip;
    t.inertial = inertial;
    t.gyroscopic = gyroscopic;
    t.rigid_body = inertial + gyroscopic;
    t.F = data.F_root;
    t.tau = 0;
  }
}

}  // namespace detail

const VectorXd& InverseDynamics(const Model& model, Data& data, VecIn q, VecIn qd, VecIn qdd) {
  return InverseDynamics(model, data, q, qd, qdd, Loads::Of(model));
}

const VectorXd& InverseDynamics(const Model& model, Data& data, VecIn q, VecIn qd, VecIn qdd,
                                const Loads& loads, InverseDynamicsTerms* terms) {
  if (model.floating) {
    CheckConfiguration(model, q, "q");
    CheckVelocity(model, qd, "qd");
    CheckAcceleration(model, qdd, "qdd");
    const int tip = detail::CheckLoads(model, loads);
    detail::RneaFloating(model, data, q, qd, qdd, loads.gravity, loads.f_tip, tip, terms);
    return data.tau;
  }
  const int n = model.dof();
  CheckJointVector("q", q, n);
  CheckJointVector("qd", qd, n);
  CheckJointVector("qdd", qdd, n);
  const int tip = detail::CheckLoads(model, loads);
  detail::Rnea(model, data, q, qd, qdd, loads.gravity, loads.f_tip, tip, terms);
  return data.tau;
}

}  // namespace chaindyn
