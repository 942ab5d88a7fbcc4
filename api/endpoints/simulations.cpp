// chaindyn/api/endpoints/simulations.cpp — POST /simulate and the stored results:
// GET /simulations/{id}, its frames (drawn on first request, cached in the store), its plot
// and its viewer page.
//
// POST /simulate: ReadSimulateRequest (the body, to a SimulateRequest) -> RunSimulation (core
// Simulate / SimulateControl) -> ToStored + StoreSimulation (the ResultStore) -> WriteSimulation
// (200 with a Location header). The torque source is one piece: TorqueSource, ReadTorques,
// RunWithTorques.
#include <climits>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "api/atomic_file.hpp"
#include "api/endpoints/families.hpp"
#include "api/endpoints/picture.hpp"
#include "api/http.hpp"
#include "api/openapi.hpp"
#include "api/plot_svg.hpp"
#include "api/query.hpp"
#include "api/store.hpp"
#include "core/control.hpp"
#include "core/simulate.hpp"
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
  if (!(rr.fps > 0) || rr.fps > 240) throw Invalid(r.Pointer("fps"), "fps must be in (0, 240]");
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

// Piecewise-linear torque table: tau(t) interpolated between rows, held outside.
struct TorqueTable {
  std::vector<double> t;
  MatrixXd tau;  // rows x n
  void Eval(double time, VectorXd& out) const {
    const auto rows = static_cast<Eigen::Index>(t.size());
    if (time <= t.front()) {
      out = tau.row(0).transpose();
      return;
    }
    if (time >= t.back()) {
      out = tau.row(rows - 1).transpose();
      return;
    }
    const auto it = std::upper_bound(t.begin(), t.end(), time);
    const auto j = static_cast<Eigen::Index>(it - t.begin()) - 1;
    const double a = (time - t[static_cast<std::size_t>(j)]) / (t[static_cast<std::size_t>(j) + 1] - t[static_cast<std::size_t>(j)]);
    out = ((1 - a) * tau.row(j) + a * tau.row(j + 1)).transpose();
  }
};

