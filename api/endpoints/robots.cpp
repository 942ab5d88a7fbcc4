// chaindyn/api/endpoints/robots.cpp — listing, describing, uploading and deleting robots.
#include <set>

#include "api/endpoints/families.hpp"
#include "api/http/http.hpp"
#include "api/endpoints/openapi.hpp"
#include "api/wire/query.hpp"

namespace chaindyn::api::endpoints {

namespace {

using namespace openapi;

json Finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json Summary(const RobotEntry& e) {
  const Model& m = e.robot->model;
  return {{"name", e.name},
          {"dof", e.robot->coupling.dof()},
          {"source", RobotSourceName(e.source)},
          {"mass", m.TotalMass()},
          {"tip_frame", m.tip_frame >= 0 ? m.frames[static_cast<std::size_t>(m.tip_frame)].name : ""},
          {"url", "/robots/" + e.name}};
}

json JointDescription(const Model& m, int i, int index) {
  const Joint& j = m.joints[static_cast<std::size_t>(i)];
  const int p = m.parent[static_cast<std::size_t>(i)];
  return {{"name", j.name},
          {"index", index},
          {"type", JointTypeName(j.type)},
          {"parent", p < 0 ? m.base_name : m.body_names[static_cast<std::size_t>(p)]},
          {"child", m.body_names[static_cast<std::size_t>(i)]},
          {"screw_axis", std::vector<double>(j.A.data(), j.A.data() + 6)},
          {"limits",
           {{"lower", Finite(j.limits.lower)},
            {"upper", Finite(j.limits.upper)},
            {"velocity", Finite(j.limits.velocity)},
            {"effort", Finite(j.limits.effort)}}},
          {"damping", j.damping},
          {"friction", j.friction}};
}

json WarningsJson(const std::vector<urdf::Warning>& warnings) {
  json out = json::array();
  for (const auto& w : warnings) out.push_back({{"link", w.link}, {"kind", w.kind}, {"detail", w.detail}});
  return out;
}

json Describe(const RobotEntry& e) {
  const urdf::Robot& r = *e.robot;
  const Model& m = r.model;
  // `joints` are the robot's coordinates: the independent joints, in the coupling's order.
  json joints = json::array();
  for (std::size_t a = 0; a < r.joints.size(); ++a)
    for (int i = 0; i < m.dof(); ++i)
      if (m.joints[static_cast<std::size_t>(i)].name == r.joints[a])
        joints.push_back(JointDescription(m, i, static_cast<int>(a)));
  json mimic = json::array();
  for (const auto& mj : r.mimic)
    mimic.push_back({{"name", mj.name}, {"joint", mj.joint}, {"multiplier", mj.multiplier}, {"offset", mj.offset}});
  json links = json::array({m.base_name});
  for (const auto& b : m.body_names) links.push_back(b);
  json frames = json::array();
  for (const auto& f : m.frames)
    frames.push_back({{"name", f.name}, {"body", f.body < 0 ? m.base_name : m.body_names[static_cast<std::size_t>(f.body)]}});
  json meshes = json::array();
  for (const auto& p : r.meshes) meshes.push_back(p.filename().string());
  json d = Summary(e);
  d["base"] = m.base_name;
  d["joints"] = joints;
  d["mimic"] = mimic;
  d["links"] = links;
  d["frames"] = frames;
  d["gravity"] = {m.gravity.x(), m.gravity.y(), m.gravity.z()};
  d["meshes"] = meshes;
  d["visuals"] = r.visuals.size();
  d["warnings"] = WarningsJson(r.load_warnings);
  d["mass_matrix_singular"] = r.mass_matrix_singular;
  return d;
}

RobotPtr Named(Call& call) {
  RobotPtr r = call.service.robots().Find(call.params.at(0));
  if (!r) throw NotFound("no robot called \"" + call.params[0] + "\" (GET /robots lists them)");
  return r;
}

void ListRobots(Call& call) {
  json list = json::array();
  for (const RobotPtr& r : call.service.robots().List()) list.push_back(Summary(*r));
  Writer w = call.MakeWriter();
  w.Json({{"robots", list}});
  call.Reply(w);
}

void GetRobot(Call& call) {
  Writer w = call.MakeWriter(4096);
  w.Json(Describe(*Named(call)));
  call.Reply(w);
}

void GetRobotUrdf(Call& call) { call.ReplyText(Named(call)->robot->urdf, "application/xml"); }

bool IsArchive(const std::string& content_type) {
  const std::string ct = content_type.substr(0, content_type.find(';'));
  return ct == "application/gzip" || ct == "application/x-gzip" || ct == "application/zip" ||
         ct == "application/x-tar" || ct == "application/x-compressed-tar";
}

bool StrictParam(const httplib::Request& req) {
  const std::string strict = req.has_param("strict") ? req.get_param_value("strict") : "false";
  if (strict != "true" && strict != "false") throw Invalid("", "?strict= is true or false");
  return strict == "true";
}

void Created(Call& call, const RobotPtr& r) {
  call.service.metrics().robots_uploaded.fetch_add(1);
  call.res.set_header("Location", "/robots/" + r->name);
  Writer w = call.MakeWriter(4096);
  w.Json(Describe(*r));
  call.Reply(w, 201);
}

// A whole package: ?urdf= names the URDF inside the archive (api/storage/archive.hpp for the checks).
void UploadArchive(Call& call, const std::string& name) {
  const httplib::Request& req = call.req;
  if (!req.has_param("urdf"))
    throw Invalid("", "an archive upload names its URDF with ?urdf=path/inside/archive.urdf");
  const Limits& l = call.service.limits();
  // The ratio counts against the body as sent (req.body: gzip'd if it came so), not inflated.
  const ArchiveLimits limits{l.max_archive_bytes, l.max_archive_entry_bytes, l.max_archive_files, l.max_archive_ratio,
                             req.body.size()};
  std::vector<ArchiveFile> entries = ReadArchive(call.RawBody(), limits);
  RobotPtr r;
  try {
    r = call.service.robots().UploadArchive(name, req.get_param_value("urdf"), std::move(entries), StrictParam(req),
                                            call.client);
  } catch (const urdf::UrdfError& e) {
    throw Invalid("", std::string("invalid URDF: ") + e.what());
  }
  Created(call, r);
}

void UploadRobot(Call& call) {
  const httplib::Request& req = call.req;
  if (!req.has_param("name")) throw Invalid("", "the robot's name is the query parameter ?name=NAME");
  const std::string name = req.get_param_value("name");
  std::string urdf_text;
  std::vector<UploadFile> files;
  if (req.is_multipart_form_data()) {
    bool have = false;
    std::vector<std::string> fields;
    for (const auto& [field, f] : req.files) {
      if (field == "urdf") {
        if (have) throw Invalid("", "the multipart body has two parts named \"urdf\": send the URDF once");
        urdf_text = f.content;
        have = true;
      } else {
        UploadFile u;
        u.path = f.filename.empty() ? field : f.filename;
        fields.push_back(field);
        u.content = f.content;
        files.push_back(std::move(u));
      }
    }
    if (!have) throw Invalid("", "the multipart body has no part named \"urdf\"");
    // Every file is written and fsynced with its folder (~5 ms each), so the number of files is
    // bounded: a body of many empty parts would otherwise hold a thread and use up inodes.
    const std::size_t max_files = call.service.limits().max_upload_files;
    if (files.size() > max_files)
      throw LimitExceeded("", "the upload has " + std::to_string(files.size()) + " mesh files, more than the limit of " +
                                  std::to_string(max_files),
                          "max-upload-files", static_cast<double>(max_files));
    // httplib keeps every part (a multimap): a file sent twice is refused, not last-wins.
    std::set<std::string> file_names;
    for (std::size_t i = 0; i < files.size(); ++i)
      if (!file_names.insert(files[i].path).second)
        throw Invalid("", "two parts of the multipart body carry the file \"" + files[i].path + "\" (part \"" +
                              fields[i] + "\"): send each file once");
  } else if (IsArchive(req.get_header_value("Content-Type"))) {
    UploadArchive(call, name);
    return;
  } else {
    const std::string ct = req.get_header_value("Content-Type");
    if (!ct.empty() && ct.find("xml") == std::string::npos && ct.find("text/plain") == std::string::npos)
      throw ApiError(415, "unsupported-media-type", "unsupported media type",
                     "upload a URDF as application/xml, multipart/form-data with a \"urdf\" part and mesh files, "
                     "or a package as application/gzip (.tar.gz) or application/zip with ?urdf=");
    urdf_text = call.RawBody();
  }
  if (urdf_text.empty()) throw Invalid("", "the URDF is empty");
  RobotPtr r;
  try {
    r = call.service.robots().Upload(name, urdf_text, std::move(files), StrictParam(req), call.client);
  } catch (const urdf::UrdfError& e) {
    throw Invalid("", std::string("invalid URDF: ") + e.what());
  }
  Created(call, r);
}

void DeleteRobot(Call& call) {
  const std::string& name = call.params.at(0);
  // Another key's upload is unknown to this one (Service::MaySee); a bundled robot answers 409.
  const RobotPtr r = call.service.robots().Find(name);
  if (r && r->source != RobotSource::kBundled && !call.service.MaySee(call.client, call.service.robots().OwnerOf(name)))
    throw NotFound("no uploaded robot called \"" + name + "\"");
  call.service.robots().Delete(name);
  call.res.status = 204;
}

json RobotSchemaRef(const Limits&) { return {{"responses", {{"200", JsonOk(Ref("Robot"))}}}}; }

json UploadOperation(const Limits&) {
  return {{"parameters",
           {{{"name", "name"},
             {"in", "query"},
             {"required", true},
             {"schema", {{"type", "string"}, {"pattern", "^[A-Za-z0-9_-][A-Za-z0-9_.-]{0,63}$"}}}}}},
          {"requestBody",
           {{"required", true},
            {"content",
             {{"application/xml", {{"schema", {{"type", "string"}}}}},
              {"application/gzip", {{"schema", {{"type", "string"}, {"format", "binary"}}}}},
              {"application/zip", {{"schema", {{"type", "string"}, {"format", "binary"}}}}},
              {"multipart/form-data",
               {{"schema",
                 {{"type", "object"}, {"properties", {{"urdf", {{"type", "string"}}}}}, {"required", {"urdf"}}}}}}}}}},
          {"responses",
           {{"201", {{"description", "stored"},
                     {"headers", {{"Location", {{"description", "/robots/{name}"}, {"schema", {{"type", "string"}}}}}}},
                     {"content", Content(Ref("Robot"), false)}}},
            {"409", ProblemResponse("the name exists (or is a bundled robot)", {"conflict"})},
            {"415", ProblemResponse("an unsupported Content-Type or mesh format", {"unsupported-media-type", "unsupported-mesh"})},
            {"422", ProblemResponse("a mesh could not be converted",
                                    {"mesh-conversion-failed", "numerical-error"})},
            {"429", ProblemResponse("the client has --max-robots uploads", {"too-many-robots"})},
            {"503", ProblemResponse("the compute deadline passed, memory ran out, or the store failed",
                                    {"timeout", "out-of-memory", "storage", "no-data-dir"})},
            {"507", ProblemResponse("the client's uploads reach --max-robot-store-bytes, or the disk is full",
                                    {"client-robot-store-full", "storage"}, true)}}}};
}

const std::vector<Route>& RobotRoutes() {
  static const std::vector<Route> routes = {
      {"GET", "/robots", ListRobots, "list the robots", "curl BASE/robots",
       [](const Limits&) -> json {
         return {{"responses",
                  {{"200", JsonOk(Obj({{"robots", {{"type", "array"}, {"items", Ref("RobotSummary")}}}}))}}}};
       }},
      {"POST", "/robots", UploadRobot, "upload a URDF (?name=NAME), with meshes as multipart parts",
       "curl -X POST 'BASE/robots?name=gen3&urdf=kortex_description/robots/gen3.urdf' -H 'Content-Type: application/gzip' --data-binary @kortex.tar.gz",
       UploadOperation},
      {"GET", "/robots/{name}", GetRobot, "describe a robot: joints, links, frames, mass, meshes",
       "curl BASE/robots/ur5", RobotSchemaRef},
      {"DELETE", "/robots/{name}", DeleteRobot, "delete an uploaded robot", "curl -X DELETE BASE/robots/my_arm",
       [](const Limits&) -> json {
         return {{"responses",
                  {{"204", {{"description", "deleted"}}},
                   {"409", ProblemResponse("bundled robots cannot be deleted", {"conflict"})},
                   {"503", ProblemResponse("the store failed", {"storage"})}}}};
       }},
      {"GET", "/robots/{name}/urdf", GetRobotUrdf, "the robot's URDF text", "curl BASE/robots/ur5/urdf",
       [](const Limits&) -> json { return {{"responses", {{"200", MediaOk("URDF", "application/xml")}}}}; }},
  };
  return routes;
}

void RobotSchemas(json& schemas, const Limits&) {
  schemas["RobotSummary"] = {{"type", "object"},
                             {"properties", {{"name", {{"type", "string"}}}, {"dof", {{"type", "integer"}}}}}};
  schemas["Robot"] = {
      {"type", "object"},
      {"properties",
       {{"name", {{"type", "string"}}}, {"dof", {{"type", "integer"}}}, {"joints", {{"type", "array"}}},
        {"links", {{"type", "array"}}}, {"frames", {{"type", "array"}}}, {"tip_frame", {{"type", "string"}}},
        {"mass", {{"type", "number"}}}, {"meshes", {{"type", "array"}}}, {"warnings", {{"type", "array"}}}}}};
}

}  // namespace

const EndpointFamily kRobots = {"robots", RobotRoutes, RobotSchemas};

}  // namespace chaindyn::api::endpoints
