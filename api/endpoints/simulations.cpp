// chaindyn/api/endpoints/simulations.cpp — POST /simulate and the stored results:
// GET /simulations/{id}, its frames (drawn on first request, cached in the store), its plot
// and its viewer page.
//
// POST /simulate: ReadSimulateRequest (the body, to a SimulateRequest) -> RunSimulation (core
// Simulate / SimulateControl) -> ToStored + StoreSimulation (the ResultStore) -> WriteSimulation
// (200 with a Location header). The torque source is one piece: TorqueSource, ReadTorques,
// RunWithTorques.
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>

#include <fcntl.h>
#include <unistd.h>

#include "api/atomic_file.hpp"
#include "api/gzip.hpp"
#include "api/endpoints/families.hpp"
#include "api/endpoints/picture.hpp"
#include "api/http.hpp"
#include "api/openapi.hpp"
#include "api/plot_svg.hpp"
#include "api/query.hpp"
#include "api/single_flight.hpp"
#include "api/store.hpp"
#include "core/control.hpp"
#include "core/simulate.hpp"
#include "core/torque_source.hpp"
#include "core/trajectory.hpp"
#include "render/frames.hpp"
#include "render/mesh_cache.hpp"
#include "render/viewer_page.hpp"

namespace chaindyn::api::endpoints {

namespace {

using namespace openapi;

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

// The arrays of a result, as ?fields= names them.
const std::vector<std::string>& ArrayFields() {
  static const std::vector<std::string> names = {"t", "q", "qd", "qdd", "tau", "energy", "q_ref", "qd_ref", "error"};
  return names;
}
bool ControllerField(const std::string& name) { return name == "q_ref" || name == "qd_ref" || name == "error"; }

void WriteArray(Writer& w, const StoredSimulation& s, const std::string& name) {
  w.Key(name);
  if (name == "t") w.Numbers(s.t.data(), s.t.size());
  else if (name == "energy") w.Numbers(s.energy.data(), s.energy.size());
  else if (name == "q") w.Rows(s.q);
  else if (name == "qd") w.Rows(s.qd);
  else if (name == "qdd") w.Rows(s.qdd);
  else if (name == "tau") w.Rows(s.tau);
  else if (!s.controlled) w.Null();  // q_ref, qd_ref, error: controller runs only
  else if (name == "q_ref") w.Rows(s.q_ref);
  else if (name == "qd_ref") w.Rows(s.qd_ref);
  else w.Rows(s.error);
}

void WriteRunReport(Writer& w, const StoredSimulation& s) {
  w.Key("warnings");
  w.BeginArray(s.warnings.size());
  for (const auto& x : s.warnings) {
    w.BeginObject();
    w.Member("kind", x.kind);
    w.Member("detail", x.detail);
    w.End();
  }
  w.End();
  w.Key("events");
  w.BeginArray(s.events.size());
  for (const auto& e : s.events) {
    w.BeginObject();
    w.MemberInt("step", e.step);
    w.Member("t", e.t);
    const auto j = static_cast<std::size_t>(e.joint);
    w.Member("joint", j < s.joints.size() ? s.joints[j] : std::to_string(e.joint));
    w.Member("kind", e.kind);
    w.End();
  }
  w.End();
  const EnergyBalance& b = s.energy_balance;
  w.Key("energy_balance");
  w.BeginObject();
  for (auto [k, v] : {std::pair{"start", b.start}, {"end", b.end}, {"work_applied", b.work_applied},
                      {"work_tip", b.work_tip}, {"loss_friction", b.loss_friction}, {"loss_impacts", b.loss_impacts},
                      {"mismatch", b.mismatch}, {"scale", b.scale}})
    w.Member(k, v);
  w.End();
}

// GET /simulations/{id}?fields=t,q: id, url, status and only the arrays named.
void WriteFields(Writer& w, const StoredSimulation& s, const std::vector<std::string>& fields) {
  w.BeginObject();
  w.Member("id", s.id);
  w.Member("url", "/simulations/" + s.id);
  w.Member("status", std::string("done"));
  for (const auto& f : fields) WriteArray(w, s, f);
  w.End();
}

void WriteSimulation(Writer& w, const StoredSimulation& s) {
  const std::string base = "/simulations/" + s.id;
  w.BeginObject();
  w.Member("id", s.id);
  w.Member("url", base);
  w.Member("status", std::string("done"));
  w.Member("robot", s.robot);
  w.Key("joints");
  w.BeginArray(s.joints.size());
  for (const auto& j : s.joints) w.String(j);
  w.End();
  w.Member("integrator", s.integrator);
  w.Member("dynamics", s.dynamics);
  w.Member("joint_limits", s.joint_limits);
  w.Member("restitution", s.restitution);
  w.Member("dt", s.dt);
  w.MemberInt("steps", s.steps);
  w.MemberInt("record_every", s.record_every);
  w.Member("created_at", Rfc3339(s.created));
  // Until then the result, its frames and its plot can be fetched; afterwards 410, then 404.
  w.Key("expires_at");
  if (s.expires != 0) w.String(Rfc3339(s.expires));
  else w.Null();
  w.MemberBool("ok", s.ok);
  if (!s.ok) {
    w.MemberInt("failed_step", s.failed_step);
    w.Member("message", s.message);
  }
  WriteRunReport(w, s);
  for (const auto& name : ArrayFields())
    if (s.controlled || !ControllerField(name)) WriteArray(w, s, name);
  w.Member("plot_url", base + "/plot.svg");
  w.Member("view_url", base + "/view");
  // Frames are listed when rendering was requested (any simulation's frames can be fetched).
  const int listed = s.render ? s.frame_count : 0;
  w.Key("frames");
  w.BeginArray(static_cast<std::size_t>(listed));
  for (int k = 0; k < listed; ++k) w.String(base + "/frames/" + std::to_string(k) + ".png");
  w.End();
  if (s.render) {
    w.Key("render");
    w.BeginObject();
    w.Member("fps", s.fps);
    w.MemberInt("width", s.width);
    w.MemberInt("height", s.height);
    w.End();
  }
  w.End();
}

// The whole JSON answer of a result, as stored with it (answer.json.gz) and sent by POST /simulate.
std::string SimulationJson(const StoredSimulation& s);

SimulationPtr LoadSimulation(Call& call) {
  const std::string& id = call.params.at(0);
  ResultStore::Found found;
  std::int64_t expired_at = 0;
  SimulationPtr s = call.service.store().Load(id, &found, &expired_at);
  if (found == ResultStore::Found::kExpired)
    throw ApiError(410, "expired", "simulation expired",
                   "simulation " + id + " expired at " + Rfc3339(expired_at) + " (results are kept --result-ttl " +
                       std::to_string(call.service.store().options().ttl_s) + " s after they are made)");
  // Another key's result is answered as an unknown one (Service::MaySee).
  if (!s || !call.service.MaySee(call.client, s->owner))
    throw NotFound("no simulation " + id + " (ids come from POST /simulate; results are deleted after they expire)");
  return s;
}

// The robot a stored simulation ran on: the live one if its URDF is unchanged, else the
// stored URDF text (so frames can be drawn after the robot was deleted or replaced).
RobotPtr SimulationRobot(Service& service, const StoredSimulation& s) {
  if (RobotPtr r = service.robots().Find(s.robot))
    if (r->robot->urdf == s.urdf) return r;
  try {
    const std::filesystem::path base = s.urdf_path.empty() ? std::filesystem::path() :
                                                             std::filesystem::path(s.urdf_path).parent_path();
    return service.robots().Inline(s.urdf, base);
  } catch (const std::exception& e) {
    throw ApiError(410, "robot-gone", "robot no longer loadable",
                   "the robot of simulation " + s.id + " cannot be loaded any more: " + e.what());
  }
}

// Frames are drawn at the requested fps, or (no render requested) at up to 30 fps.
render::RenderOptions FrameOptions(const StoredSimulation& s) {
  render::RenderOptions o;
  o.width = s.width;
  o.height = s.height;
  if (!s.camera_json.empty()) {
    const auto c = nlohmann::json::parse(s.camera_json);
    render::Camera cam;
    auto v3 = [&](const char* k, Vector3d& out) {
      if (c.contains(k)) out = Vector3d(c[k][0].get<double>(), c[k][1].get<double>(), c[k][2].get<double>());
    };
    v3("position", cam.position);
    v3("target", cam.target);
    v3("up", cam.up);
    if (c.contains("fov_deg")) cam.fov_deg = c["fov_deg"].get<double>();
    o.camera = cam;
  }
  return o;
}

render::FrameSampler Sampler(const StoredSimulation& s) {
  render::FrameLimits fl;
  fl.max_frames = std::max(1, s.frame_count);
  fl.max_fps = std::max(fl.max_fps, s.fps);
  return render::FrameSampler(s.t, s.q, s.fps, render::Sampling::kInterpolate, fl);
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

void ReadTorqueController(Call& call, const Value& cv, const VectorXd& q0, TorqueSource& src) {
  src.controller = true;
  ControlOptions& copt = src.control;
  ObjectReader c(cv, "/torques/controller");
  const std::string kind = c.String("kind", std::string("computed_torque"));
  if (kind != "computed_torque" && kind != "pd" && kind != "pid")
    throw Invalid("/torques/controller/kind", "kind must be \"computed_torque\", \"pd\" or \"pid\"");
  copt.controller = ParseControllerKind(kind);
  VectorXd goal;
  ReadVector(c.Require("goal"), "/torques/controller/goal", "goal", static_cast<int>(q0.size()), goal);
  const double Tf = c.Number("duration", 1.0);
  if (!(Tf > 0)) throw Invalid("/torques/controller/duration", "duration must be > 0 (s)");
  copt.Kp = c.Number("kp", copt.Kp);
  copt.Ki = c.Number("ki", 0.0);
  copt.Kd = c.Number("kd", copt.Kd);
  for (auto [g, name] : {std::pair{copt.Kp, "kp"}, std::pair{copt.Ki, "ki"}, std::pair{copt.Kd, "kd"}})
    if (g < 0) throw Invalid("/torques/controller/" + std::string(name), std::string(name) + " must be >= 0");
  copt.gravity_compensation = c.Bool("gravity_compensation", true);
  if (const Value* mv = c.Get("model")) ReadControllerModel(call, *mv, static_cast<int>(q0.size()), src);
  c.Finish();
  src.reference.emplace(q0, goal, Tf);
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
    ControlResult cr = coupling.identity()
                           ? SimulateControl(model, ThreadData(robot), q0, qd0, *src.reference, src.control)
                           : SimulateControl(model, coupling, ThreadCoupledData(robot), q0, qd0, *src.reference,
                                             src.control);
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
    char text[400];
    std::snprintf(text, sizeof text,
                  "the energy account is off by %.6g J (E went from %.6g J to %.6g J; applied work %.6g J, "
                  "losses %.6g J), %.3g%% of the %.6g J of energy that moved: the integration is not accurate "
                  "at dt = %g s with %s; use a smaller dt or integrator \"rk4\"",
                  e.mismatch, e.start, e.end, e.work_applied - e.work_tip, e.loss_friction + e.loss_impacts,
                  e.scale > 0 ? 100 * std::abs(e.mismatch) / e.scale : 0.0, e.scale, rq.options.dt, rq.integrator.c_str());
    w.push_back({"energy_drift", text});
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

// Room for the answer: the fixed part plus ~22 bytes per number of t and the four n-column tables.
std::size_t SimulationReserve(const StoredSimulation& s) {
  return 64 * 1024 + s.t.size() * (4 * static_cast<std::size_t>(s.q.cols()) + 2) * 22;
}

std::string SimulationJson(const StoredSimulation& s) {
  Writer w(Format::kJson, SimulationReserve(s));
  WriteSimulation(w, s);
  return w.Take();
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
  const bool queued = service.store().jobs().Submit(info, [&service, shared, id, owner = call.client](JobControl& control) {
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
  }, &client_full);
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

// The numbers of a simulation's answer: per record t, energy and q, qd, qdd, tau (and q_ref,
// qd_ref, error of a controller run), n each.
double SimulationNumbers(double records, Eigen::Index n, bool controlled) {
  return records * (2 + (controlled ? 7.0 : 4.0) * static_cast<double>(n));
}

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

// --------------------------------------------------------- GET /simulations/{id}... ----
// ?fields=t,q: the array names, each once, in the order given.
std::vector<std::string> ReadFields(const std::string& text) {
  std::vector<std::string> out;
  for (std::size_t start = 0; start <= text.size();) {
    const std::size_t end = std::min(text.find(',', start), text.size());
    const std::string f = text.substr(start, end - start);
    const auto& known = ArrayFields();
    if (std::find(known.begin(), known.end(), f) == known.end())
      throw Invalid("", "?fields= lists arrays of the result (t, q, qd, qdd, tau, energy; q_ref, qd_ref, error of "
                        "controller runs), comma-separated; \"" + f +
                            "\" is none of them");
    if (std::find(out.begin(), out.end(), f) == out.end()) out.push_back(f);
    start = end + 1;
  }
  return out;
}

void WriteJob(Writer& w, const JobInfo& j) {
  w.BeginObject();
  w.Member("id", j.id);
  w.Member("url", "/simulations/" + j.id);
  w.Member("robot", j.robot);
  w.Member("status", j.status);
  w.Member("progress", j.progress);
  w.MemberInt("steps", j.steps);
  w.Member("created_at", Rfc3339(j.created));
  w.Key("expires_at");
  if (j.expires != 0) w.String(Rfc3339(j.expires));
  else w.Null();
  if (!j.reason.empty()) w.Member("reason", j.reason);
  w.End();
}

// true if the request accepts the gzip coding (Accept-Encoding: gzip, x-gzip or *, q > 0).
bool AcceptsGzip(const httplib::Request& req) {
  const std::string ae = req.get_header_value("Accept-Encoding");
  for (std::size_t start = 0; start < ae.size();) {
    const std::size_t end = std::min(ae.find(',', start), ae.size());
    std::string item = ae.substr(start, end - start);
    start = end + 1;
    double q = 1;
    if (const auto qp = item.find("q="); qp != std::string::npos) q = std::atof(item.c_str() + qp + 2);
    std::string coding = item.substr(0, item.find(';'));
    coding.erase(0, coding.find_first_not_of(" \t"));
    coding.erase(coding.find_last_not_of(" \t") + 1);
    for (char& c : coding) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if ((coding == "gzip" || coding == "x-gzip" || coding == "*") && q > 0) return true;
  }
  return false;
}

// The stored answer file, read from an open descriptor: a DELETE or an expiry sweep removing the
// folder meanwhile does not cut an answer that has begun.
struct AnswerFile {
  int fd = -1;
  ~AnswerFile() {
    if (fd >= 0) ::close(fd);
  }
  // Up to `room` bytes at `offset`; 0 at the end or on an error.
  std::size_t Read(std::uint64_t offset, char* out, std::size_t room) const {
    const ssize_t n = ::pread(fd, out, room, static_cast<off_t>(offset));
    return n > 0 ? static_cast<std::size_t>(n) : 0;
  }
};

// A client that accepts gzip gets answer.json.gz as it is stored; any other the JSON inflated
// on the way, 64 KB at a time.
struct InflatingAnswer {
  std::shared_ptr<AnswerFile> file;
  GunzipStream gunzip;
  std::vector<char> in = std::vector<char>(64 * 1024), out = std::vector<char>(64 * 1024);
  std::string_view pending;  // read from the file, not yet inflated
  std::uint64_t read = 0;    // bytes of the file read so far
};
bool InflateSome(InflatingAnswer& a, httplib::DataSink& sink) {
  std::size_t produced = 0;
  while (produced == 0 && !a.gunzip.done()) {
    if (a.pending.empty()) {
      const std::size_t n = a.file->Read(a.read, a.in.data(), a.in.size());
      if (n == 0) return false;  // the file ended before the gzip member did
      a.read += n;
      a.pending = std::string_view(a.in.data(), n);
    }
    produced = a.gunzip.Inflate(a.pending, a.out.data(), a.out.size());
  }
  return produced > 0 && sink.write(a.out.data(), produced);
}

// GET /simulations/{id} as it was stored: answer.json.gz streamed from disk (no decoding, no
// re-serialisation, no copy of the result in memory). false: none stored (the caller writes it).
bool StreamStoredAnswer(Call& call, const std::string& id) {
  const std::optional<StoredAnswer> stored = call.service.store().Answer(id);
  if (!stored || !call.service.MaySee(call.client, stored->owner)) return false;  // LoadSimulation answers
  auto file = std::make_shared<AnswerFile>();
  file->fd = ::open(stored->gzip_file.c_str(), O_RDONLY | O_CLOEXEC);
  if (file->fd < 0) return false;  // deleted meanwhile: the usual path answers 404 or 410
  const bool gzip = AcceptsGzip(call.req);
  const std::uint64_t size = gzip ? stored->gzip_bytes : stored->bytes;
  const std::uint64_t cap = call.service.limits().max_response_bytes;
  if (size > cap) {
    ApiError e(413, "response-too-large", "response too large",
               "the whole result (?fields=t,q asks for some of its arrays) is " + std::to_string(size) + " bytes" +
                   (gzip ? " gzip'd" : "") + ", more than --max-response-bytes " + std::to_string(cap));
    e.limit_name = "max-response-bytes";
    e.limit_value = static_cast<double>(cap);
    throw e;
  }
  call.res.status = 200;
  call.res.set_header("Vary", "Accept-Encoding");
  if (gzip) {
    call.res.set_header("Content-Encoding", "gzip");
    call.res.set_content_provider(size, "application/json",
                                  [file](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
                                    char buf[64 * 1024];
                                    const std::size_t n = file->Read(offset, buf, std::min(length, sizeof buf));
                                    return n > 0 && sink.write(buf, n);
                                  });
    return true;
  }
  auto a = std::make_shared<InflatingAnswer>();
  a->file = std::move(file);
  call.res.set_content_provider(size, "application/json", [a](std::size_t, std::size_t, httplib::DataSink& sink) {
    try {
      return InflateSome(*a, sink);
    } catch (const GzipError&) {
      return false;  // a damaged file: the connection closes short of Content-Length
    }
  });
  return true;
}

// A job first (its record is removed only after its result is saved), then the result.
void GetSimulation(Call& call) {
  const std::string& id = call.params.at(0);
  const std::vector<std::string> fields =
      call.req.has_param("fields") ? ReadFields(call.req.get_param_value("fields")) : std::vector<std::string>{};
  if (ResultStore::ValidId(id))
    if (std::optional<JobInfo> job = call.service.store().jobs().Find(id); job && call.service.MaySee(call.client, job->owner)) {
      Writer w = call.MakeWriter();
      WriteJob(w, *job);
      return call.Reply(w);
    }
  if (fields.empty() && call.out == Format::kJson && StreamStoredAnswer(call, id)) return;
  SimulationPtr s = LoadSimulation(call);
  if (fields.empty())
    call.CheckResponseSize(SimulationNumbers(double(s->t.size()), s->q.cols(), s->controlled), "",
                           "the whole result (?fields=t,q asks for some of its arrays)");
  Writer w = call.MakeWriter(SimulationReserve(*s));
  if (call.req.has_param("fields")) WriteFields(w, *s, fields);
  else WriteSimulation(w, *s);
  call.Reply(w);
}

// GET /simulations?limit=&after=: results and jobs, newest first.
void ListSimulations(Call& call) {
  long long limit = 100;
  if (call.req.has_param("limit")) {
    const std::string v = call.req.get_param_value("limit");
    if (v.empty() || v.size() > 4 || v.find_first_not_of("0123456789") != std::string::npos ||
        (limit = std::stoll(v)) < 1 || limit > 1000)
      throw Invalid("", "?limit= is an integer in 1..1000 (default 100), not \"" + v + "\"");
  }
  std::vector<ResultStore::Listed> all = call.service.store().List();
  std::erase_if(all, [&](const ResultStore::Listed& l) { return !call.service.MaySee(call.client, l.owner); });
  std::size_t start = 0;
  if (call.req.has_param("after")) {
    const std::string after = call.req.get_param_value("after");
    auto it = std::find_if(all.begin(), all.end(), [&](const auto& l) { return l.id == after; });
    if (it == all.end())
      throw Invalid("", "?after= names the id of the last simulation of the previous page; " + after +
                            " is not listed (deleted or expired since)");
    start = static_cast<std::size_t>(it - all.begin()) + 1;
  }
  const std::size_t end = std::min(all.size(), start + static_cast<std::size_t>(limit));
  Writer w = call.MakeWriter(256 * (end - start) + 128);
  w.BeginObject();
  w.Key("simulations");
  w.BeginArray(end - start);
  for (std::size_t i = start; i < end; ++i) {
    const auto& l = all[i];
    WriteJob(w, JobInfo{l.id, l.robot, l.status, "", l.progress, l.steps, l.created, l.expires, l.created_ns, l.owner});
  }
  w.End();
  w.Key("next");
  if (end < all.size()) w.String("/simulations?limit=" + std::to_string(limit) + "&after=" + all[end - 1].id);
  else w.Null();
  w.End();
  call.Reply(w);
}

// DELETE /simulations/{id}: cancels the job and deletes the result; 204, then 404.
void DeleteSimulation(Call& call) {
  const std::string& id = call.params.at(0);
  const ApiError unknown = NotFound("no simulation " + id + " (GET /simulations lists them)");
  // Another key's job or result is unknown to this one (Service::MaySee): neither is touched.
  if (ResultStore::ValidId(id)) {
    if (const std::optional<JobInfo> j = call.service.store().jobs().Find(id); j && !call.service.MaySee(call.client, j->owner))
      throw unknown;
    if (const SimulationPtr s = call.service.store().Load(id); s && !call.service.MaySee(call.client, s->owner))
      throw unknown;
  }
  const bool job = ResultStore::ValidId(id) && call.service.store().jobs().Remove(id);
  const bool result = call.service.store().Delete(id);
  if (!job && !result) throw unknown;
  call.res.status = 204;
}

// The camera and grid box of every frame of a simulation: fixed by a sweep over the whole
// trajectory (render::TrajectoryFraming), made once per simulation and kept here, not once per
// frame request (the sweep is one scene per frame: O(frames) work for every frame fetched).
// Bounded: past kMaxEntries it starts again empty. Ids are never reused, so an entry is never
// stale; a deleted simulation's entry just waits for the next clear.
class FramingCache {
 public:
  // `options` with the simulation's camera and grid box (the rest, e.g. the request's deadline,
  // stays the caller's).
  render::RenderOptions Framed(const std::string& id, const urdf::Robot& robot, const render::RobotMeshes& meshes,
                               const render::FrameSampler& frames, render::RenderOptions options) {
    {
      std::lock_guard lock(mutex_);
      if (auto it = framing_.find(id); it != framing_.end()) {
        options.camera = it->second.camera;
        options.frame_bounds = it->second.bounds;
        return options;
      }
    }
    options = render::TrajectoryFraming(robot, meshes, frames, options);
    std::lock_guard lock(mutex_);
    if (framing_.size() >= kMaxEntries) framing_.clear();
    framing_.emplace(id, Framing{*options.camera, *options.frame_bounds});
    return options;
  }

 private:
  struct Framing {
    render::Camera camera;
    render::AlignedBox3d bounds;
  };
  static constexpr std::size_t kMaxEntries = 4096;
  std::mutex mutex_;
  std::map<std::string, Framing> framing_;
};

// Never destroyed (as the two below): a frame drawn ahead by a background thread of a Service
// that is itself a static (the fuzz harness's) may still run while static destructors do.
FramingCache& Framings() {
  static FramingCache* cache = new FramingCache;
  return *cache;
}

// A frame drawn, and whether the store kept it (frames are drawn ahead only while it does).
struct DrawnFrame {
  std::string png;
  bool cached = false;
};

// Frames being drawn: a second request for a frame in progress waits for that one.
SingleFlight<DrawnFrame>& FrameFlights() {
  static SingleFlight<DrawnFrame>* flights = new SingleFlight<DrawnFrame>;
  return *flights;
}

// Simulation frames being drawn now, for requests and ahead of them. A request's frame is drawn
// at once; a frame drawn ahead waits until fewer than `cores` are being drawn, so read-ahead
// fills idle cores the moment they free and never competes with what clients wait for.
class DrawSlots {
 public:
  void Enter() {
    std::lock_guard lock(mutex_);
    ++active_;
  }
  // Enters once fewer than `cores` frames are being drawn; false if that takes beyond `until`.
  bool EnterBelow(int cores, std::chrono::steady_clock::time_point until) {
    std::unique_lock lock(mutex_);
    if (!freed_.wait_until(lock, until, [&] { return active_ < cores; })) return false;
    ++active_;
    return true;
  }
  void Leave() {
    {
      std::lock_guard lock(mutex_);
      --active_;
    }
    freed_.notify_one();
  }

 private:
  std::mutex mutex_;
  std::condition_variable freed_;
  int active_ = 0;
};

DrawSlots& Slots() {
  static DrawSlots* slots = new DrawSlots;  // never destroyed, as FrameFlights
  return *slots;
}

// Holds a slot of Slots() for its scope (entered by the caller).
struct SlotHeld {
  ~SlotHeld() { Slots().Leave(); }
};

// Draws frame k of simulation s (within `deadline`) and caches it in the store. Takes a slot of
// Slots() while it draws, unless the caller holds one for it (`take_slot` false).
DrawnFrame DrawFrame(Service& service, const StoredSimulation& s, int k,
                     std::chrono::steady_clock::time_point deadline, bool take_slot = true) {
  RobotPtr robot = SimulationRobot(service, s);
  CheckVisuals(service.limits(), *robot->robot, "");
  const render::RobotMeshes meshes = render::LoadRobotMeshes(*robot->robot, render::DefaultMeshCache(), false);
  const render::FrameSampler sampler = Sampler(s);
  render::RenderOptions options = FrameOptions(s);
  options.max_triangles = service.limits().max_triangles;
  options.deadline = deadline;
  options = Framings().Framed(s.id, *robot->robot, meshes, sampler, options);
  DrawnFrame frame;
  {
    std::optional<SlotHeld> own;
    if (take_slot) {
      Slots().Enter();
      own.emplace();
    }
    frame.png = render::RenderFramePng(*robot->robot, meshes, sampler, k, options);
  }
  service.metrics().frames_rendered.fetch_add(1, std::memory_order_relaxed);
  try {
    frame.cached = service.store().WriteFrame(s.id, k, frame.png);
  } catch (const std::exception&) {
    // The cache is an optimisation: a full disk still serves the frame.
  }
  return frame;
}

std::string FrameKey(const StoredSimulation& s, int k) { return s.id + "/" + std::to_string(k); }

// Speculative: a frame that finds the cores busy this long is not worth its wait (and a
// stopping server joins the pool's threads within it).
constexpr std::chrono::milliseconds kSlotWait{500};

// Frames first..last (at most the last frame) queued for the background threads. Each waits
// (up to kSlotWait) until fewer frames than cores are being drawn, then is drawn unless it is
// cached or being drawn by then; a request for it meanwhile joins the draw (FrameFlights).
// Called when the store keeps frames: the asked frame came from its cache, or was just kept
// (a frame drawn ahead and not kept would be drawn again).
void ReadAhead(Service& service, const SimulationPtr& s, int first, int last) {
  BackgroundPool& pool = service.background();
  const int cores = static_cast<int>(pool.threads());
  for (int j = first; j <= std::min(last, s->frame_count - 1); ++j)
    pool.Post(FrameKey(*s, j), [&service, s, j, cores] {
      if (!Slots().EnterBelow(cores, std::chrono::steady_clock::now() + kSlotWait)) return;
      const SlotHeld slot;
      std::string png;
      if (service.store().ReadFrame(s->id, j, png)) return;
      const auto deadline = std::chrono::steady_clock::now() +
                            std::chrono::microseconds(static_cast<long long>(service.limits().compute_timeout_s * 1e6));
      FrameFlights().TryDo(FrameKey(*s, j), [&] { return DrawFrame(service, *s, j, deadline, false); });
    });
}

void GetFrame(Call& call) {
  SimulationPtr s = LoadSimulation(call);
  const std::string& ks = call.params.at(1);
  int k = -1;
  if (ks.empty() || ks.size() > 9 || ks.find_first_not_of("0123456789") != std::string::npos ||
      (k = std::stoi(ks)) >= s->frame_count)
    throw NotFound("simulation " + s->id + " has frames 0.." + std::to_string(s->frame_count - 1) + ", not " + ks);
  // A viewer asks for the frames in order, one at a time: without read-ahead a core idles while
  // each frame travels to the client and its next request comes back. So frames k+1..k+N
  // (--frame-readahead) are drawn in the background: all of them after a cold frame, the one
  // frame entering the window after a cached one.
  const int n = call.service.limits().frame_readahead;
  std::string png;
  if (call.service.store().ReadFrame(s->id, k, png)) {
    if (n > 0) ReadAhead(call.service, s, k + n, k + n);
  } else {
    DrawnFrame frame = FrameFlights().Do(FrameKey(*s, k), [&] { return DrawFrame(call.service, *s, k, call.deadline); });
    png = std::move(frame.png);
    if (n > 0 && frame.cached) ReadAhead(call.service, s, k + 1, k + n);
  }
  call.res.set_header("Cache-Control", "public, max-age=31536000, immutable");
  call.ReplyText(std::move(png), "image/png");
}

// Which joints are prismatic (their q in m, tau in N), from the robot the result ran on; all
// revolute if it cannot be loaded any more.
std::vector<bool> PrismaticJoints(Call& call, const StoredSimulation& s) {
  std::vector<bool> prismatic(static_cast<std::size_t>(s.q.cols()), false);
  try {
    const urdf::Robot& r = *SimulationRobot(call.service, s)->robot;
    // the columns are the coordinates: the independent joints (all joints of a result stored
    // with the full tree's columns)
    const bool full = prismatic.size() == r.model.joints.size();
    const std::vector<int>& independent = r.coupling.independent_joints();
    for (std::size_t j = 0; j < prismatic.size(); ++j) {
      const std::size_t k = full ? j : j < independent.size() ? static_cast<std::size_t>(independent[j]) : SIZE_MAX;
      if (k < r.model.joints.size()) prismatic[j] = r.model.joints[k].type == JointType::kPrismatic;
    }
  } catch (const std::exception&) {
  }
  return prismatic;
}

// Column j of a records x n matrix as a series in joint j's colour.
PlotSeries Column(const MatrixXd& m, Eigen::Index j, const std::string& label, bool dashed = false) {
  PlotSeries ser{label, std::vector<double>(static_cast<std::size_t>(m.rows())), static_cast<int>(j), dashed};
  for (Eigen::Index r = 0; r < m.rows(); ++r) ser.y[static_cast<std::size_t>(r)] = m(r, j);
  return ser;
}

// The panels of plot.svg: for revolute and prismatic joints apart (rad | m, N m | N) the
// positions (with the reference dashed), the tracking error and the torques; then the energy.
std::vector<PlotPanel> PlotPanels(const StoredSimulation& s, const std::vector<bool>& prismatic) {
  std::vector<PlotPanel> q_panels, e_panels, tau_panels;
  for (bool lin : {false, true}) {
    PlotPanel pq{lin ? "joint positions q (m)" : "joint angles q (rad)", {}, {}};
    PlotPanel pe{lin ? "tracking error q_ref - q (m)" : "tracking error q_ref - q (rad)", {}, {}};
    PlotPanel pt{lin ? "joint forces tau (N)" : "joint torques tau (N m)", {}, {}};
    for (Eigen::Index j = 0; j < s.q.cols(); ++j) {
      if (prismatic[static_cast<std::size_t>(j)] != lin) continue;
      const std::string label = static_cast<std::size_t>(j) < s.joints.size() ? s.joints[static_cast<std::size_t>(j)]
                                                                               : "joint " + std::to_string(j);
      pq.series.push_back(Column(s.q, j, label));
      if (s.controlled) {
        pq.series.push_back(Column(s.q_ref, j, "reference q_ref", true));
        pe.series.push_back(Column(s.error, j, label));
      }
      pt.series.push_back(Column(s.tau, j, label));
      for (const auto& ev : s.events)
        if (ev.joint == j && ev.kind != "velocity_limit")
          (ev.kind == "position_limit" ? pq : pt).markers.push_back({ev.t, ev.kind + ": " + label});
    }
    if (pq.series.empty()) continue;
    q_panels.push_back(std::move(pq));
    if (s.controlled) e_panels.push_back(std::move(pe));
    tau_panels.push_back(std::move(pt));
  }
  std::vector<PlotPanel> panels = std::move(q_panels);
  for (auto* group : {&e_panels, &tau_panels})
    for (auto& p : *group) panels.push_back(std::move(p));
  panels.push_back({"total energy (J)", {{"kinetic + potential", s.energy}}, {}});
  return panels;
}

void GetPlot(Call& call) {
  SimulationPtr s = LoadSimulation(call);
  std::string title = "simulation " + s->id.substr(0, 8) + " of " + s->robot + " (" + s->integrator + ", dt " +
                      std::to_string(s->dt) + " s, joint limits " + s->joint_limits + ")";
  if (!s->ok) title += ", stopped at step " + std::to_string(s->failed_step);
  call.res.set_header("Cache-Control", "public, max-age=31536000, immutable");
  call.ReplyText(PlotSvg(title, s->t, PlotPanels(*s, PrismaticJoints(call, *s))), "image/svg+xml");
}

void GetView(Call& call) {
  SimulationPtr s = LoadSimulation(call);
  render::ViewerPageOptions o;
  o.title = "chaindyn: " + s->robot + " simulation " + s->id.substr(0, 8);
  o.frame_urls = render::SimulationFrameUrls(s->frame_count);
  o.fps = s->fps;
  o.t0 = s->t.empty() ? 0 : s->t.front();
  o.plot_url = render::kSimulationPlotUrl;
  o.width = s->width;
  o.height = s->height;
  // The URLs are relative to the page's own route /simulations/{id}/view: "frames/k.png".
  call.ReplyText(render::ViewerPage(o), "text/html; charset=utf-8");
}

json SimulateOperation(const Limits& l) {
  json sim = LoadFields();
  sim["q0"] = JointVector("joint positions (rad | m)");
  sim["qd0"] = Vec("initial joint velocities; default 0");
  sim["dt"] = {{"type", "number"}, {"exclusiveMinimum", 0}, {"description", "time step (s)"}};
  sim["steps"] = {{"type", "integer"},
                  {"minimum", 0},
                  {"description", "steps (or give duration); steps * dof <= " + std::to_string(l.max_steps_dof)}};
  sim["duration"] = {{"type", "number"}, {"minimum", 0}, {"description", "seconds (or give steps)"}};
  sim["integrator"] = {{"enum", {"euler", "semi_implicit_euler", "rk4"}}, {"default", "euler"}};
  sim["record_every"] = {{"type", "integer"}, {"minimum", 1}, {"default", 1}};
  sim["joint_friction"] = {{"type", "boolean"}, {"default", true}};
  sim["torques"] = Ref("Torques");
  sim["render"] = Ref("RenderRequest");
  sim["async"] = {{"type", "boolean"},
                  {"default", false},
                  {"description", "run as a job: 202 with Location /simulations/{id}, follow it with GET"}};
  return {{"requestBody", JsonRequestBody(Obj(sim, {"robot", "q0", "dt"}))},
          {"responses",
           {{"200", JsonOk(Ref("Simulation"))},
            {"202", {{"description", "queued as a job"},
                     {"content", {{"application/json", {{"schema", Ref("SimulationJob")}}}}}}}}}};
}

json QueryParameter(const char* name, const char* description, json schema) {
  return {{"name", name}, {"in", "query"}, {"required", false}, {"description", description}, {"schema", schema}};
}

json ListOperation(const Limits&) {
  return {{"parameters",
           {QueryParameter("limit", "page size", {{"type", "integer"}, {"minimum", 1}, {"maximum", 1000}, {"default", 100}}),
            QueryParameter("after", "id of the last entry of the previous page", {{"type", "string"}})}},
          {"responses", {{"200", JsonOk(Ref("SimulationList"))}}}};
}

json GetOperation(const Limits&) {
  return {{"parameters",
           {QueryParameter("fields", "comma-separated arrays to return only (t, q, qd, qdd, tau, energy)",
                           {{"type", "string"}})}},
          {"responses", {{"200", JsonOk({{"oneOf", {Ref("Simulation"), Ref("SimulationJob")}}})}}}};
}

const std::vector<Route>& SimulationRoutes() {
  static const std::vector<Route> routes = {
      {"POST", "/simulate", Simulate, "integrate the forward dynamics in time",
       "curl BASE/simulate -H 'Content-Type: application/json' -d "
       "'{\"robot\":\"ur5\",\"q0\":[0,0,0,0,0,0],\"qd0\":[0,0,0,0,0,0],\"dt\":0.001,\"duration\":1,"
       "\"integrator\":\"rk4\",\"render\":{\"fps\":30}}'",
       SimulateOperation},
      {"GET", "/simulations", ListSimulations, "stored results and jobs, newest first",
       "curl 'BASE/simulations?limit=20'", ListOperation},
      {"GET", "/simulations/{id}", GetSimulation, "a stored simulation result, or the state of its job",
       "curl 'BASE/simulations/ID?fields=t,q'", GetOperation},
      {"DELETE", "/simulations/{id}", DeleteSimulation, "cancel a simulation job or delete a result",
       "curl -X DELETE BASE/simulations/ID",
       [](const Limits&) -> json { return {{"responses", {{"204", {{"description", "deleted"}}}}}}; }},
      {"GET", "/simulations/{id}/frames/{k}.png", GetFrame, "frame k of a simulation (PNG)",
       "curl BASE/simulations/ID/frames/0.png -o frame0.png",
       [](const Limits&) -> json { return {{"responses", {{"200", MediaOk("PNG image", "image/png")}}}}; }},
      {"GET", "/simulations/{id}/plot.svg", GetPlot, "joint angles, torques and energy against time",
       "curl BASE/simulations/ID/plot.svg -o plot.svg",
       [](const Limits&) -> json { return {{"responses", {{"200", MediaOk("SVG", "image/svg+xml")}}}}; }},
      {"GET", "/simulations/{id}/view", GetView, "an HTML page playing the frames beside the plot",
       "open BASE/simulations/ID/view in a browser",
       [](const Limits&) -> json { return {{"responses", {{"200", MediaOk("HTML", "text/html")}}}}; }},
  };
  return routes;
}

json TorquesSchema() {
  const json tau = JointVector("joint torques/forces (N m | N)");
  const json table = Obj({{"t", Vec("times (s), increasing")}, {"tau", Rows("torques at those times")}}, {"t", "tau"});
  const json controller = Obj({{"kind", {{"enum", {"computed_torque", "pd", "pid"}}}},
                               {"goal", JointVector("joint positions (rad | m)")},
                               {"duration", {{"type", "number"}, {"default", 1}}},
                               {"kp", {{"type", "number"}}},
                               {"ki", {{"type", "number"}}},
                               {"kd", {{"type", "number"}}},
                               {"gravity_compensation", {{"type", "boolean"}}}},
                              {"goal"});
  return {{"oneOf", {Obj({{"constant", tau}}, {"constant"}), Obj({{"table", table}}, {"table"}),
                     Obj({{"controller", controller}}, {"controller"})}}};
}

json SimulationSchema() {
  return {{"type", "object"},
          {"properties",
           {{"id", {{"type", "string"}}},
            {"created_at", {{"type", "string"}, {"format", "date-time"}}},
            {"expires_at",
             {{"type", {"string", "null"}},
              {"format", "date-time"},
              {"description", "fetchable until then (410 after); null: kept forever (--result-ttl 0)"}}},
            {"t", Vec("s")},
            {"q", Rows("q[k]: state after k recorded steps; q[0] = q0")},
            {"qd", Rows("")},
            {"qdd", Rows("")},
            {"tau", Rows("")},
            {"energy", Vec("J")},
            {"ok", {{"type", "boolean"}}},
            {"failed_step", {{"type", "integer"}}},
            {"frames", {{"type", "array"}, {"items", {{"type", "string"}}}}},
            {"warnings", {{"type", "array"}, {"items", {{"type", "string"}}}}}}}};
}

void SimulationSchemas(json& schemas, const Limits&) {
  schemas["Torques"] = TorquesSchema();
  schemas["RenderRequest"] = Obj({{"fps", {{"type", "number"}, {"default", 30}}},
                                  {"width", {{"type", "integer"}, {"default", 640}}},
                                  {"height", {{"type", "integer"}, {"default", 480}}},
                                  {"camera", Ref("Camera")}});
  schemas["Simulation"] = SimulationSchema();
  const json job = Obj({{"id", {{"type", "string"}}},
                        {"url", {{"type", "string"}}},
                        {"robot", {{"type", "string"}}},
                        {"status", {{"enum", {"queued", "running", "done", "failed", "cancelled"}}}},
                        {"progress", {{"type", "number"}, {"minimum", 0}, {"maximum", 1}}},
                        {"steps", {{"type", "integer"}}},
                        {"created_at", {{"type", "string"}, {"format", "date-time"}}},
                        {"expires_at", {{"type", {"string", "null"}}, {"format", "date-time"}}},
                        {"reason", {{"type", "string"}, {"description", "failed / cancelled: why"}}}},
                       {"id", "url", "status"});
  schemas["SimulationJob"] = job;
  schemas["SimulationList"] = Obj({{"simulations", {{"type", "array"}, {"items", job}}},
                                   {"next", {{"type", {"string", "null"}}, {"description", "URL of the next page"}}}},
                                  {"simulations", "next"});
}

}  // namespace

const EndpointFamily kSimulations = {"simulations", SimulationRoutes, SimulationSchemas};

}  // namespace chaindyn::api::endpoints