void WriteSimulation(Writer& w, const StoredSimulation& s) {
  const std::string base = "/simulations/" + s.id;
  w.BeginObject();
  w.Member("id", s.id);
  w.Member("url", base);
  w.Member("robot", s.robot);
  w.Key("joints");
  w.BeginArray(s.joints.size());
  for (const auto& j : s.joints) w.String(j);
  w.End();
  w.Member("integrator", s.integrator);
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
  w.Key("warnings");
  w.BeginArray(s.warnings.size());
  for (const auto& x : s.warnings) w.String(x);
  w.End();
  w.Key("t");
  w.Numbers(s.t.data(), s.t.size());
  for (auto [name, m] : {std::pair{"q", &s.q}, std::pair{"qd", &s.qd}, std::pair{"qdd", &s.qdd},
                         std::pair{"tau", &s.tau}}) {
    w.Key(name);
    w.Rows(*m);
  }
  w.Key("energy");
  w.Numbers(s.energy.data(), s.energy.size());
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

SimulationPtr LoadSimulation(Call& call) {
  const std::string& id = call.params.at(0);
  ResultStore::Found found;
  std::int64_t expired_at = 0;
  SimulationPtr s = call.service.store().Load(id, &found, &expired_at);
  if (found == ResultStore::Found::kExpired)
    throw ApiError(410, "expired", "simulation expired",
                   "simulation " + id + " expired at " + Rfc3339(expired_at) + " (results are kept --result-ttl " +
                       std::to_string(call.service.store().options().ttl_s) + " s after they are made)");
  if (!s) throw NotFound("no simulation " + id + " (ids come from POST /simulate; results are deleted after they expire)");
  return s;
}

// The robot a stored simulation ran on: the live one if its URDF is unchanged, else the
// stored URDF text (so frames can be drawn after the robot was deleted or replaced).
RobotPtr SimulationRobot(Call& call, const StoredSimulation& s) {
  if (RobotPtr r = call.service.robots().Find(s.robot))
    if (r->robot->urdf == s.urdf) return r;
  try {
    const std::filesystem::path base = s.urdf_path.empty() ? std::filesystem::path() :
                                                             std::filesystem::path(s.urdf_path).parent_path();
    return call.service.robots().Inline(s.urdf, base);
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
// (absent: zero torques).
struct TorqueSource {
  enum Mode { kConstant, kTable, kController } mode = kConstant;
  VectorXd constant;
  TorqueTable table;
  ControlOptions control;
  std::optional<QuinticJointTrajectory> reference;  // the controller's goal trajectory from q0
};

TorqueSource ReadTorqueController(const Value& cv, const VectorXd& q0) {
  TorqueSource src;
  src.mode = TorqueSource::kController;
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
  c.Finish();
  src.reference.emplace(q0, goal, Tf);
  return src;
}

TorqueSource ReadTorques(const Value* tv, const VectorXd& q0) {
  const int n = static_cast<int>(q0.size());
  TorqueSource src;
  src.constant = VectorXd::Zero(n);
  if (!tv) return src;
  ObjectReader t(*tv, "/torques");
  int kinds = t.Has("constant") + t.Has("table") + t.Has("controller");
  if (kinds != 1) throw Invalid("/torques", "torques needs exactly one of \"constant\", \"table\", \"controller\"");
  if (const Value* c = t.Get("constant")) {
    ReadVector(*c, "/torques/constant", "constant", n, src.constant);
  } else if (const Value* tb = t.Get("table")) {
    src.mode = TorqueSource::kTable;
    ObjectReader r(*tb, "/torques/table");
    const Value& times = r.Require("t");
    if (!times.is_array() || times.size < 1) throw Invalid("/torques/table/t", "t must be a non-empty array of times (s)");
    for (std::uint32_t i = 0; i < times.size; ++i) {
      const double ti = ReadNumber(times[i], "/torques/table/t/" + std::to_string(i));
      if (i && ti <= src.table.t.back())
        throw Invalid("/torques/table/t/" + std::to_string(i), "times must be strictly increasing");
      src.table.t.push_back(ti);
    }
    ReadMatrix(r.Require("tau"), "/torques/table/tau", static_cast<int>(times.size), n, src.table.tau);
    r.Finish();
  } else {
    src = ReadTorqueController(*t.Get("controller"), q0);
  }
  t.Finish();
  return src;
}

// Integrates with the torque source; `check` runs at every torque evaluation.
SimulationResult RunWithTorques(TorqueSource& src, const Model& model, Data& data, const VectorXd& q0,
                                const VectorXd& qd0, const SimulationOptions& opt, const std::function<void()>& check) {
  if (src.mode == TorqueSource::kController) {
    src.control.simulation = opt;
    ControlResult cr = SimulateControl(
        model, data, q0, qd0,
        [&](double t, Eigen::Ref<VectorXd> qd_, Eigen::Ref<VectorXd> qdd_, Eigen::Ref<VectorXd> qddd_) {
          check();
          src.reference->Evaluate(t, qd_, qdd_, qddd_);
        },
        src.control);
    return std::move(cr.simulation);
  }
  TorqueFunction fn = [&](double t, const VectorXd&, const VectorXd&, VectorXd& tau) {
    check();
    if (src.mode == TorqueSource::kTable) src.table.Eval(t, tau);
    else tau = src.constant;
  };
  return chaindyn::Simulate(model, data, q0, qd0, opt, fn);
}

// ---------------------------------------------------------------- POST /simulate ----
struct SimulateRequest {
  Query query;
  VectorXd q0, qd0;
  SimulationOptions options;
  std::string integrator;  // as given: "euler", "semi_implicit_euler" or "rk4"
  TorqueSource torques;
  RenderRequest render;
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

// The body of POST /simulate, checked field by field in the order the problems are reported.
SimulateRequest ReadSimulateRequest(Call& call) {
  const Limits& limits = call.service.limits();
  ObjectReader top(call.Body(), "");
  SimulateRequest rq;
  rq.query = ReadQuery(call, top, true);
  const Query& qr = rq.query;
  const int n = qr.model->dof();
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
  rq.torques = ReadTorques(top.Get("torques"), rq.q0);
  if (const Value* rv = top.Get("render")) rq.render = ReadRender(*rv, limits, "/render");
  if (rq.render.enabled) CheckVisuals(limits, *qr.robot->robot, "/robot");
  top.Finish();

  const double duration = opt.steps * opt.dt;
  const double frames_d = std::max(1.0, std::ceil(duration * rq.render.fps - 1e-9));
  if (rq.render.enabled && frames_d > static_cast<double>(limits.max_frames))
    throw LimitExceeded("/render/fps", "duration x fps = " + std::to_string(static_cast<long long>(frames_d)) +
                                           " frames, more than the limit of " + std::to_string(limits.max_frames),
                        "max-frames", static_cast<double>(limits.max_frames));
  return rq;
}

// Runs the simulation, with the compute deadline checked every 1024 torque evaluations.
SimulationResult RunSimulation(Call& call, SimulateRequest& rq) {
  Data& data = ThreadData(*rq.query.robot);
  std::uint64_t calls = 0;
  const std::function<void()> check = [&]() {
    if ((++calls & 1023) == 0) call.CheckDeadline();
  };
  SimulationResult res;
  try {
    res = RunWithTorques(rq.torques, *rq.query.model, data, rq.q0, rq.qd0, rq.options, check);
  } catch (const chaindyn::InvalidArgument& e) {
    std::string a = e.argument();
    if (a == "q") a = "q0";
    else if (a == "qd") a = "qd0";
    throw Invalid("/" + PointerToken(a), e.what());
  }
  call.service.metrics().simulations.fetch_add(1, std::memory_order_relaxed);
  call.service.metrics().simulation_steps.fetch_add(static_cast<std::uint64_t>(rq.options.steps),
                                                    std::memory_order_relaxed);
  return res;
}

// The result as stored: the request's robot and options, the trajectory, the frames' fps.
StoredSimulation ToStored(const SimulateRequest& rq, SimulationResult res, const Limits& limits) {
  const Query& qr = rq.query;
  StoredSimulation s;
  s.id = RandomHex(16);
  s.robot = qr.robot->name;
  s.urdf = qr.robot->robot->urdf;
  s.urdf_path = qr.robot->urdf_path.string();
  for (const auto& j : qr.model->joints) s.joints.push_back(j.name);
  s.dt = rq.options.dt;
  s.steps = rq.options.steps;
  s.record_every = rq.options.record_every;
  s.integrator = rq.integrator;
  s.ok = res.ok;
  s.failed_step = res.failed_step;
  s.message = res.message;
  s.warnings = qr.robot->robot->warnings;
  if (!res.ok) s.warnings.push_back("stopped at step " + std::to_string(res.failed_step) + ": " + res.message);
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

// Saves into the result store: 507 when it is full (with Retry-After), 503/507 when the disk fails.
void StoreSimulation(Call& call, StoredSimulation& s) {
  try {
    call.service.store().Save(s);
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

void Simulate(Call& call) {
  SimulateRequest rq = ReadSimulateRequest(call);
  StoredSimulation s = ToStored(rq, RunSimulation(call, rq), call.service.limits());
  StoreSimulation(call, s);
  Writer w = call.MakeWriter(SimulationReserve(s));
  WriteSimulation(w, s);
  call.res.set_header("Location", "/simulations/" + s.id);
  call.Reply(w);
}

// --------------------------------------------------------- GET /simulations/{id}... ----
void GetSimulation(Call& call) {
  SimulationPtr s = LoadSimulation(call);
  Writer w = call.MakeWriter(SimulationReserve(*s));
  WriteSimulation(w, *s);
  call.Reply(w);
}

void GetFrame(Call& call) {
  SimulationPtr s = LoadSimulation(call);
  const std::string& ks = call.params.at(1);
  int k = -1;
  if (ks.empty() || ks.size() > 9 || ks.find_first_not_of("0123456789") != std::string::npos ||
      (k = std::stoi(ks)) >= s->frame_count)
    throw NotFound("simulation " + s->id + " has frames 0.." + std::to_string(s->frame_count - 1) + ", not " + ks);
  std::string png;
  if (!call.service.store().ReadFrame(s->id, k, png)) {
    RobotPtr robot = SimulationRobot(call, *s);
    CheckVisuals(call.service.limits(), *robot->robot, "");
    const render::RobotMeshes meshes = render::LoadRobotMeshes(*robot->robot, render::DefaultMeshCache(), false);
    png = render::RenderFramePng(*robot->robot, meshes, Sampler(*s), k, FrameOptions(*s));
    call.service.metrics().frames_rendered.fetch_add(1, std::memory_order_relaxed);
    try {
      call.service.store().WriteFrame(s->id, k, png);
    } catch (const std::exception&) {
      // The cache is an optimisation: a full disk still serves the frame.
    }
  }
  call.res.set_header("Cache-Control", "public, max-age=31536000, immutable");
  call.ReplyText(std::move(png), "image/png");
}

void GetPlot(Call& call) {
  SimulationPtr s = LoadSimulation(call);
  const auto n = s->q.cols();
  PlotPanel pq{"joint positions q (rad | m)", {}}, pt{"joint torques tau (N m | N)", {}}, pe{"total energy (J)", {}};
  for (Eigen::Index j = 0; j < n; ++j) {
    const std::string label = static_cast<std::size_t>(j) < s->joints.size() ? s->joints[static_cast<std::size_t>(j)]
                                                                             : "joint " + std::to_string(j);
    PlotSeries a{label, std::vector<double>(static_cast<std::size_t>(s->q.rows()))};
    PlotSeries b{label, std::vector<double>(static_cast<std::size_t>(s->q.rows()))};
    for (Eigen::Index r = 0; r < s->q.rows(); ++r) {
      a.y[static_cast<std::size_t>(r)] = s->q(r, j);
      b.y[static_cast<std::size_t>(r)] = s->tau(r, j);
    }
    pq.series.push_back(std::move(a));
    pt.series.push_back(std::move(b));
  }
  pe.series.push_back({"kinetic + potential", s->energy});
  std::string title = "simulation " + s->id.substr(0, 8) + " of " + s->robot + " (" + s->integrator + ", dt " +
                      std::to_string(s->dt) + " s)";
  if (!s->ok) title += ", stopped at step " + std::to_string(s->failed_step);
  call.res.set_header("Cache-Control", "public, max-age=31536000, immutable");
  call.ReplyText(PlotSvg(title, s->t, {pq, pt, pe}), "image/svg+xml");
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
  return {{"requestBody", JsonRequestBody(Obj(sim, {"robot", "q0", "dt"}))},
          {"responses", {{"200", JsonOk(Ref("Simulation"))}}}};
}

const std::vector<Route>& SimulationRoutes() {
  static const std::vector<Route> routes = {
      {"POST", "/simulate", Simulate, "integrate the forward dynamics in time",
       "curl BASE/simulate -H 'Content-Type: application/json' -d "
       "'{\"robot\":\"ur5\",\"q0\":[0,0,0,0,0,0],\"qd0\":[0,0,0,0,0,0],\"dt\":0.001,\"duration\":1,"
       "\"integrator\":\"rk4\",\"render\":{\"fps\":30}}'",
       SimulateOperation},
      {"GET", "/simulations/{id}", GetSimulation, "a stored simulation result", "curl BASE/simulations/ID",
       [](const Limits&) -> json { return {{"responses", {{"200", JsonOk(Ref("Simulation"))}}}}; }},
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
}

}  // namespace

const EndpointFamily kSimulations = {"simulations", SimulationRoutes, SimulationSchemas};

}  // namespace chaindyn::api::endpoints
