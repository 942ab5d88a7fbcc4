// chaindyn/api/handlers_dynamics.cpp — the query endpoints: thin glue from request fields to
// the book's algorithms in core/ and back.
#include <cmath>

#include "api/query.hpp"
#include "core/bias_forces.hpp"
#include "core/forward_dynamics.hpp"
#include "core/forward_kinematics.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/inverse_kinematics.hpp"
#include "core/jacobian.hpp"
#include "core/mass_matrix.hpp"

namespace chaindyn::api {

std::string ArgumentPointer(const std::string& prefix, const std::string& argument) {
  std::string field = argument;
  if (field == "T_target" || field == "T") field = "target";
  else if (field == "thetalist") field = "q";
  return prefix + "/" + PointerToken(field);
}

Query ReadQuery(Call& call, ObjectReader& top, bool with_loads) {
  Query qr;
  qr.robot = call.service.ResolveRobot(top.Get("robot"), "/robot");
  qr.model = &qr.robot->robot->model;
  qr.loads = Loads::Of(*qr.model);
  if (!with_loads) return qr;
  if (const Value* g = top.Get("gravity")) qr.loads.gravity = ReadVector3(*g, "/gravity", "gravity");
  if (const Value* f = top.Get("f_tip")) qr.loads.f_tip = ReadVector6(*f, "/f_tip", "f_tip");
  if (const Value* t = top.Get("tip_frame")) {
    if (!t->is_string()) throw Invalid("/tip_frame", "tip_frame must be a frame name (string)");
    const int idx = qr.model->FindFrame(std::string(t->str()));
    if (idx < 0)
      throw Invalid("/tip_frame", "no frame called \"" + std::string(t->str()) + "\" (GET /robots/" +
                                      qr.robot->name + " lists the frames)");
    qr.loads.tip_frame = idx;
  }
  return qr;
}

namespace {

int dof(const Query& q) { return q.model->dof(); }

// Finite inputs can still overflow a double (qdd = 1e308 gives tau = M(q) qdd = inf): answer a
// 422 at the state (its pointer: "" or "/states/k"), never a result with nulls in it.
template <class Derived>
void RequireFinite(const Eigen::DenseBase<Derived>& x, const std::string& state, const char* what) {
  if (!x.allFinite())
    throw ApiError(422, "numerical-error", "numerical error",
                   std::string(what) + " is not finite: the inputs overflow a double" +
                       (state.empty() ? std::string() : " (entry " + state + ")"),
                   state);
}

// A state vector field (q, qd, qdd, tau) of n entries.
void StateVector(ObjectReader& s, const char* key, int n, VectorXd& out) {
  ReadVector(s.Require(key), s.Pointer(key), key, n, out);
}

// f_tip of one state: the entry's own, else the query's.
Vector6d StateFtip(ObjectReader& s, const Query& qr) {
  if (const Value* f = s.Get("f_tip")) return ReadVector6(*f, s.Pointer("f_tip"), "f_tip");
  return qr.loads.f_tip;
}

int FrameOf(ObjectReader& s, const Query& qr, const char* key = "frame") {
  const Value* f = s.Get(key);
  if (!f) return qr.model->tip_frame;
  if (!f->is_string()) throw Invalid(s.Pointer(key), std::string(key) + " must be a frame name (string)");
  const int idx = qr.model->FindFrame(std::string(f->str()));
  if (idx < 0)
    throw Invalid(s.Pointer(key), "no frame called \"" + std::string(f->str()) + "\" (GET /robots/" +
                                      qr.robot->name + " lists the frames)");
  return idx;
}

void WriteLinkTerms(Writer& w, const Model& model, const InverseDynamicsTerms& terms) {
  w.Key("links");
  w.BeginArray(terms.links.size());
  for (std::size_t i = 0; i < terms.links.size(); ++i) {
    const LinkTerms& t = terms.links[i];
    w.BeginObject();
    w.Member("link", model.body_names[i]);
    w.Member("joint", model.joints[i].name);
    w.Key("twist_from_parent"); w.Vector(t.twist_from_parent);
    w.Key("twist_added"); w.Vector(t.twist_added);
    w.Key("V"); w.Vector(t.V);
    w.Key("accel_from_parent"); w.Vector(t.accel_from_parent);
    w.Key("velocity_product"); w.Vector(t.velocity_product);
    w.Key("accel_added"); w.Vector(t.accel_added);
    w.Key("Vd"); w.Vector(t.Vd);
    w.Key("wrench_outboard"); w.Vector(t.wrench_outboard);
    w.Key("wrench_tip"); w.Vector(t.wrench_tip);
    w.Key("inertial"); w.Vector(t.inertial);
    w.Key("gyroscopic"); w.Vector(t.gyroscopic);
    w.Key("rigid_body"); w.Vector(t.rigid_body);
    w.Key("F"); w.Vector(t.F);
    w.Member("tau", t.tau);
    w.End();
  }
  w.End();
}

// A 4x4 homogeneous transform: rotation orthonormal (1e-6), last row (0 0 0 1).
Matrix4d ReadTransform(const Value& v, const std::string& pointer) {
  MatrixXd m;
  ReadMatrix(v, pointer, 4, 4, m);
  const Matrix4d T = m;
  const Matrix3d R = T.topLeftCorner<3, 3>();
  if (std::abs(T(3, 0)) > 1e-12 || std::abs(T(3, 1)) > 1e-12 || std::abs(T(3, 2)) > 1e-12 ||
      std::abs(T(3, 3) - 1) > 1e-12)
    throw Invalid(pointer + "/3", "the last row of a transform must be [0, 0, 0, 1]");
  if ((R.transpose() * R - Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || R.determinant() < 0)
    throw Invalid(pointer, "the upper-left 3x3 block must be a rotation matrix (orthonormal, det +1)");
  return T;
}

}  // namespace

namespace handlers {

void InverseDynamics(Call& call) {
  ObjectReader top(call.Body(), "");
  const Query qr = ReadQuery(call, top, true);
  const bool explain = top.Bool("explain", false);
  // "explain" writes every term of the recursion, ~1.3 KB per body and state (a 9-joint Panda:
  // 11.5 KB per state). A 100,000-state batch made a 12.5 MB request answer 1.16 GB after 15 s
  // of one thread; the terms are for reading, so a batch with them is kept small.
  constexpr std::uint32_t kMaxExplainStates = 1000;
  if (const Value* st = top.Get("states"); explain && st && st->is_array() && st->size > kMaxExplainStates)
    throw Invalid("/explain", "explain is for at most " + std::to_string(kMaxExplainStates) +
                                  " states (each lists every term of every body); this batch has " +
                                  std::to_string(st->size) + ": split it, or leave explain out");
  Data& data = ThreadData(*qr.robot);
  const int n = dof(qr);
  VectorXd q, qd, qdd;
  InverseDynamicsTerms terms;
  RunStates(
      call, top,
      [&](ObjectReader& s, const std::string& at, Writer& w) {
        StateVector(s, "q", n, q);
        StateVector(s, "qd", n, qd);
        StateVector(s, "qdd", n, qdd);
        Loads loads = qr.loads;
        loads.f_tip = StateFtip(s, qr);
        s.Finish();
        const VectorXd& tau =
            chaindyn::InverseDynamics(*qr.model, data, q, qd, qdd, loads, explain ? &terms : nullptr);
        RequireFinite(tau, at, "tau");
        w.BeginObject(explain ? 2 : 1);
        w.Key("tau");
        w.Vector(tau);
        if (explain) WriteLinkTerms(w, *qr.model, terms);
        w.End();
      },
      explain ? 4096 : 24 * static_cast<std::size_t>(n) + 16);
}

void MassMatrix(Call& call) {
  ObjectReader top(call.Body(), "");
  const Query qr = ReadQuery(call, top, false);
  Data& data = ThreadData(*qr.robot);
  const int n = dof(qr);
  VectorXd q;
  RunStates(
      call, top,
      [&](ObjectReader& s, const std::string& at, Writer& w) {
        StateVector(s, "q", n, q);
        s.Finish();
        const MatrixXd& M = chaindyn::MassMatrix(*qr.model, data, q);
        RequireFinite(M, at, "the mass matrix");
        w.BeginObject(1);
        w.Key("mass_matrix");
        w.Rows(M);
        w.End();
      },
      24 * static_cast<std::size_t>(n * n) + 32);
}

void ForwardDynamics(Call& call) {
  ObjectReader top(call.Body(), "");
  const Query qr = ReadQuery(call, top, true);
  Data& data = ThreadData(*qr.robot);
  const int n = dof(qr);
  if (qr.robot->robot->mass_matrix_singular)
    throw ApiError(422, "singular-mass-matrix", "singular mass matrix",
                   "robot \"" + qr.robot->name + "\" has a massless moving body: M(q) is singular, so forward "
                   "dynamics is undefined (GET /robots/" + qr.robot->name + " shows the warnings)", "/robot");
  VectorXd q, qd, tau;
  RunStates(
      call, top,
      [&](ObjectReader& s, const std::string& at, Writer& w) {
        StateVector(s, "q", n, q);
        StateVector(s, "qd", n, qd);
        StateVector(s, "tau", n, tau);
        Loads loads = qr.loads;
        loads.f_tip = StateFtip(s, qr);
        s.Finish();
        const VectorXd& qdd = chaindyn::ForwardDynamics(*qr.model, data, q, qd, tau, loads);
        RequireFinite(qdd, at, "qdd");
        w.BeginObject(1);
        w.Key("qdd");
        w.Vector(qdd);
        w.End();
      },
      24 * static_cast<std::size_t>(n) + 16);
}

void BiasForces(Call& call) {
  ObjectReader top(call.Body(), "");
  const Query qr = ReadQuery(call, top, true);
  Data& data = ThreadData(*qr.robot);
  const int n = dof(qr);
  VectorXd q, qd, c, g;
  RunStates(
      call, top,
      [&](ObjectReader& s, const std::string& at, Writer& w) {
        StateVector(s, "q", n, q);
        StateVector(s, "qd", n, qd);
        const Vector6d f_tip = StateFtip(s, qr);
        s.Finish();
        c = VelQuadraticForces(*qr.model, data, q, qd);
        g = GravityForces(*qr.model, data, q, qr.loads.gravity);
        const VectorXd& jt_f = EndEffectorForces(*qr.model, data, q, f_tip, qr.loads.tip_frame);
        RequireFinite(c, at, "c");
        RequireFinite(g, at, "g");
        RequireFinite(jt_f, at, "jt_f");
        w.BeginObject(3);
        w.Key("c");
        w.Vector(c);
        w.Key("g");
        w.Vector(g);
        w.Key("jt_f");
        w.Vector(jt_f);
        w.End();
      },
      72 * static_cast<std::size_t>(n) + 32);
}

void ForwardKinematics(Call& call) {
  ObjectReader top(call.Body(), "");
  const Query qr = ReadQuery(call, top, false);
  Data& data = ThreadData(*qr.robot);
  const int n = dof(qr);
  VectorXd q;
  const bool batch = top.Has("states");
  const int top_frame = batch ? FrameOf(top, qr) : -1;
  RunStates(call, top, [&](ObjectReader& s, const std::string& at, Writer& w) {
    StateVector(s, "q", n, q);
    const int frame = batch ? (s.Has("frame") ? FrameOf(s, qr) : top_frame) : FrameOf(s, qr);
    s.Finish();
    const Matrix4d T = FramePose(*qr.model, data, q, frame);
    RequireFinite(T, at, "the transform");
    w.BeginObject(2);
    w.Member("frame", qr.model->frames[static_cast<std::size_t>(frame)].name);
    w.Key("transform");
    w.Rows(T);
    w.End();
  });
}

void Jacobian(Call& call) {
  ObjectReader top(call.Body(), "");
  const Query qr = ReadQuery(call, top, false);
  Data& data = ThreadData(*qr.robot);
  const int n = dof(qr);
  const std::string kind_name = top.String("kind", std::string("space"));
  if (kind_name != "space" && kind_name != "body")
    throw Invalid("/kind", "kind must be \"space\" or \"body\", not \"" + kind_name + "\"");
  const JacobianKind kind = ParseJacobianKind(kind_name);
  const bool batch = top.Has("states");
  const int top_frame = batch ? FrameOf(top, qr) : -1;
  VectorXd q;
  RunStates(call, top, [&](ObjectReader& s, const std::string& at, Writer& w) {
    StateVector(s, "q", n, q);
    const int frame = batch ? (s.Has("frame") ? FrameOf(s, qr) : top_frame) : FrameOf(s, qr);
    s.Finish();
    const Matrix6Xd& J = FrameJacobian(*qr.model, data, q, frame, kind);
    RequireFinite(J, at, "the Jacobian");
    w.BeginObject(3);
    w.Member("frame", qr.model->frames[static_cast<std::size_t>(frame)].name);
    w.Member("kind", kind_name);
    w.Key("jacobian");
    w.BeginArray(6);
    for (int r = 0; r < 6; ++r) w.Numbers(J.data() + r, static_cast<std::size_t>(n), 6);
    w.End();
    w.End();
  });
}

void InverseKinematics(Call& call) {
  ObjectReader top(call.Body(), "");
  const Query qr = ReadQuery(call, top, false);
  Data& data = ThreadData(*qr.robot);
  const int n = dof(qr);
  IKOptions opt;
  const std::string kind_name = top.String("kind", std::string("body"));
  if (kind_name != "space" && kind_name != "body")
    throw Invalid("/kind", "kind must be \"space\" or \"body\", not \"" + kind_name + "\"");
  opt.kind = ParseJacobianKind(kind_name);
  opt.eomg = top.Number("eomg", 1e-6);
  opt.ev = top.Number("ev", 1e-6);
  if (opt.eomg <= 0) throw Invalid("/eomg", "eomg must be > 0");
  if (opt.ev <= 0) throw Invalid("/ev", "ev must be > 0");
  opt.max_iterations = static_cast<int>(top.Integer("max_iterations", 0, call.service.limits().max_ik_iterations, 100));
  opt.damping = top.Number("damping", 0.0);
  if (opt.damping < 0) throw Invalid("/damping", "damping must be >= 0");
  opt.clamp_to_limits = top.Bool("clamp_to_limits", false);
  const bool batch = top.Has("states");
  const int top_frame = batch ? FrameOf(top, qr) : -1;
  VectorXd q0;
  RunStates(call, top, [&](ObjectReader& s, const std::string& at, Writer& w) {
    const Matrix4d T = ReadTransform(s.Require("target"), s.Pointer("target"));
    if (const Value* g = s.Get("q0")) ReadVector(*g, s.Pointer("q0"), "q0", n, q0);
    else q0 = VectorXd::Zero(n);
    const int frame = batch ? (s.Has("frame") ? FrameOf(s, qr) : top_frame) : FrameOf(s, qr);
    s.Finish();
    const IKResult r = chaindyn::InverseKinematics(*qr.model, data, frame, T, q0, opt);
    RequireFinite(r.q, at, "q");
    RequireFinite(Eigen::Vector2d(r.error_omega, r.error_v), at, "the pose error");
    w.BeginObject(6);
    w.Key("q");
    w.Vector(r.q);
    w.MemberBool("success", r.success);
    w.MemberInt("iterations", r.iterations);
    w.Member("error_omega", r.error_omega);
    w.Member("error_v", r.error_v);
    w.Member("frame", qr.model->frames[static_cast<std::size_t>(frame)].name);
    w.End();
  });
}

}  // namespace handlers
}  // namespace chaindyn::api
