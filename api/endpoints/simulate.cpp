// chaindyn/api/endpoints/simulate.cpp — POST /simulate.
//
// ReadSimulateRequest (the body, to a SimulateRequest) -> RunSimulation (core Simulate /
// SimulateControl) -> ToStored + StoreSimulation (the ResultStore) -> WriteSimulation (200 with a
// Location header), or with "async": true SubmitSimulation (a job on the store's worker pool,
// 202). The torque source is one piece: TorqueSource, ReadTorques, RunWithTorques.
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>

#include "api/endpoints/picture.hpp"
#include "api/endpoints/simulations.hpp"
#include "api/http/http.hpp"
#include "api/http/service.hpp"
#include "api/storage/atomic_file.hpp"
#include "api/storage/store.hpp"
#include "api/wire/problem.hpp"
#include "api/wire/query.hpp"
#include "core/control.hpp"
#include "core/simulate.hpp"
#include "core/torque_source.hpp"
#include "core/trajectory.hpp"
#include "render/frames.hpp"

namespace chaindyn::api::endpoints::simulation {

namespace {

struct RenderRequest {
  bool enabled = false;
  double fps = 30;
  int width = 640, height = 480;
  std::optional<render::Camera> camera;
  std::string camera_json;  // verbatim, stored with the result
};

RenderRequest ReadRender(const Value& v, const Limits& l, const std::string& ptr) {
  ObjectReader r(v, ptr);
  RenderRequest rr;
  rr.enabled = true;
  rr.fps = r.Number("fps", 30.0);
  const double max_fps = render::FrameLimits{}.max_fps;  // the frame sampler's bound
  if (!(rr.fps > 0) || rr.fps > max_fps)
    throw Invalid(r.Pointer("fps"), "fps must be in (0, " + std::to_string(static_cast<int>(max_fps)) + "]");
  rr.width = static_cast<int>(r.Integer("width", 1, 1 << 20, 640));
  rr.height = static_cast<int>(r.Integer("height", 1, 1 << 20, 480));
  CheckImageSize(l, rr.width, rr.height, ptr);
  if (const Value* c = r.Get("camera")) {
    rr.camera = ReadCamera(*c, r.Pointer("camera"));
    rr.camera_json = ValueToJson(*c);
  }
  r.Finish();
  return rr;
}

// The joint torques of a simulation, from "torques":
//   {"constant": [...]} | {"table": {"t": [...], "tau": [[...], ...]}} | {"controller": {...}}
// (absent: zero torques). Open-loop sources are core's (core/torque_source.hpp); a controller
// runs through core's SimulateControl.
struct TorqueSource {
  TorqueFunction open_loop;  // empty with a controller (and for zero torques)
  bool controller = false;
  ControlOptions control;
  std::optional<QuinticJointTrajectory> reference;  // the controller's goal trajectory from q0
  std::optional<SampledJointTrajectory> sampled;    // or a planned motion ("reference")
  RobotPtr model_robot;  // "model": the controller's own robot (kept alive for control.controller_model)
};

// "model": {"robot": name | {"urdf": ...}, "gravity": [..]}: the controller's (possibly wrong)
// model, as the book's SimulateControl has it (Mtildelist, Gtildelist, gtilde).
void ReadControllerModel(Call& call, const Value& mv, int n, TorqueSource& src) {
  const std::string at = "/torques/controller/model";
  ObjectReader m(mv, at);
  if (m.Has("robot")) {
    src.model_robot = call.service.ResolveRobot(m.Get("robot"), at + "/robot");
    const JointCoupling& coupling = src.model_robot->robot->coupling;
    if (coupling.dof() != n)
      throw Invalid(at + "/robot", "the controller's model has " + std::to_string(coupling.dof()) +
                                       " joints, the robot has " + std::to_string(n));
    src.control.controller_model = &src.model_robot->robot->model;
    if (!coupling.identity()) src.control.controller_coupling = &coupling;
  }
  if (const Value* g = m.Get("gravity")) src.control.controller_gravity = ReadVector3(*g, at + "/gravity", "gravity");
  m.Finish();
}

// "reference": the samples t, q and qd (estimated from q when absent) of a /trajectory or
// /time-optimal answer, joined by cubic Hermite interpolation (core/trajectory.hpp). The answer's
// other members are accepted and not used.
SampledJointTrajectory ReadReference(const Value& v, int n) {
  const std::string at = "/torques/controller/reference";
  ObjectReader r(v, at);
  const Value& times = r.Require("t");
  if (!times.is_array() || times.size < 2) throw Invalid(at + "/t", "t must be an array of at least 2 times (s)");
  VectorXd t(times.size);
  for (std::uint32_t k = 0; k < times.size; ++k) {
    t[k] = ReadNumber(times[k], at + "/t/" + std::to_string(k));
    if (k && !(t[k] > t[k - 1])) throw Invalid(at + "/t/" + std::to_string(k), "times must be strictly increasing");
  }
  MatrixXd q, qd;
  ReadMatrix(r.Require("q"), at + "/q", static_cast<int>(times.size), n, q);
  if (const Value* d = r.Get("qd")) ReadMatrix(*d, at + "/qd", static_cast<int>(times.size), n, qd);
  for (const char* other : {"duration", "method", "s", "sdot", "sddot", "qdd", "tau", "switches", "poses", "success"})
    r.Get(other);
  r.Finish();
  return qd.size() ? SampledJointTrajectory(t, q, qd) : SampledJointTrajectory(t, q);
}

void ReadTorqueController(Call& call, const Value& cv, const VectorXd& q0, TorqueSource& src) {
  src.controller = true;
  ControlOptions& copt = src.control;
  ObjectReader c(cv, "/torques/controller");
  const std::string kind = c.String("kind", std::string("computed_torque"));
  if (kind != "computed_torque" && kind != "pd" && kind != "pid")
    throw Invalid("/torques/controller/kind", "kind must be \"computed_torque\", \"pd\" or \"pid\"");
  copt.controller = ParseControllerKind(kind);
  // "reference": a /trajectory or /time-optimal answer to track, instead of the quintic to "goal"
  const Value* ref = c.Get("reference");
  if (ref && (c.Has("goal") || c.Has("duration")))
    throw Invalid("/torques/controller/reference", "give either \"reference\" or \"goal\" (and \"duration\")");
  VectorXd goal;
  if (!ref) ReadVector(c.Require("goal"), "/torques/controller/goal", "goal", static_cast<int>(q0.size()), goal);
  const double Tf = ref ? 1.0 : c.Number("duration", 1.0);
  if (!(Tf > 0)) throw Invalid("/torques/controller/duration", "duration must be > 0 (s)");
  copt.Kp = c.Number("kp", copt.Kp);
  copt.Ki = c.Number("ki", 0.0);
  copt.Kd = c.Number("kd", copt.Kd);
  for (auto [g, name] : {std::pair{copt.Kp, "kp"}, std::pair{copt.Ki, "ki"}, std::pair{copt.Kd, "kd"}})
    if (g < 0) throw Invalid("/torques/controller/" + std::string(name), std::string(name) + " must be >= 0");
  copt.gravity_compensation = c.Bool("gravity_compensation", true);
  if (const Value* mv = c.Get("model")) ReadControllerModel(call, *mv, static_cast<int>(q0.size()), src);
  c.Finish();
  if (ref) src.sampled.emplace(ReadReference(*ref, static_cast<int>(q0.size())));
  else src.reference.emplace(q0, goal, Tf);
}

TorqueSource ReadTorques(Call& call, const Value* tv, const VectorXd& q0) {
  const int n = static_cast<int>(q0.size());
  TorqueSource src;
  if (!tv) return src;
  ObjectReader t(*tv, "/torques");
  int kinds = t.Has("constant") + t.Has("table") + t.Has("controller");
  if (kinds != 1) throw Invalid("/torques", "torques needs exactly one of \"constant\", \"table\", \"controller\"");
  if (const Value* c = t.Get("constant")) {
    VectorXd tau;
    ReadVector(*c, "/torques/constant", "constant", n, tau);
    src.open_loop = ConstantTorque(tau);
  } else if (const Value* tb = t.Get("table")) {
    ObjectReader r(*tb, "/torques/table");
    const Value& times = r.Require("t");
    if (!times.is_array() || times.size < 1) throw Invalid("/torques/table/t", "t must be a non-empty array of times (s)");
    std::vector<double> tt;
    for (std::uint32_t i = 0; i < times.size; ++i) {
      const double ti = ReadNumber(times[i], "/torques/table/t/" + std::to_string(i));
      if (i && ti <= tt.back())
        throw Invalid("/torques/table/t/" + std::to_string(i), "times must be strictly increasing");
      tt.push_back(ti);
    }
    MatrixXd tau;
    ReadMatrix(r.Require("tau"), "/torques/table/tau", static_cast<int>(times.size), n, tau);
    r.Finish();
    src.open_loop = TableTorque(TorqueTable(std::move(tt), std::move(tau)));
  } else {
    ReadTorqueController(call, *t.Get("controller"), q0, src);
  }
  t.Finish();
  return src;
}

// What a run gives beyond the simulation: the controller's reference and error per record.
struct RunResult {
  SimulationResult sim;
  bool controlled = false;
  MatrixXd q_ref, qd_ref, error;
};

// Integrates with the torque source, over the robot's coordinates: a robot with mimic joints
// through core's coupled Simulate / SimulateControl (its independent joints), others directly.
RunResult RunWithTorques(TorqueSource& src, const RobotEntry& robot, const VectorXd& q0, const VectorXd& qd0,
                         const SimulationOptions& opt) {
  const Model& model = robot.robot->model;
  const JointCoupling& coupling = robot.robot->coupling;
  RunResult r;
  if (src.controller) {
    src.control.simulation = opt;
    const SampledJointTrajectory* sampled = src.sampled ? &*src.sampled : nullptr;
    const ReferenceFunction planned = [sampled](double t, Eigen::Ref<VectorXd> q, Eigen::Ref<VectorXd> qd,
                                                Eigen::Ref<VectorXd> qdd) { sampled->Evaluate(t, q, qd, qdd); };
    ControlResult cr =
        sampled ? (coupling.identity()
                       ? SimulateControl(model, ThreadData(robot), q0, qd0, planned, src.control)
                       : SimulateControl(model, coupling, ThreadCoupledData(robot), q0, qd0, planned, src.control))
        : coupling.identity()
            ? SimulateControl(model, ThreadData(robot), q0, qd0, *src.reference, src.control)
            : SimulateControl(model, coupling, ThreadCoupledData(robot), q0, qd0, *src.reference, src.control);
    r.sim = std::move(cr.simulation);
    r.controlled = true;
    r.q_ref = std::move(cr.q_ref);
    r.qd_ref = std::move(cr.qd_ref);
    r.error = std::move(cr.error);
    return r;
  }
  r.sim = coupling.identity()
              ? chaindyn::Simulate(model, ThreadData(robot), q0, qd0, opt, src.open_loop)
              : chaindyn::Simulate(model, coupling, ThreadCoupledData(robot), q0, qd0, opt, src.open_loop);
  return r;
}

// ---------------------------------------------------------------- POST /simulate ----
struct SimulateRequest {
  Query query;
  std::vector<Joint> coordinates;  // the robot's coordinates as joints (CoordinateJoints): limits, names
  VectorXd q0, qd0;
  SimulationOptions options;
  std::string integrator;  // as given: "euler", "semi_implicit_euler" or "rk4"
  std::string joint_limits = "enforce", dynamics = "aba";
  TorqueSource torques;
  RenderRequest render;
  bool async = false;  // run as a job: 202 now, GET /simulations/{id} follows it
};

// "steps" or "duration" (exactly one) into opt.steps, within --max-steps-dof.
void ReadSteps(ObjectReader& top, int n, const Limits& limits, SimulationOptions& opt) {
  const bool has_steps = top.Has("steps"), has_duration = top.Has("duration");
  if (has_steps == has_duration) throw Invalid(has_steps ? "/duration" : "/steps", "give exactly one of \"steps\" and \"duration\"");
  double steps_d;
  std::string steps_ptr = has_steps ? "/steps" : "/duration";
  if (has_steps) {
    steps_d = static_cast<double>(top.Integer("steps", 0, std::int64_t{1} << 40));
  } else {
    const double duration = top.Number("duration");
    if (duration < 0) throw Invalid("/duration", "duration must be >= 0 (s)");
    steps_d = std::round(duration / opt.dt);
  }
  // steps_d may be huge or inf (duration / dt overflows a double): compared and printed as a
  // double, never cast to an integer first (n >= 1: robots without moving joints do not load).
  if (!(steps_d * n <= static_cast<double>(limits.max_steps_dof))) {
    char steps_text[32];
    std::snprintf(steps_text, sizeof steps_text, steps_d < 1e15 ? "%.0f" : "%.3g", steps_d);
    throw LimitExceeded(steps_ptr, std::string("the simulation has ") + steps_text +
                                       " steps x " + std::to_string(n) + " joints, more than the limit of " +
                                       std::to_string(limits.max_steps_dof),
                        "max-steps-dof", static_cast<double>(limits.max_steps_dof));
  }
  if (steps_d > static_cast<double>(INT_MAX))  // only with a --max-steps-dof above 2^31
    throw LimitExceeded(steps_ptr, "a simulation has at most " + std::to_string(INT_MAX) + " steps", "max-steps-dof",
                        static_cast<double>(limits.max_steps_dof));
  opt.steps = static_cast<int>(steps_d);
}

// "joint_limits" (enforce | ignore; q0 within the limits under enforce), "restitution",
// "dynamics" (aba | newton_euler).
void ReadLimitsAndDynamics(ObjectReader& top, SimulateRequest& rq) {
  SimulationOptions& opt = rq.options;
  rq.joint_limits = top.String("joint_limits", std::string("enforce"));
  if (rq.joint_limits != "enforce" && rq.joint_limits != "ignore")
    throw Invalid("/joint_limits", "joint_limits must be \"enforce\" or \"ignore\", not \"" + rq.joint_limits + "\"");
  opt.joint_limits = ParseJointLimitMode(rq.joint_limits);
  opt.restitution = top.Number("restitution", 0.0);
  if (!(opt.restitution >= 0 && opt.restitution <= 1))
    throw Invalid("/restitution", "restitution must be in [0, 1] (0: the stop is inelastic, 1: elastic)");
  rq.dynamics = top.String("dynamics", std::string("aba"));
  if (rq.dynamics != "aba" && rq.dynamics != "newton_euler")
    throw Invalid("/dynamics", "dynamics must be \"aba\" or \"newton_euler\", not \"" + rq.dynamics + "\"");
  opt.dynamics = ParseDynamicsMethod(rq.dynamics);
  if (opt.joint_limits == JointLimitMode::kEnforce) {
    const std::vector<LimitViolation> outside = JointsOutsideLimits(rq.coordinates, rq.q0);
    if (!outside.empty())
      throw Invalid("/q0/" + std::to_string(outside.front().joint),
                    "q0: " + DescribeViolation(rq.coordinates, outside.front()) +
                        " (joint_limits \"enforce\"; \"ignore\" runs the equations without limits)");
  }
}

// The coordinates a simulation steps: the joints, or of a robot with mimic joints its independent
// joints with every joint's limits mapped through the coupling (core CoordinateJoints; 422 if
// they leave no range).
std::vector<Joint> Coordinates(const RobotEntry& robot) {
  try {
    return CoordinateJoints(robot.robot->model, robot.robot->coupling);
  } catch (const chaindyn::InvalidArgument& e) {
    throw ApiError(422, "inconsistent-limits", "inconsistent joint limits",
                   "robot \"" + robot.name + "\": " + e.what(), "/robot");
  }
}

// The body of POST /simulate, checked field by field in the order the problems are reported.
SimulateRequest ReadSimulateRequest(Call& call) {
  const Limits& limits = call.service.limits();
  ObjectReader top(call.Body(), "");
  SimulateRequest rq;
  rq.query = ReadQuery(call, top, true);
  const Query& qr = rq.query;
  rq.coordinates = Coordinates(*qr.robot);
  const int n = static_cast<int>(rq.coordinates.size());
  if (qr.robot->robot->mass_matrix_singular)
    throw ApiError(422, "singular-mass-matrix", "singular mass matrix",
                   "robot \"" + qr.robot->name + "\" has a massless moving body: M(q) is singular, so it cannot "
                   "be simulated (GET /robots/" + qr.robot->name + " shows the warnings)", "/robot");
  rq.qd0 = VectorXd::Zero(n);
  ReadVector(top.Require("q0"), "/q0", "q0", n, rq.q0);
  if (const Value* v = top.Get("qd0")) ReadVector(*v, "/qd0", "qd0", n, rq.qd0);

  SimulationOptions& opt = rq.options;
  opt.loads = qr.loads;
  opt.dt = top.Number("dt");
  if (!(opt.dt > 0)) throw Invalid("/dt", "dt must be > 0 (s)");
  ReadSteps(top, n, limits, opt);
  rq.integrator = top.String("integrator", std::string("euler"));
  if (rq.integrator != "euler" && rq.integrator != "semi_implicit_euler" && rq.integrator != "rk4")
    throw Invalid("/integrator", "integrator must be \"euler\", \"semi_implicit_euler\" or \"rk4\", not \"" +
                                     rq.integrator + "\"");
  opt.integrator = ParseIntegrator(rq.integrator);
  opt.record_every = static_cast<int>(top.Integer("record_every", 1, 1 << 30, 1));
  opt.joint_friction = top.Bool("joint_friction", true);
  ReadLimitsAndDynamics(top, rq);
  rq.torques = ReadTorques(call, top.Get("torques"), rq.q0);
  if (const Value* rv = top.Get("render")) rq.render = ReadRender(*rv, limits, "/render");
  if (rq.render.enabled) CheckVisuals(limits, *qr.robot->robot, "/robot");
  rq.async = top.Bool("async", false);
  top.Finish();

  const double duration = opt.steps * opt.dt;
  const double frames_d = std::max(1.0, std::ceil(duration * rq.render.fps - 1e-9));
  if (rq.render.enabled && frames_d > static_cast<double>(limits.max_frames))
    throw LimitExceeded("/render/fps", "duration x fps = " + std::to_string(static_cast<long long>(frames_d)) +
                                           " frames, more than the limit of " + std::to_string(limits.max_frames),
                        "max-frames", static_cast<double>(limits.max_frames));
  return rq;
}

// Runs the simulation; `check(fraction done)` runs every ~1% of the steps, at most every 1024
// and every 65536 / n^2 (a step costs ~n^2 or more: a long chain's every step or few): it
// throws at the deadline, or returns false to cancel.
RunResult RunSimulation(Service& service, SimulateRequest& rq, const std::function<bool(double)>& check) {
  SimulationOptions& opt = rq.options;
  const int n = std::max<int>(1, static_cast<int>(rq.q0.size()));
  opt.progress_every = std::clamp(opt.steps / 100, 1, std::clamp(65536 / (n * n), 1, 1024));
  const double steps = std::max(1, opt.steps);
  opt.progress = [&check, steps](int done) { return check(done / steps); };
  RunResult res;
  try {
    res = RunWithTorques(rq.torques, *rq.query.robot, rq.q0, rq.qd0, opt);
  } catch (const chaindyn::InvalidArgument& e) {
    std::string a = e.argument();
    if (a == "q") a = "q0";
    else if (a == "qd") a = "qd0";
    throw Invalid("/" + PointerToken(a), e.what());
  }
  service.metrics().simulations.fetch_add(1, std::memory_order_relaxed);
  service.metrics().simulation_steps.fetch_add(static_cast<std::uint64_t>(rq.options.steps),
                                               std::memory_order_relaxed);
  return res;
}

// The warnings of a run: the robot's, how it ended, the energy account, capped events, q0
// outside the limits under ignore.
std::vector<SimWarning> RunWarnings(const SimulateRequest& rq, const SimulationResult& res) {
  std::vector<SimWarning> w;
  for (const auto& text : rq.query.robot->robot->warnings) w.push_back({"robot", text});
  for (const auto& v : res.initial_violations)
    w.push_back({"q0_outside_limits", "q0: " + DescribeViolation(rq.coordinates, v) + " (joint_limits \"ignore\")"});
  if (!res.ok) w.push_back({SimulationStatusName(res.status), res.message});
  const EnergyBalance& e = res.energy_balance;
  if (e.drift()) {
    // What would help this run: a smaller dt always; an integrator of higher order than the one
    // in use (never the one it already uses); inelastic stops when bouncing stops were hit.
    char dt[64];
    std::snprintf(dt, sizeof dt, "a smaller dt (e.g. %g s)", rq.options.dt / 10);
    std::string help = dt;
    if (rq.integrator == "euler") help += ", integrator \"semi_implicit_euler\" or \"rk4\"";
    else if (rq.integrator == "semi_implicit_euler") help += ", integrator \"rk4\"";
    bool hit_stop = false;
    for (const auto& ev : res.events) hit_stop = hit_stop || ev.kind == LimitEventKind::kPosition;
    if (hit_stop && rq.joint_limits == "enforce" && rq.options.restitution > 0) help += ", restitution 0 (inelastic stops)";
    char text[400];
    std::snprintf(text, sizeof text,
                  "the energy account is off by %.6g J (E went from %.6g J to %.6g J; applied work %.6g J, "
                  "losses %.6g J), %.3g%% of the %.6g J of energy that moved: the integration is not accurate "
                  "at dt = %g s with %s; try ",
                  e.mismatch, e.start, e.end, e.work_applied - e.work_tip, e.loss_friction + e.loss_impacts,
                  e.scale > 0 ? 100 * std::abs(e.mismatch) / e.scale : 0.0, e.scale, rq.options.dt, rq.integrator.c_str());
    w.push_back({"energy_drift", text + help});
  }
  if (res.events_dropped > 0)
    w.push_back({"limits_capped", std::to_string(res.events_dropped) + " more limit events are not listed (the first " +
                                      std::to_string(res.events.size()) + " are)"});
  return w;
}

// The result as stored: the request's robot and options, the trajectory, the frames' fps.
StoredSimulation ToStored(const SimulateRequest& rq, RunResult run, const Limits& limits, std::string id) {
  SimulationResult& res = run.sim;
  const Query& qr = rq.query;
  StoredSimulation s;
  s.id = std::move(id);
  s.robot = qr.robot->name;
  s.urdf = qr.robot->robot->urdf;
  s.urdf_path = qr.robot->urdf_path.string();
  for (const auto& j : rq.coordinates) s.joints.push_back(j.name);
  s.dt = rq.options.dt;
  s.steps = rq.options.steps;
  s.record_every = rq.options.record_every;
  s.integrator = rq.integrator;
  s.joint_limits = rq.joint_limits;
  s.restitution = rq.options.restitution;
  s.dynamics = rq.dynamics;
  s.ok = res.ok;
  s.status = SimulationStatusName(res.status);
  s.failed_step = res.failed_step;
  s.message = res.message;
  s.failed_quantity = res.failed_quantity;
  s.advice = res.advice;
  s.events_total = static_cast<int>(res.events.size()) + res.events_dropped;
  s.warnings = RunWarnings(rq, res);
  for (const auto& ev : res.events) s.events.push_back({ev.step, ev.t, ev.joint, LimitEventKindName(ev.kind)});
  s.energy_balance = res.energy_balance;
  s.controlled = run.controlled;
  s.q_ref = std::move(run.q_ref);
  s.qd_ref = std::move(run.qd_ref);
  s.error = std::move(run.error);
  s.t = std::move(res.t);
  s.energy = std::move(res.energy);
  s.q = std::move(res.q);
  s.qd = std::move(res.qd);
  s.qdd = std::move(res.qdd);
  s.tau = std::move(res.tau);
  // Frames: the requested fps, or (for /view and the frame URLs of any simulation) 30 fps,
  // fewer if that would exceed --max-frames.
  const RenderRequest& rr = rq.render;
  const double t0 = s.t.empty() ? 0 : s.t.front(), t_end = s.t.empty() ? 0 : s.t.back();
  s.render = rr.enabled;
  s.fps = rr.enabled ? rr.fps : (t_end > t0 ? std::min(30.0, limits.max_frames / (t_end - t0)) : 30.0);
  s.width = rr.width;
  s.height = rr.height;
  s.camera_json = rr.camera_json;
  s.frame_count = static_cast<int>(std::max(1.0, std::ceil((t_end - t0) * s.fps - 1e-9)));
  return s;
}

// 507 "client-storage-full": the client's own numbers (used, asked, cap) beside the detail.
ApiError ClientShareProblem(const ClientShareFull& e) {
  ApiError full(507, "client-storage-full", "client's share of the result store full", e.what());
  full.limit_name = "max-client-result-bytes";
  full.limit_value = static_cast<double>(e.cap);
  full.share = {e.owner, e.used, e.asked, e.cap};
  return full;
}

// Saves into the result store with its JSON answer (handed back in `answer_text`): 507 when it
// is full (with Retry-After), 503/507 when the disk fails.
void StoreSimulation(Call& call, StoredSimulation& s, std::string* answer_text) {
  s.owner = call.client;
  try {
    call.service.store().Save(s, SimulationJson, answer_text);
  } catch (const ClientShareFull& e) {
    throw ClientShareProblem(e);
  } catch (const StorageFull& e) {
    ApiError full(507, "storage-full", "result store full", e.what());
    full.retry_after_s = e.retry_after_s;
    throw full;
  } catch (const FileError& e) {
    throw StorageError(e.error(), "the result");
  } catch (const std::filesystem::filesystem_error& e) {
    throw StorageError(e.code().value(), "the result");
  }
}

// "async": true: the run as a job on the store's worker pool; 202 with its URL (429 when
// the queue is full). The job has no compute deadline (its size is bounded by --max-steps-dof).
void SubmitSimulation(Call& call, SimulateRequest rq) {
  JobInfo info;
  info.id = RandomHex(16);
  info.robot = rq.query.robot->name;
  info.steps = rq.options.steps;
  info.owner = call.client;
  const std::string id = info.id, url = "/simulations/" + id;
  Service& service = call.service;
  // A client at its share is told now; one that fills it while the job runs gets a failed job.
  try {
    service.store().CheckShare(call.client, 1);
  } catch (const ClientShareFull& e) {
    throw ClientShareProblem(e);
  }
  auto shared = std::make_shared<SimulateRequest>(std::move(rq));
  bool client_full = false;
  const bool queued = service.store().jobs().Submit(
      info,
      [&service, shared, id, owner = call.client](JobControl& control) {
        RunResult res = RunSimulation(service, *shared, [&](double done) {
          control.progress = std::clamp(done, 0.0, 1.0);
          return !control.cancelled;
        });
        if (res.sim.status == SimulationStatus::kCancelled) throw JobCancelled();
        control.progress = 1.0;
        StoredSimulation s = ToStored(*shared, std::move(res), service.limits(), id);
        s.owner = owner;
        service.store().Save(s, SimulationJson);
        if (control.cancelled) service.store().Delete(id);  // DELETE while it was being saved
      },
      &client_full);
  if (!queued) {
    const JobOptions& jo = service.store().jobs().options();
    ApiError busy(429, "too-many-jobs", "too many simulation jobs",
                  client_full ? "client " + call.client + " has " + std::to_string(jo.max_client_queued) +
                                    " jobs waiting, its share of the queue (--max-client-queued-jobs): retry later"
                              : std::to_string(jo.max_jobs) + " jobs are running and " + std::to_string(jo.max_queued) +
                                    " are waiting (--max-jobs, --max-queued-jobs): retry later");
    if (client_full) {
      busy.limit_name = "max-client-queued-jobs";
      busy.limit_value = static_cast<double>(jo.max_client_queued);
    }
    busy.retry_after_s = 1;
    throw busy;
  }
  Writer w = call.MakeWriter();
  w.BeginObject();
  w.Member("id", id);
  w.Member("url", url);
  w.Member("status", std::string("queued"));
  w.End();
  call.res.set_header("Location", url);
  call.Reply(w, 202);
}

}  // namespace

void Simulate(Call& call) {
  SimulateRequest rq = ReadSimulateRequest(call);
  if (rq.async) return SubmitSimulation(call, std::move(rq));
  call.CheckResponseSize(
      SimulationNumbers(rq.options.steps / rq.options.record_every + 1, rq.q0.size(), rq.torques.controller), "",
      "the answer (\"async\": true stores the run; GET /simulations/{id}?fields= then reads some of its arrays)");
  const auto deadline = [&call](double) {
    call.CheckDeadline();
    return true;
  };
  StoredSimulation s = ToStored(rq, RunSimulation(call.service, rq, deadline), call.service.limits(), RandomHex(16));
  std::string answer;
  StoreSimulation(call, s, call.out == Format::kJson ? &answer : nullptr);
  call.res.set_header("Location", "/simulations/" + s.id);
  if (!answer.empty()) return call.ReplyText(std::move(answer), "application/json");  // the stored answer's bytes
  Writer w = call.MakeWriter(SimulationReserve(s));
  WriteSimulation(w, s);
  call.Reply(w);
}

}  // namespace chaindyn::api::endpoints::simulation
