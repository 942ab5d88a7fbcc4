// chaindyn/api/endpoints/results.cpp — the stored results: GET /simulations (results and jobs,
// newest first), GET /simulations/{id} (a job's state, the whole answer or ?fields= of it) and
// DELETE /simulations/{id}.
//
// The whole answer of a result is written once, when it is stored (answer.json.gz), and a GET
// streams that file from disk as it is (a client accepting gzip) or inflated on the way.
#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <string_view>

#include <fcntl.h>
#include <unistd.h>

#include "api/endpoints/simulations.hpp"
#include "api/http/http.hpp"
#include "api/http/service.hpp"
#include "api/storage/store.hpp"
#include "api/wire/gzip.hpp"
#include "api/wire/problem.hpp"

namespace chaindyn::api::endpoints::simulation {

namespace {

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

// "done", or "failed" for a run that stopped early (ok false).
std::string RunStatus(const StoredSimulation& s) { return s.ok ? "done" : "failed"; }

// ok, reason (null, or how the run stopped: diverged | singular_mass_matrix |
// non_finite_torque | cancelled), and for a divergence what blew up and the advice.
void WriteOutcome(Writer& w, const StoredSimulation& s) {
  w.MemberBool("ok", s.ok);
  w.Key("reason");
  if (s.ok) w.Null();
  else w.String(s.status);
  if (!s.ok) {
    w.MemberInt("failed_step", s.failed_step);
    w.Member("message", s.message);
    if (!s.failed_quantity.empty()) w.Member("failed_quantity", s.failed_quantity);
    if (!s.advice.empty()) w.Member("advice", s.advice);
  }
}

void WriteWarnings(Writer& w, const StoredSimulation& s) {
  w.Key("warnings");
  w.BeginArray(s.warnings.size());
  for (const auto& x : s.warnings) {
    w.BeginObject();
    w.Member("kind", x.kind);
    w.Member("detail", x.detail);
    w.End();
  }
  w.End();
}

void WriteEvents(Writer& w, const StoredSimulation& s) {
  w.MemberInt("events_total", s.events_total);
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
}

void WriteRunReport(Writer& w, const StoredSimulation& s) {
  WriteWarnings(w, s);
  WriteEvents(w, s);
  const EnergyBalance& b = s.energy_balance;
  w.Key("energy_balance");
  w.BeginObject();
  for (auto [k, v] : {std::pair{"start", b.start}, {"end", b.end}, {"work_applied", b.work_applied},
                      {"work_tip", b.work_tip}, {"loss_friction", b.loss_friction}, {"loss_impacts", b.loss_impacts},
                      {"mismatch", b.mismatch}, {"scale", b.scale}})
    w.Member(k, v);
  w.End();
}

// GET /simulations/{id}?fields=t,q: id, url, status, how the run went (ok, reason, warnings,
// events_total) and only the arrays named; "events" may be named too.
void WriteFields(Writer& w, const StoredSimulation& s, const std::vector<std::string>& fields) {
  w.BeginObject();
  w.Member("id", s.id);
  w.Member("url", "/simulations/" + s.id);
  w.Member("status", RunStatus(s));
  WriteOutcome(w, s);
  WriteWarnings(w, s);
  const bool events = std::find(fields.begin(), fields.end(), "events") != fields.end();
  if (events) WriteEvents(w, s);
  else w.MemberInt("events_total", s.events_total);
  for (const auto& f : fields)
    if (f != "events") WriteArray(w, s, f);
  w.End();
}

}  // namespace

void WriteSimulation(Writer& w, const StoredSimulation& s) {
  const std::string base = "/simulations/" + s.id;
  w.BeginObject();
  w.Member("id", s.id);
  w.Member("url", base);
  w.Member("status", RunStatus(s));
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
  WriteOutcome(w, s);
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

std::size_t SimulationReserve(const StoredSimulation& s) {
  return 64 * 1024 + s.t.size() * (4 * static_cast<std::size_t>(s.q.cols()) + 2) * 22;
}

std::string SimulationJson(const StoredSimulation& s) {
  Writer w(Format::kJson, SimulationReserve(s));
  WriteSimulation(w, s);
  return w.Take();
}

double SimulationNumbers(double records, Eigen::Index n, bool controlled) {
  return records * (2 + (controlled ? 7.0 : 4.0) * static_cast<double>(n));
}

namespace {

// --------------------------------------------------------- GET /simulations/{id}... ----
// ?fields=t,q: the array names, each once, in the order given.
std::vector<std::string> ReadFields(const std::string& text) {
  std::vector<std::string> out;
  for (std::size_t start = 0; start <= text.size();) {
    const std::size_t end = std::min(text.find(',', start), text.size());
    const std::string f = text.substr(start, end - start);
    const auto& known = ArrayFields();
    if (f != "events" && std::find(known.begin(), known.end(), f) == known.end())
      throw Invalid("", "?fields= lists arrays of the result (t, q, qd, qdd, tau, energy; q_ref, qd_ref, error of "
                        "controller runs) or events, comma-separated (id, url, status, ok, reason, warnings and "
                        "events_total are always there); \"" + f + "\" is none of them");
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

}  // namespace

// A job first (its record is removed only after its result is saved), then the result.
void GetSimulation(Call& call) {
  const std::string& id = call.params.at(0);
  const std::vector<std::string> fields =
      call.req.has_param("fields") ? ReadFields(call.req.get_param_value("fields")) : std::vector<std::string>{};
  if (ResultStore::ValidId(id))
    if (std::optional<JobInfo> job = call.service.store().jobs().Find(id);
        job && call.service.MaySee(call.client, job->owner)) {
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
    WriteJob(w, JobInfo{l.id, l.robot, l.status, l.reason, l.progress, l.steps, l.created, l.expires, l.created_ns, l.owner});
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
    if (const std::optional<JobInfo> j = call.service.store().jobs().Find(id);
        j && !call.service.MaySee(call.client, j->owner))
      throw unknown;
    if (const SimulationPtr s = call.service.store().Load(id); s && !call.service.MaySee(call.client, s->owner))
      throw unknown;
  }
  const bool job = ResultStore::ValidId(id) && call.service.store().jobs().Remove(id);
  const bool result = call.service.store().Delete(id);
  if (!job && !result) throw unknown;
  call.res.status = 204;
}

}  // namespace chaindyn::api::endpoints::simulation
