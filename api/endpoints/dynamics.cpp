// chaindyn/api/endpoints/dynamics.cpp — the query endpoints: thin glue from request fields to
// the book's algorithms in core/ and back. Each takes one state at the top level or a batch
// under "states" (RunStates, api/wire/query.hpp).
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "api/endpoints/families.hpp"
#include "api/endpoints/openapi.hpp"
#include "api/wire/query.hpp"
#include "core/batch.hpp"
#include "core/bias_forces.hpp"
#include "core/coupled_dynamics.hpp"
#include "core/forward_dynamics.hpp"
#include "core/forward_kinematics.hpp"
#include "core/inverse_dynamics.hpp"
#include "core/inverse_kinematics.hpp"
#include "core/jacobian.hpp"
#include "core/joint_range.hpp"
#include "core/mass_matrix.hpp"

namespace chaindyn::api::endpoints {

namespace {

using namespace openapi;

// A robot with <mimic> joints: its coordinates are the independent joints (q, n x 1) and every
// route goes through core's coupled entry points (core/coupled_dynamics.hpp); without mimics
// the coupling is the identity and the routes call the tree algorithms directly.
const JointCoupling& CouplingOf(const Query& q) { return q.robot->robot->coupling; }
int dof(const Query& q) { return CouplingOf(q).dof(); }
CoupledData* CoupledOf(const Query& q) {
  return CouplingOf(q).identity() ? nullptr : &ThreadCoupledData(*q.robot);
}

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

// "method": `fast` (the default) or `naive` (the book's n inverse-dynamics calls, 8.4); true for naive.
bool NaiveMethod(ObjectReader& top, const char* fast, const char* naive) {
  const std::string m = top.String("method", std::string(fast));
  if (m != fast && m != naive)
    throw Invalid("/method", std::string("method must be \"") + fast + "\" or \"" + naive + "\", not \"" + m + "\"");
  return m == naive;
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

// The calling thread's BatchData for `robot` (a small LRU per thread, like ThreadData): the
// lane-group workspace is made once per thread and robot, not per request.
BatchData& ThreadBatchData(const RobotEntry& robot) {
  struct Slot {
    std::uint64_t id;
    std::shared_ptr<const urdf::Robot> keep;  // the BatchData holds this model's joints
    std::unique_ptr<BatchData> data;
  };
  static thread_local std::vector<Slot> slots;
  for (std::size_t i = 0; i < slots.size(); ++i) {
    if (slots[i].id == robot.id) {
      if (i != 0) std::swap(slots[i], slots[0]);
      return *slots[0].data;
    }
  }
  if (slots.size() >= 8) slots.pop_back();
  slots.insert(slots.begin(), Slot{robot.id, robot.robot, std::make_unique<BatchData>(robot.robot->model)});
  return *slots[0].data;
}

// A state vector field of n entries straight into column `out` of a batch matrix: no pointer
// string is built unless the field is wrong (then StateVector names it).
void StateColumn(ObjectReader& s, const char* key, int n, double* out, VectorXd& scratch) {
  const Value& v = s.Require(key);
  if (v.is_array() && static_cast<int>(v.size) == n) {
    const Value* it = v.items();
    bool ok = true;
    for (int i = 0; i < n; ++i) {
      ok = ok && it[i].is_number() && std::isfinite(it[i].number);
      out[i] = it[i].number;
    }
    if (ok) return;
  }
  StateVector(s, key, n, scratch);  // throws: the field's pointer and what is wrong with it
}

// The batches run in chunks of about 64k joint-states (a few ms each) with the compute
// deadline checked between them; run(c, m) computes columns [c, c + m). A core error names a
// column of its chunk: the message says where the chunk starts.
template <class Run>
void InChunks(Call& call, int n, Eigen::Index count, const Run& run) {
  const Eigen::Index chunk = std::clamp<Eigen::Index>(65536 / std::max(n, 1), 16, 4096);
  for (Eigen::Index c = 0; c < count; c += chunk) {
    const std::string from = c > 0 ? " (columns counted from state " + std::to_string(c) + ")" : "";
    try {
      run(c, std::min(chunk, count - c));
    } catch (const chaindyn::InvalidArgument& e) {
      throw Invalid(ArgumentPointer("", e.argument()), std::string(e.what()) + from);
    } catch (const chaindyn::NumericalError& e) {
      throw chaindyn::NumericalError(std::string(e.what()) + from);
    }
    call.CheckDeadline();
  }
}

// A "states" batch of a per-state map y_s = f(q_s, qd_s, x_s) with a vectorised core batch
// (inverse dynamics: x = qdd, y = tau; forward dynamics: x = tau, y = qdd). All entries are read
// into n x count matrices first (column s = entry s; a bad field answers its /states/s
// pointer), then computed at once in chunks under the query's loads. The batch shares one F_tip,
// so an entry with its own "f_tip" is recomputed by the single-state function. Answers
// {"results": [{out: y_s}, ...]}.
//   batch(Q, Qd, X, Y) on column blocks;  single(q, qd, x, loads) -> y
template <class Batch, class Single>
void StatesBatch(Call& call, ObjectReader& top, const Query& qr, const char* in, const char* out, const Batch& batch,
                 const Single& single) {
  const Value& states = BatchStates(call, top);
  const int n = dof(qr);
  call.CheckResponseSize(double(states.size) * n, "/states", "the answer of " + std::to_string(states.size) + " states");
  const Eigen::Index count = states.size;
  MatrixXd Q(n, count), Qd(n, count), X(n, count), Y(n, count);
  std::vector<std::pair<std::uint32_t, Vector6d>> own_f_tip;
  VectorXd x;
  for (std::uint32_t i = 0; i < states.size; ++i) {
    ObjectReader s(states[i], "/states/" + std::to_string(i));
    StateColumn(s, "q", n, Q.col(i).data(), x);
    StateColumn(s, "qd", n, Qd.col(i).data(), x);
    StateColumn(s, in, n, X.col(i).data(), x);
    if (const Value* f = s.Get("f_tip")) own_f_tip.emplace_back(i, ReadVector6(*f, s.Pointer("f_tip"), "f_tip"));
    s.Finish();
    if ((i & 1023) == 1023) call.CheckDeadline();  // reading only: the batch is computed below
  }
  InChunks(call, n, count, [&](Eigen::Index c, Eigen::Index m) {
    batch(Q.middleCols(c, m), Qd.middleCols(c, m), X.middleCols(c, m), Y.middleCols(c, m));
  });
  for (const auto& [i, f_tip] : own_f_tip) {
    Loads loads = qr.loads;
    loads.f_tip = f_tip;
    Y.col(i) = single(Q.col(i), Qd.col(i), X.col(i), loads);
  }
  Writer w = call.MakeWriter(64 + (24 * static_cast<std::size_t>(n) + 16) * states.size);
  w.BeginObject(1);
  w.Key("results");
  w.BeginArray(states.size);
  for (Eigen::Index s = 0; s < count; ++s) {
    if (!Y.col(s).allFinite()) RequireFinite(Y.col(s), "/states/" + std::to_string(s), out);
    w.BeginObject(1);
    w.Key(out);
    w.Numbers(Y.col(s).data(), static_cast<std::size_t>(n));
    w.End();
  }
  w.End();
  w.End();
  call.service.metrics().batch_states.fetch_add(states.size, std::memory_order_relaxed);
  call.Reply(w);
}

// A "states" batch of inverse dynamics through InverseDynamicsBatch (core/batch.hpp):
//   tau_s = M(q_s) qdd_s + c(q_s, qd_s) + g(q_s) + J^T(q_s) F_tip
void InverseDynamicsStates(Call& call, ObjectReader& top, const Query& qr) {
  Data& data = ThreadData(*qr.robot);
  StatesBatch(
      call, top, qr, "qdd", "tau",
      [&](auto q, auto qd, auto qdd, auto tau) {
        InverseDynamicsBatch(*qr.model, ThreadBatchData(*qr.robot), q, qd, qdd, qr.loads, tau);
      },
      [&](auto q, auto qd, auto qdd, const Loads& loads) -> VectorXd {
        return chaindyn::InverseDynamics(*qr.model, data, q, qd, qdd, loads);
      });
}

void InverseDynamics(Call& call) {
  ObjectReader top(call.Body(), "");
  const Query qr = ReadQuery(call, top, true);
  const bool explain = top.Bool("explain", false);
  // "explain" writes every term of the recursion, ~1.3 KB per body and state (a 9-joint Panda:
  // 11.5 KB per state); the terms are for reading, so a batch with them is kept small.
  constexpr std::uint32_t kMaxExplainStates = 1000;
  if (const Value* st = top.Get("states"); explain && st && st->is_array() && st->size > kMaxExplainStates)
    throw Invalid("/explain", "explain is for at most " + std::to_string(kMaxExplainStates) +
                                  " states (each lists every term of every body); this batch has " +
                                  std::to_string(st->size) + ": split it, or leave explain out");
  // The vectorised batch knows no joint coupling: robots with mimic joints keep the per-state path.
  if (!explain && !CoupledOf(qr) && top.Has("states")) return InverseDynamicsStates(call, top, qr);
  Data& data = ThreadData(*qr.robot);
  const int n = dof(qr);
  CoupledData* cd = CoupledOf(qr);
  if (cd && explain)
    throw Invalid("/explain", "explain lists the terms of the tree's recursion, defined per joint of the full tree; "
                              "robot \"" + qr.robot->name + "\" has mimic joints: leave explain out");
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
            cd ? CoupledInverseDynamics(*qr.model, CouplingOf(qr), *cd, q, qd, qdd, loads)
               : chaindyn::InverseDynamics(*qr.model, data, q, qd, qdd, loads, explain ? &terms : nullptr);
        RequireFinite(tau, at, "tau");
        w.BeginObject(explain ? 2 : 1);
        w.Key("tau");
        w.Vector(tau);
        if (explain) WriteLinkTerms(w, *qr.model, terms);
        w.End();
      },
      explain ? 4096 : 24 * static_cast<std::size_t>(n) + 16);
}

// A "states" batch of mass matrices through MassMatrixBatch (core/batch.hpp): every q is read
// into an n x count matrix first (a bad field answers its /states/s pointer), then M(q_s) for
// all states at once; each answer is written row by row as the single-state route writes it.
void MassMatrixStates(Call& call, ObjectReader& top, const Query& qr) {
  const Value& states = BatchStates(call, top);
  const int n = dof(qr);
  call.CheckResponseSize(double(states.size) * n * n, "/states", "the answer of " + std::to_string(states.size) + " states");
  const Eigen::Index count = states.size;
  MatrixXd Q(n, count), M(static_cast<Eigen::Index>(n) * n, count);
  VectorXd x;
  for (std::uint32_t i = 0; i < states.size; ++i) {
    ObjectReader s(states[i], "/states/" + std::to_string(i));
    StateColumn(s, "q", n, Q.col(i).data(), x);
    s.Finish();
    if ((i & 1023) == 1023) call.CheckDeadline();
  }
  InChunks(call, n * n, count, [&](Eigen::Index c, Eigen::Index m) {
    MassMatrixBatch(*qr.model, ThreadBatchData(*qr.robot), Q.middleCols(c, m), M.middleCols(c, m));
  });
  Writer w = call.MakeWriter(64 + (24 * static_cast<std::size_t>(n * n) + 32) * states.size);
  w.BeginObject(1);
  w.Key("results");
  w.BeginArray(states.size);
  for (Eigen::Index s = 0; s < count; ++s) {
    const double* Ms = M.col(s).data();  // column-major n x n
    if (!M.col(s).allFinite()) RequireFinite(M.col(s), "/states/" + std::to_string(s), "the mass matrix");
    w.BeginObject(1);
    w.Key("mass_matrix");
    w.BeginArray(static_cast<std::size_t>(n));
    for (int r = 0; r < n; ++r) w.Numbers(Ms + r, static_cast<std::size_t>(n), static_cast<std::size_t>(n));
    w.End();
    w.End();
  }
  w.End();
  w.End();
  call.service.metrics().batch_states.fetch_add(states.size, std::memory_order_relaxed);
  call.Reply(w);
}

// A "states" batch of forward dynamics through ForwardDynamicsBatch (core/batch.hpp, the ABA
// lane by lane), read and answered as the inverse-dynamics batch.
void ForwardDynamicsStates(Call& call, ObjectReader& top, const Query& qr) {
  Data& data = ThreadData(*qr.robot);
  StatesBatch(
      call, top, qr, "tau", "qdd",
      [&](auto q, auto qd, auto tau, auto qdd) {
        ForwardDynamicsBatch(*qr.model, ThreadBatchData(*qr.robot), q, qd, tau, qr.loads, qdd);
      },
      [&](auto q, auto qd, auto tau, const Loads& loads) -> VectorXd {
        return chaindyn::ForwardDynamics(*qr.model, data, q, qd, tau, loads);
      });
}

void MassMatrix(Call& call) {
  ObjectReader top(call.Body(), "");
  const Query qr = ReadQuery(call, top, false);
  const bool naive = NaiveMethod(top, "crba", "newton_euler");
  // The vectorised batch knows no joint coupling: robots with mimic joints keep the per-state path.
  if (!naive && !CoupledOf(qr) && top.Has("states")) return MassMatrixStates(call, top, qr);
  Data& data = ThreadData(*qr.robot);
  const int n = dof(qr);
  CoupledData* cd = CoupledOf(qr);
  VectorXd q;
  RunStates(
      call, top,
      [&](ObjectReader& s, const std::string& at, Writer& w) {
        StateVector(s, "q", n, q);
        s.Finish();
        // A robot with mimic joints: M = G^T M_full G over its independent joints (core/coupled_dynamics).
        const MatrixXd& M = cd      ? CoupledMassMatrix(*qr.model, CouplingOf(qr), *cd, q)
                            : naive ? MassMatrixNaive(*qr.model, data, q)
                                    : chaindyn::MassMatrix(*qr.model, data, q);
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
  const bool naive = NaiveMethod(top, "aba", "newton_euler");
  Data& data = ThreadData(*qr.robot);
  const int n = dof(qr);
  CoupledData* cd = CoupledOf(qr);
  if (qr.robot->robot->mass_matrix_singular)
    throw ApiError(422, "singular-mass-matrix", "singular mass matrix",
                   "robot \"" + qr.robot->name + "\" has a massless moving body: M(q) is singular, so forward "
                   "dynamics is undefined (GET /robots/" + qr.robot->name + " shows the warnings)", "/robot");
  if (!naive && !cd && top.Has("states")) return ForwardDynamicsStates(call, top, qr);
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
        const VectorXd& qdd = cd      ? CoupledForwardDynamics(*qr.model, CouplingOf(qr), *cd, q, qd, tau, loads)
                              : naive ? ForwardDynamicsNaive(*qr.model, data, q, qd, tau, loads)
                                      : chaindyn::ForwardDynamics(*qr.model, data, q, qd, tau, loads);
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
  CoupledData* cd = CoupledOf(qr);
  VectorXd q, qd, c, g;
  RunStates(
      call, top,
      [&](ObjectReader& s, const std::string& at, Writer& w) {
        StateVector(s, "q", n, q);
        StateVector(s, "qd", n, qd);
        const Vector6d f_tip = StateFtip(s, qr);
        s.Finish();
        const Model& m = *qr.model;
        const JointCoupling& G = CouplingOf(qr);
        c = cd ? CoupledVelQuadraticForces(m, G, *cd, q, qd) : VelQuadraticForces(m, data, q, qd);
        g = cd ? CoupledGravityForces(m, G, *cd, q, qr.loads.gravity) : GravityForces(m, data, q, qr.loads.gravity);
        const VectorXd& jt_f = cd ? CoupledEndEffectorForces(m, G, *cd, q, f_tip, qr.loads.tip_frame)
                                  : EndEffectorForces(m, data, q, f_tip, qr.loads.tip_frame);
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
  CoupledData* cd = CoupledOf(qr);
  VectorXd q;
  const bool batch = top.Has("states");
  const int top_frame = batch ? FrameOf(top, qr) : -1;
  RunStates(call, top, [&](ObjectReader& s, const std::string& at, Writer& w) {
    StateVector(s, "q", n, q);
    const int frame = batch ? (s.Has("frame") ? FrameOf(s, qr) : top_frame) : FrameOf(s, qr);
    s.Finish();
    Matrix4d T;
    if (cd) {
      CoupledFramesForwardKinematics(*qr.model, CouplingOf(qr), *cd, q);
      T = cd->full.oMf[static_cast<std::size_t>(frame)].matrix();
    } else {
      T = FramePose(*qr.model, data, q, frame);
    }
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
  CoupledData* cd = CoupledOf(qr);
  const bool batch = top.Has("states");
  const int top_frame = batch ? FrameOf(top, qr) : -1;
  VectorXd q;
  RunStates(call, top, [&](ObjectReader& s, const std::string& at, Writer& w) {
    StateVector(s, "q", n, q);
    const int frame = batch ? (s.Has("frame") ? FrameOf(s, qr) : top_frame) : FrameOf(s, qr);
    s.Finish();
    const Matrix6Xd& J = cd ? CoupledFrameJacobian(*qr.model, CouplingOf(qr), *cd, q, frame, kind)
                            : FrameJacobian(*qr.model, data, q, frame, kind);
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

// Why an IK answer is not a success ("" when it is): the tolerances not met within the
// iterations, or joints outside their limits even after whole turns (core/joint_range.hpp).
std::string IkFailure(const std::vector<Joint>& joints, const IKResult& r, const IKOptions& opt,
                      const std::vector<LimitViolation>& outside) {
  if (!r.success) {
    char text[320];
    std::snprintf(text, sizeof text,
                  "the pose error is still error_omega = %.6g rad, error_v = %.6g m after %d iterations "
                  "(tolerances eomg = %g rad, ev = %g m): the target may be out of reach; another q0, "
                  "more max_iterations or some damping may help",
                  r.error_omega, r.error_v, r.iterations, opt.eomg, opt.ev);
    return text;
  }
  if (outside.empty()) return "";
  std::string text = "the pose is reached, but outside the joint limits (revolute joints taken whole turns into "
                     "their range where possible): ";
  for (std::size_t k = 0; k < outside.size(); ++k) text += (k ? "; " : "") + DescribeViolation(joints, outside[k]);
  return text;
}

// Newton-Raphson IK within the compute deadline: the iteration runs in chunks of kIkChunk
// updates with the deadline checked between them. It carries nothing from one update to the
// next but q, so resuming from a chunk's q is the same iteration as one uninterrupted call.
IKResult SolveWithin(const Call& call, const Query& qr, CoupledData* cd, Data& data, int frame, const Matrix4d& T,
                     const VectorXd& q0, IKOptions opt) {
  constexpr int kIkChunk = 8;
  const int total = opt.max_iterations;
  IKResult r;
  r.q = q0;
  for (int done = 0;;) {
    opt.max_iterations = std::min(kIkChunk, total - done);
    const VectorXd start = std::move(r.q);
    r = cd ? chaindyn::InverseKinematics(*qr.model, CouplingOf(qr), *cd, frame, T, start, opt)
           : chaindyn::InverseKinematics(*qr.model, data, frame, T, start, opt);
    const bool short_chunk = r.iterations < opt.max_iterations;  // converged, or q not finite
    done += r.iterations;
    r.iterations = done;
    if (r.success || short_chunk || done >= total) return r;
    call.CheckDeadline();
  }
}

void InverseKinematics(Call& call) {
  ObjectReader top(call.Body(), "");
  const Query qr = ReadQuery(call, top, false);
  // A robot with mimic joints: the Newton step over its independent joints with J = J_full G.
  CoupledData* cd = CoupledOf(qr);
  Data& data = ThreadData(*qr.robot);
  const int n = dof(qr);
  // The ranges a solution is wrapped into and checked against: of a mimic robot, its
  // independent joints' with every follower's limits mapped through the coupling.
  const std::vector<Joint> coordinates = cd ? CoordinateJoints(*qr.model, CouplingOf(qr)) : std::vector<Joint>{};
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
    IKResult r = SolveWithin(call, qr, cd, data, frame, T, q0, opt);
    RequireFinite(r.q, at, "q");
    RequireFinite(Eigen::Vector2d(r.error_omega, r.error_v), at, "the pose error");
    const std::vector<LimitViolation> outside =
        cd ? WrapIntoJointRanges(coordinates, *qr.model, CouplingOf(qr), q0, r.q) : WrapIntoJointRanges(*qr.model, q0, r.q);
    const std::string reason = IkFailure(cd ? coordinates : qr.model->joints, r, opt, outside);
    w.BeginObject(reason.empty() ? 6 : 7);
    w.Key("q");
    w.Vector(r.q);
    w.MemberBool("success", reason.empty());
    if (!reason.empty()) w.Member("reason", reason);
    w.MemberInt("iterations", r.iterations);
    w.Member("error_omega", r.error_omega);
    w.Member("error_v", r.error_v);
    w.Member("frame", qr.model->frames[static_cast<std::size_t>(frame)].name);
    w.End();
  });
}

// What every query route's body may be besides plain JSON (docs/api.md, "Formats"): CBOR with
// RFC 8746 typed arrays, and the gzip content coding.
json WireForms(json op) {
  op["requestBody"]["description"] =
      "JSON, CBOR or MessagePack (Content-Type). In CBOR any array of numbers may be an RFC 8746 typed array "
      "(tag 86: float64, little endian); a request that sends one is answered with typed arrays in CBOR. "
      "Content-Encoding: gzip is accepted; the inflated body counts against --max-body-bytes (413 beyond).";
  op["parameters"] = {{{"name", "Content-Encoding"},
                       {"in", "header"},
                       {"required", false},
                       {"description", "gzip (inflated by the server) or identity; anything else: 415"},
                       {"schema", {{"enum", {"gzip", "identity"}}}}}};
  return op;
}

json InverseDynamicsOperation(const Limits&) {
  json common = LoadFields();
  common["explain"] = {{"type", "boolean"}, {"description", "also return every term of the recursion per link"}};
  const json q = JointVector("joint positions (rad | m)"), qd = JointVector("joint velocities (rad/s | m/s)");
  const json qdd = JointVector("joint accelerations (rad/s^2 | m/s^2)");
  const json tau = JointVector("joint torques/forces (N m | N)");
  return WireForms({{"requestBody",
           JsonRequestBody(QueryBody(common, {{"q", q}, {"qd", qd}, {"qdd", qdd}, {"f_tip", LoadFields()["f_tip"]}},
                                     {"q", "qd", "qdd"}))},
          {"responses",
           {{"200", JsonOk(QueryAnswer(
                        Obj({{"tau", tau}, {"links", {{"type", "array"}, {"items", Ref("LinkTerms")}}}}, {"tau"})))}}}});
}

json MassMatrixOperation(const Limits&) {
  return WireForms({{"requestBody",
           JsonRequestBody(QueryBody({{"robot", RobotField()},
                                      {"method", {{"enum", {"crba", "newton_euler"}}, {"default", "crba"}}}},
                                     {{"q", JointVector("joint positions (rad | m)")}}, {"q"}))},
          {"responses",
           {{"200", JsonOk(QueryAnswer(Obj({{"mass_matrix", Rows("M(q), n x n, row-major")}}, {"mass_matrix"})))}}}});
}

json ForwardDynamicsOperation(const Limits&) {
  const json q = JointVector("joint positions (rad | m)"), qd = JointVector("joint velocities (rad/s | m/s)");
  const json tau = JointVector("joint torques/forces (N m | N)");
  json top = LoadFields();
  top["method"] = {{"enum", {"aba", "newton_euler"}}, {"default", "aba"}};
  return WireForms({{"requestBody", JsonRequestBody(QueryBody(top,
                                                    {{"q", q}, {"qd", qd}, {"tau", tau}, {"f_tip", LoadFields()["f_tip"]}},
                                                    {"q", "qd", "tau"}))},
          {"responses",
           {{"200", JsonOk(QueryAnswer(Obj({{"qdd", JointVector("joint accelerations (rad/s^2 | m/s^2)")}}, {"qdd"})))},
            {"422", ProblemResponse("M(q) is singular (a massless moving body), or a number overflowed",
                                    {"singular-mass-matrix", "numerical-error"})}}}});
}

json BiasForcesOperation(const Limits&) {
  const json q = JointVector("joint positions (rad | m)"), qd = JointVector("joint velocities (rad/s | m/s)");
  return WireForms({{"requestBody",
           JsonRequestBody(QueryBody(LoadFields(), {{"q", q}, {"qd", qd}, {"f_tip", LoadFields()["f_tip"]}}, {"q", "qd"}))},
          {"responses",
           {{"200", JsonOk(QueryAnswer(Obj({{"c", Vec("c(q, qd): VelQuadraticForces")},
                                            {"g", Vec("g(q): GravityForces")},
                                            {"jt_f", Vec("J^T(q) F_tip: EndEffectorForces")}},
                                           {"c", "g", "jt_f"})))}}}});
}

json ForwardKinematicsOperation(const Limits&) {
  const json common = {{"robot", RobotField()}, {"frame", FrameField()}};
  return WireForms({{"requestBody", JsonRequestBody(QueryBody(
                              common, {{"q", JointVector("joint positions (rad | m)")}, {"frame", FrameField()}}, {"q"}))},
          {"responses",
           {{"200", JsonOk(QueryAnswer(Obj({{"frame", {{"type", "string"}}},
                                            {"transform", Rows("4 x 4 pose T_{0,frame} in the base frame")}},
                                           {"frame", "transform"})))}}}});
}

json JacobianOperation(const Limits&) {
  json common = {{"robot", RobotField()}, {"frame", FrameField()}};
  common["kind"] = {{"enum", {"space", "body"}}, {"default", "space"}};
  return WireForms({{"requestBody", JsonRequestBody(QueryBody(
                              common, {{"q", JointVector("joint positions (rad | m)")}, {"frame", FrameField()}}, {"q"}))},
          {"responses",
           {{"200", JsonOk(QueryAnswer(Obj({{"frame", {{"type", "string"}}},
                                            {"kind", {{"type", "string"}}},
                                            {"jacobian", Rows("6 x n; rows 0-2 angular, 3-5 linear")}},
                                           {"jacobian"})))}}}});
}

json InverseKinematicsOperation(const Limits& l) {
  const json q = JointVector("joint positions (rad | m)");
  json common = {{"robot", RobotField()}, {"frame", FrameField()}};
  common["kind"] = {{"enum", {"space", "body"}}, {"default", "body"}};
  common["eomg"] = {{"type", "number"}, {"default", 1e-6}, {"description", "angular tolerance (rad)"}};
  common["ev"] = {{"type", "number"}, {"default", 1e-6}, {"description", "linear tolerance (m)"}};
  common["max_iterations"] = {{"type", "integer"}, {"default", 100}, {"maximum", l.max_ik_iterations}};
  common["damping"] = {{"type", "number"}, {"default", 0}};
  common["clamp_to_limits"] = {{"type", "boolean"}, {"default", false}};
  return WireForms({{"requestBody",
           JsonRequestBody(QueryBody(
               common, {{"target", Rows("4 x 4 target pose of the frame")}, {"q0", q}, {"frame", FrameField()}},
               {"target"}))},
          {"responses",
           {{"200", JsonOk(QueryAnswer(Obj({{"q", q},
                                            {"success", {{"type", "boolean"}}},
                                            {"reason",
                                             {{"type", "string"},
                                              {"description", "only when success is false: the error left, or the "
                                                              "joints outside their limits"}}},
                                            {"iterations", {{"type", "integer"}}},
                                            {"error_omega", {{"type", "number"}}},
                                            {"error_v", {{"type", "number"}}},
                                            {"frame", {{"type", "string"}}}},
                                           {"q", "success"})))}}}});
}

#define CHAINDYN_JSON_POST "-H 'Content-Type: application/json' -d "

const std::vector<Route>& DynamicsRoutes() {
  static const std::vector<Route> routes = {
      {"POST", "/inverse-dynamics", InverseDynamics, "tau = M(q) qdd + c(q, qd) + g(q) + J^T F_tip",
       "curl BASE/inverse-dynamics " CHAINDYN_JSON_POST
       "'{\"robot\":\"ur5\",\"q\":[0,0,0,0,0,0],\"qd\":[0,0,0,0,0,0],\"qdd\":[0,0,0,0,0,0]}'",
       InverseDynamicsOperation, kFrontMayAnswer},
      {"POST", "/mass-matrix", MassMatrix, "the mass matrix M(q)",
       "curl BASE/mass-matrix " CHAINDYN_JSON_POST "'{\"robot\":\"ur5\",\"q\":[0,0.5,0,0,0,0]}'", MassMatrixOperation,
       kFrontMayAnswer},
      {"POST", "/forward-dynamics", ForwardDynamics, "qdd = M(q)^-1 (tau - c - g - J^T F_tip)",
       "curl BASE/forward-dynamics " CHAINDYN_JSON_POST
       "'{\"robot\":\"ur5\",\"q\":[0,0,0,0,0,0],\"qd\":[0,0,0,0,0,0],\"tau\":[0,0,0,0,0,0]}'",
       ForwardDynamicsOperation, kFrontMayAnswer},
      {"POST", "/bias-forces", BiasForces, "c(q, qd), g(q) and J^T(q) F_tip separately",
       "curl BASE/bias-forces " CHAINDYN_JSON_POST "'{\"robot\":\"ur5\",\"q\":[0,0.5,0,0,0,0],\"qd\":[1,0,0,0,0,0]}'",
       BiasForcesOperation, kFrontMayAnswer},
      {"POST", "/forward-kinematics", ForwardKinematics, "the 4x4 pose of a frame in the base frame",
       "curl BASE/forward-kinematics " CHAINDYN_JSON_POST "'{\"robot\":\"ur5\",\"q\":[0,0,0,0,0,0]}'",
       ForwardKinematicsOperation, kFrontMayAnswer},
      {"POST", "/jacobian", Jacobian, "the space or body Jacobian (6 x n, angular rows first)",
       "curl BASE/jacobian " CHAINDYN_JSON_POST "'{\"robot\":\"ur5\",\"q\":[0,0,0,0,0,0],\"kind\":\"space\"}'",
       JacobianOperation, kFrontMayAnswer},
      {"POST", "/inverse-kinematics", InverseKinematics, "joint angles that reach a target pose",
       "curl BASE/inverse-kinematics " CHAINDYN_JSON_POST
       "'{\"robot\":\"ur5\",\"target\":[[1,0,0,0.4],[0,1,0,0.1],[0,0,1,0.4],[0,0,0,1]],\"q0\":[0,-1,1,0,1,0]}'",
       InverseKinematicsOperation},
  };
  return routes;
}

void DynamicsSchemas(json& schemas, const Limits&) {
  schemas["LinkTerms"] = {
      {"type", "object"},
      {"description", "every 6-vector angular part first: twists (omega, v), wrenches (m, f)"}};
}

}  // namespace

const EndpointFamily kDynamics = {"dynamics", DynamicsRoutes, DynamicsSchemas};

}  // namespace chaindyn::api::endpoints
