// chaindyn/api/endpoints/trajectory.cpp — the book's chapter 9 as routes: POST /trajectory (the
// time scalings and the joint, screw and Cartesian trajectories of core/trajectory.hpp) and
// POST /time-optimal (the minimum-time time scaling of a path under torque limits,
// core/time_optimal.hpp: reachability analysis, TOPP-RA's formulation).
#include "core/trajectory.hpp"

#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "api/endpoints/families.hpp"
#include "api/endpoints/openapi.hpp"
#include "api/wire/query.hpp"
#include "core/coupled_dynamics.hpp"
#include "core/inverse_kinematics.hpp"
#include "core/time_optimal.hpp"

namespace chaindyn::api::endpoints {

namespace {

using namespace openapi;

// A /trajectory request, read and checked (`at` is its JSON pointer: "" or "/path/trajectory").
struct TrajectoryRequest {
  RobotPtr robot;           // null without "robot"
  std::string kind;         // "joint" | "screw" | "cartesian"
  VectorXd q_start, q_end;  // joint
  Matrix4d X_start, X_end;  // screw, cartesian
  double duration = 0;
  int method = 5;         // 3 cubic, 5 quintic
  std::vector<double> t;  // the sample times; the last is always the duration
  bool inverse_kinematics = false;
  int frame = -1;
  VectorXd q0;
};

std::string At(const std::string& at, const char* key) { return at + "/" + key; }

// A joint vector of any length (n < 0) or of n entries.
VectorXd ReadJoints(const Value& v, const std::string& pointer, const char* what, int n) {
  VectorXd out;
  if (n < 0) {
    if (!v.is_array() || v.size == 0)
      throw Invalid(pointer, std::string(what) + " must be a non-empty array of numbers");
    n = static_cast<int>(v.size);
  }
  ReadVector(v, pointer, what, n, out);
  return out;
}

Matrix4d ReadPose(const Value& v, const std::string& pointer) {
  MatrixXd m;
  ReadMatrix(v, pointer, 4, 4, m);
  return m;
}

TrajectoryRequest ReadTrajectory(Call& call, const Value& body, const std::string& at, RobotPtr outer) {
  ObjectReader r(body, at);
  TrajectoryRequest tr;
  if (const Value* rb = r.Get("robot")) tr.robot = call.service.ResolveRobot(rb, At(at, "robot"));
  if (outer) {
    if (tr.robot && tr.robot->name != outer->name)
      throw Invalid(At(at, "robot"), "the trajectory names robot \"" + tr.robot->name + "\", the request \"" +
                                         outer->name + "\": leave it out or name the same robot");
    tr.robot = outer;
  }
  const Model* model = tr.robot ? &tr.robot->robot->model : nullptr;
  const int n = tr.robot ? tr.robot->robot->coupling.dof() : -1;
  tr.kind = r.String("kind");
  if (tr.kind != "joint" && tr.kind != "screw" && tr.kind != "cartesian")
    throw Invalid(At(at, "kind"), "kind must be \"joint\", \"screw\" or \"cartesian\", not \"" + tr.kind + "\"");
  if (tr.kind == "joint") {
    tr.q_start = ReadJoints(r.Require("start"), At(at, "start"), "start", n);
    tr.q_end = ReadJoints(r.Require("end"), At(at, "end"), "end", static_cast<int>(tr.q_start.size()));
  } else {
    tr.X_start = ReadPose(r.Require("start"), At(at, "start"));
    tr.X_end = ReadPose(r.Require("end"), At(at, "end"));
    try {
      ScrewPath(tr.X_start, tr.X_end, 0);  // checks both are rigid transforms
    } catch (const chaindyn::InvalidArgument& e) {
      throw Invalid(At(at, e.argument() == "Xstart" ? "start" : "end"), e.what());
    }
  }
  tr.duration = r.Number("duration");
  if (!(tr.duration > 0)) throw Invalid(At(at, "duration"), "duration must be > 0 (s)");
  const std::string scaling = r.String("scaling", std::string("quintic"));
  if (scaling != "cubic" && scaling != "quintic")
    throw Invalid(At(at, "scaling"), "scaling must be \"cubic\" or \"quintic\", not \"" + scaling + "\"");
  tr.method = scaling == "cubic" ? 3 : 5;
  const std::size_t cap = call.service.limits().max_batch;
  const bool has_samples = r.Has("samples"), has_dt = r.Has("dt");
  if (has_samples == has_dt) throw Invalid(At(at, "samples"), "give either \"samples\" or \"dt\" (exactly one)");
  if (has_samples) {
    const auto N = r.Integer("samples", 2, static_cast<std::int64_t>(cap));
    // t_i = i Tf / (N - 1), the last exactly Tf (the book's sampling)
    for (std::int64_t i = 0; i < N; ++i)
      tr.t.push_back(i == N - 1 ? tr.duration : tr.duration * static_cast<double>(i) / static_cast<double>(N - 1));
  } else {
    const double dt = r.Number("dt");
    if (!(dt > 0)) throw Invalid(At(at, "dt"), "dt must be > 0 (s)");
    const double steps = std::ceil(tr.duration / dt * (1 - 1e-12));
    if (!(steps + 1 <= static_cast<double>(cap)))
      throw LimitExceeded(At(at, "dt"),
                          "duration / dt gives more than " + std::to_string(cap) + " samples (--max-batch)",
                          "max-batch", static_cast<double>(cap));
    // t_k = k dt while k dt < duration, then the duration itself
    const auto K = static_cast<std::int64_t>(steps);
    for (std::int64_t k = 0; k < K; ++k) tr.t.push_back(static_cast<double>(k) * dt);
    tr.t.push_back(tr.duration);
  }
  tr.inverse_kinematics = r.Bool("inverse_kinematics", false);
  // frame and q0 steer the inverse kinematics: of inverse_kinematics, or of a /time-optimal path
  const bool ik = tr.inverse_kinematics || (outer && tr.kind != "joint");
  if (tr.inverse_kinematics) {
    if (!tr.robot) throw Invalid(At(at, "inverse_kinematics"), "inverse_kinematics needs a \"robot\"");
    if (tr.kind == "joint")
      throw Invalid(At(at, "inverse_kinematics"), "inverse_kinematics is for the screw and cartesian kinds");
  }
  if (const Value* f = r.Get("frame")) {
    if (!ik) throw Invalid(At(at, "frame"), "frame is the frame that inverse_kinematics moves");
    if (!f->is_string()) throw Invalid(At(at, "frame"), "frame must be a frame name (string)");
    tr.frame = model->FindFrame(std::string(f->str()));
    if (tr.frame < 0) throw Invalid(At(at, "frame"), "no frame called \"" + std::string(f->str()) + "\"");
  } else if (model) {
    tr.frame = model->tip_frame;
  }
  if (const Value* q0 = r.Get("q0")) {
    if (!ik) throw Invalid(At(at, "q0"), "q0 seeds inverse_kinematics");
    tr.q0 = ReadJoints(*q0, At(at, "q0"), "q0", n);
  } else if (ik) {
    tr.q0 = VectorXd::Zero(n);
  }
  r.Finish();
  return tr;
}

Matrix4d PoseAt(const TrajectoryRequest& tr, double s) {
  return tr.kind == "screw" ? ScrewPath(tr.X_start, tr.X_end, s) : CartesianPath(tr.X_start, tr.X_end, s);
}

// Joint solutions of the poses at `s` (IK seeded from the previous sample's answer).
void TrackPoses(const Call& call, const TrajectoryRequest& tr, const std::vector<double>& s, MatrixXd& q,
                std::vector<bool>& success) {
  const urdf::Robot& robot = *tr.robot->robot;
  const bool coupled = !robot.coupling.identity();
  Data& data = ThreadData(*tr.robot);
  const int n = robot.coupling.dof();
  q.resize(static_cast<Eigen::Index>(s.size()), n);
  success.assign(s.size(), false);
  VectorXd seed = tr.q0;
  IKOptions opt;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Matrix4d T = PoseAt(tr, s[i]);
    const IKResult r = coupled ? chaindyn::InverseKinematics(robot.model, robot.coupling, ThreadCoupledData(*tr.robot),
                                                             tr.frame, T, seed, opt)
                               : chaindyn::InverseKinematics(robot.model, data, tr.frame, T, seed, opt);
    success[i] = r.success && r.q.allFinite();
    if (r.q.allFinite()) seed = r.q;
    q.row(static_cast<Eigen::Index>(i)) = seed.transpose();
    call.CheckDeadline();
  }
}

void Trajectory(Call& call) {
  const TrajectoryRequest tr = ReadTrajectory(call, call.Body(), "", nullptr);
  const std::size_t N = tr.t.size();
  const bool joint = tr.kind == "joint";
  const double per = joint ? 3.0 * static_cast<double>(tr.q_start.size()) : 16.0 + (tr.inverse_kinematics ? 8 : 0);
  call.CheckResponseSize(static_cast<double>(N) * (4 + per), "/samples",
                         "the answer of " + std::to_string(N) + " samples");
  VectorXd t(N), s(N), sd(N), sdd(N);
  for (std::size_t i = 0; i < N; ++i) {
    // the book's CubicTimeScaling / QuinticTimeScaling and their derivatives
    const TimeScalingSample ts = TimeScaling(tr.method, tr.duration, tr.t[i]);
    t[i] = tr.t[i];
    s[i] = ts.s;
    sd[i] = ts.sd;
    sdd[i] = ts.sdd;
  }
  Writer w = call.MakeWriter(64 + static_cast<std::size_t>(per * 24 + 100) * N);
  w.BeginObject();
  w.Key("t");
  w.Vector(t);
  w.Key("s");
  w.Vector(s);
  w.Key("sdot");
  w.Vector(sd);
  w.Key("sddot");
  w.Vector(sdd);
  if (joint) {
    // theta = start + s (end - start), thetadot = sdot (end - start), thetaddot = sddot (end - start)
    const VectorXd d = tr.q_end - tr.q_start;
    MatrixXd q(N, d.size()), qd(N, d.size()), qdd(N, d.size());
    for (std::size_t i = 0; i < N; ++i) {
      const auto r = static_cast<Eigen::Index>(i);
      q.row(r) = (tr.q_start + s[r] * d).transpose();
      qd.row(r) = (sd[r] * d).transpose();
      qdd.row(r) = (sdd[r] * d).transpose();
    }
    w.Key("q");
    w.Rows(q);
    w.Key("qd");
    w.Rows(qd);
    w.Key("qdd");
    w.Rows(qdd);
  } else {
    w.Key("poses");
    w.BeginArray(N);
    for (std::size_t i = 0; i < N; ++i) w.Rows(PoseAt(tr, s[static_cast<Eigen::Index>(i)]));
    w.End();
    if (tr.inverse_kinematics) {
      MatrixXd q;
      std::vector<bool> ok;
      TrackPoses(call, tr, std::vector<double>(s.data(), s.data() + s.size()), q, ok);
      w.Key("q");
      w.Rows(q);
      w.Key("success");
      w.BeginArray(N);
      for (const bool b : ok) w.Bool(b);
      w.End();
    }
  }
  w.End();
  call.Reply(w);
}

// The joint path of a /time-optimal request: waypoints joined by the natural cubic spline, or the
// path of a /trajectory request (its timing is not used: only the geometry). A screw or Cartesian
// path is tracked by inverse kinematics at its samples' count of uniformly spaced s, and the
// joint solutions joined by the spline.
std::unique_ptr<JointPath> ReadPath(Call& call, ObjectReader& path, const RobotPtr& robot) {
  const int n = robot->robot->coupling.dof();
  const bool has_q = path.Has("q"), has_traj = path.Has("trajectory");
  if (has_q == has_traj) throw Invalid("/path", "path must have exactly one of \"q\" (waypoints) or \"trajectory\"");
  if (has_q) {
    const Value& q = path.Require("q");
    if (!q.is_array() || q.size < 2) throw Invalid("/path/q", "path.q must be an array of at least 2 waypoints");
    if (q.size > call.service.limits().max_batch)
      throw LimitExceeded("/path/q", "path.q has more than --max-batch waypoints", "max-batch",
                          static_cast<double>(call.service.limits().max_batch));
    MatrixXd wp(q.size, n);
    VectorXd row;
    for (std::uint32_t k = 0; k < q.size; ++k) {
      ReadVector(q[k], "/path/q/" + std::to_string(k), "the waypoint", n, row);
      wp.row(k) = row.transpose();
    }
    return std::make_unique<CubicSplinePath>(wp);
  }
  const TrajectoryRequest tr = ReadTrajectory(call, path.Require("trajectory"), "/path/trajectory", robot);
  if (tr.kind == "joint") return std::make_unique<StraightJointPath>(tr.q_start, tr.q_end);
  const std::size_t K = tr.t.size();
  std::vector<double> s(K);
  for (std::size_t k = 0; k < K; ++k) s[k] = k + 1 == K ? 1.0 : static_cast<double>(k) / static_cast<double>(K - 1);
  MatrixXd q;
  std::vector<bool> ok;
  TrackPoses(call, tr, s, q, ok);
  for (std::size_t k = 0; k < K; ++k)
    if (!ok[k])
      throw ApiError(422, "inverse-kinematics-failed", "inverse kinematics failed",
                     "the pose of the path at s = " + std::to_string(s[k]) + " (sample " + std::to_string(k) +
                         ") has no inverse-kinematics solution from the previous sample's (give another q0, or "
                         "waypoints in path.q)",
                     "/path/trajectory");
  return std::make_unique<CubicSplinePath>(q);
}

void TimeOptimal(Call& call) {
  ObjectReader top(call.Body(), "");
  const Query qr = ReadQuery(call, top, false);
  const urdf::Robot& robot = *qr.robot->robot;
  if (!robot.coupling.identity())
    throw ApiError(422, "unsupported", "unsupported robot",
                   "robot \"" + qr.robot->name + "\" has mimic joints: /time-optimal takes robots without them",
                   "/robot");
  const Model& model = *qr.model;
  const int n = model.dof();
  ObjectReader path(top.Require("path"), "/path");
  const std::unique_ptr<JointPath> joint_path = ReadPath(call, path, qr.robot);
  path.Finish();
  TimeOptimalOptions o;
  if (const Value* v = top.Get("tau_max")) {
    ReadVector(*v, "/tau_max", "tau_max", n, o.tau_max);
  } else {
    o.tau_max.resize(n);
    for (int j = 0; j < n; ++j) {
      const double e = model.joints[j].limits.effort;
      if (!(e > 0) || !std::isfinite(e))
        throw Invalid("/tau_max", "joint \"" + model.joints[j].name +
                                      "\" has no effort limit in the robot's URDF: "
                                      "give tau_max");
      o.tau_max[j] = e;
    }
  }
  if (const Value* v = top.Get("qd_max")) ReadVector(*v, "/qd_max", "qd_max", n, o.qd_max);
  o.gravity = model.gravity;
  if (const Value* g = top.Get("gravity")) o.gravity = ReadVector3(*g, "/gravity", "gravity");
  o.grid = static_cast<int>(top.Integer(
      "grid", 3, static_cast<std::int64_t>(std::min<std::size_t>(call.service.limits().max_batch, 1000000)), 1000));
  top.Finish();
  call.CheckResponseSize(static_cast<double>(o.grid) * (5 + 4.0 * n), "/grid",
                         "the answer on " + std::to_string(o.grid) + " grid points");
  TimeOptimalResult r;
  try {
    r = TimeOptimalScaling(model, *joint_path, o);
  } catch (const chaindyn::InvalidArgument& e) {
    throw Invalid("/" + e.argument(), e.what());
  } catch (const PathInfeasible& e) { throw ApiError(422, "infeasible-path", "infeasible path", e.what(), "/path"); }
  call.CheckDeadline();
  Writer w = call.MakeWriter(256 + static_cast<std::size_t>(o.grid) * (120 + 96 * static_cast<std::size_t>(n)));
  w.BeginObject();
  w.Member("duration", r.duration);
  w.Member("method", TimeOptimalMethod());
  w.Key("t");
  w.Vector(r.t);
  w.Key("s");
  w.Vector(r.s);
  w.Key("sdot");
  w.Vector(r.sdot);
  w.Key("sddot");
  w.Vector(r.sddot);
  w.Key("q");
  w.Rows(r.q);
  w.Key("qd");
  w.Rows(r.qd);
  w.Key("qdd");
  w.Rows(r.qdd);
  w.Key("tau");
  w.Rows(r.tau);
  w.Key("switches");
  w.Numbers(r.switches.data(), r.switches.size());
  w.End();
  call.Reply(w);
}

// ---- OpenAPI ----

json Matrix4Field(const std::string& what) { return Rows(what + ": 4 x 4 pose in the base frame {s}"); }

json TrajectoryRequestSchema() {
  return Obj({{"robot", RobotField()},
              {"kind", {{"enum", {"joint", "screw", "cartesian"}}}},
              {"start", {{"description", "joint: the joint vector at s = 0; screw, cartesian: a 4 x 4 pose in {s}"}}},
              {"end", {{"description", "joint: the joint vector at s = 1; screw, cartesian: a 4 x 4 pose in {s}"}}},
              {"duration", {{"type", "number"}, {"exclusiveMinimum", 0}, {"description", "Tf (s)"}}},
              {"scaling",
               {{"enum", {"cubic", "quintic"}},
                {"default", "quintic"},
                {"description", "the book's CubicTimeScaling (9.15) or QuinticTimeScaling (9.20)"}}},
              {"samples", {{"type", "integer"}, {"minimum", 2}, {"description", "t_i = i Tf / (samples - 1)"}}},
              {"dt", {{"type", "number"}, {"exclusiveMinimum", 0}, {"description", "t_k = k dt, then t = Tf"}}},
              {"inverse_kinematics",
               {{"type", "boolean"},
                {"default", false},
                {"description", "screw, cartesian with a robot: the joint path tracking the poses"}}},
              {"frame", FrameField()},
              {"q0", JointVector("the seed of the first sample's inverse kinematics (default zeros)")}},
             {"kind", "start", "end", "duration"});
}

json TrajectoryOperation(const Limits&) {
  const json rows = Rows("one row per sample");
  return {{"requestBody", JsonRequestBody(TrajectoryRequestSchema())},
          {"responses",
           {{"200", JsonOk(Obj({{"t", Vec("sample times (s)")},
                                {"s", Vec("s(t)")},
                                {"sdot", Vec("ds/dt (1/s)")},
                                {"sddot", Vec("d2s/dt2 (1/s^2)")},
                                {"q", Rows("joint: theta(s(t)); with inverse_kinematics: the tracking joint path")},
                                {"qd", rows},
                                {"qdd", rows},
                                {"poses", {{"type", "array"}, {"items", Matrix4Field("X(s(t))")}}},
                                {"success",
                                 {{"type", "array"},
                                  {"items", {{"type", "boolean"}}},
                                  {"description", "inverse_kinematics: converged, per sample"}}}},
                               {"t", "s", "sdot", "sddot"}))}}}};
}

json TimeOptimalOperation(const Limits&) {
  const json path = {
      {"type", "object"},
      {"description",
       "exactly one of q (waypoints joined by a natural cubic spline in s, knots s_i = i / (N - 1)) or "
       "trajectory (a /trajectory request: its path; screw and cartesian paths are tracked by inverse kinematics)"},
      {"properties",
       {{"q", {{"type", "array"}, {"minItems", 2}, {"items", JointVector("a waypoint")}}},
        {"trajectory", TrajectoryRequestSchema()}}}};
  return {
      {"requestBody",
       JsonRequestBody(Obj({{"robot", RobotField()},
                            {"path", path},
                            {"tau_max", JointVector("torque limits (N m | N), |tau| <= tau_max; default the URDF "
                                                    "effort limits")},
                            {"qd_max", JointVector("velocity limits (rad/s | m/s); default none")},
                            {"gravity", Vec("g in the base frame (m/s^2), default the robot's")},
                            {"grid", {{"type", "integer"}, {"minimum", 3}, {"default", 1000}}}},
                           {"robot", "path"}))},
      {"responses",
       {{"200", JsonOk(Obj({{"duration", {{"type", "number"}, {"description", "the minimum time (s)"}}},
                            {"method", {{"type", "string"}}},
                            {"t", Vec("time at each grid point (s)")},
                            {"s", Vec("grid points s_i = i / (grid - 1)")},
                            {"sdot", Vec("ds/dt (1/s)")},
                            {"sddot", Vec("d2s/dt2 (1/s^2), constant on each grid interval")},
                            {"q", Rows("theta(s_i)")},
                            {"qd", Rows("theta' sdot")},
                            {"qdd", Rows("theta' sddot + theta'' sdot^2")},
                            {"tau", Rows("m(s) sddot + c(s) sdot^2 + g(s)")},
                            {"switches", Vec("s where the bound that limits the acceleration changes")}},
                           {"duration", "t", "s", "sdot", "sddot", "q", "qd", "qdd", "tau", "switches"}))},
        {"422", ProblemResponse("infeasible path (the first s and the joint), a path outside the joint limits, a pose the "
                                "inverse kinematics cannot reach, or a robot with mimic joints",
                                {"infeasible-path", "inverse-kinematics-failed", "unsupported"})}}}};
}

#define CHAINDYN_JSON_POST "-H 'Content-Type: application/json' -d "

const std::vector<Route>& TrajectoryRoutes() {
  static const std::vector<Route> routes = {
      {"POST", "/trajectory", Trajectory, "the book's time scalings and joint, screw and Cartesian trajectories",
       "curl BASE/trajectory " CHAINDYN_JSON_POST
       "'{\"kind\":\"joint\",\"start\":[0,0],\"end\":[1,2],\"duration\":2,\"scaling\":\"cubic\",\"samples\":5}'",
       TrajectoryOperation},
      {"POST", "/time-optimal", TimeOptimal, "the minimum-time time scaling of a path under torque limits",
       "curl BASE/time-optimal " CHAINDYN_JSON_POST
       "'{\"robot\":\"ur5\",\"path\":{\"q\":[[0,-1,1,0,0,0],[1,-1.5,1.5,0.5,0,0]]},\"grid\":200}'",
       TimeOptimalOperation},
  };
  return routes;
}

void TrajectorySchemas(json&, const Limits&) {}

}  // namespace

const EndpointFamily kTrajectory = {"trajectory", TrajectoryRoutes, TrajectorySchemas};

}  // namespace chaindyn::api::endpoints
