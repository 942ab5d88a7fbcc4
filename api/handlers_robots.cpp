// chaindyn/api/handlers_robots.cpp — listing, describing, uploading and deleting robots.
#include "api/query.hpp"

#include <httplib.h>  // after Eigen: <resolv.h> defines a macro _res that breaks Eigen

#include <nlohmann/json.hpp>

namespace chaindyn::api {

namespace {

nlohmann::json Finite(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json Summary(const RobotEntry& e) {
  const Model& m = e.robot->model;
  return {{"name", e.name},
          {"dof", m.dof()},
          {"source", RobotSourceName(e.source)},
          {"mass", m.TotalMass()},
          {"tip_frame", m.tip_frame >= 0 ? m.frames[static_cast<std::size_t>(m.tip_frame)].name : ""},
          {"url", "/robots/" + e.name}};
}

nlohmann::json Describe(const RobotEntry& e) {
  const urdf::Robot& r = *e.robot;
  const Model& m = r.model;
  nlohmann::json joints = nlohmann::json::array();
  for (int i = 0; i < m.dof(); ++i) {
    const Joint& j = m.joints[static_cast<std::size_t>(i)];
    const int p = m.parent[static_cast<std::size_t>(i)];
    joints.push_back({{"name", j.name},
                      {"index", i},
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
                      {"friction", j.friction}});
  }
  nlohmann::json links = nlohmann::json::array({m.base_name});
  for (const auto& b : m.body_names) links.push_back(b);
  nlohmann::json frames = nlohmann::json::array();
  for (const auto& f : m.frames)
    frames.push_back({{"name", f.name}, {"body", f.body < 0 ? m.base_name : m.body_names[static_cast<std::size_t>(f.body)]}});
  nlohmann::json meshes = nlohmann::json::array();
  for (const auto& p : r.meshes) meshes.push_back(p.filename().string());
  nlohmann::json d = Summary(e);
  d["base"] = m.base_name;
  d["joints"] = joints;
  d["links"] = links;
  d["frames"] = frames;
  d["gravity"] = {m.gravity.x(), m.gravity.y(), m.gravity.z()};
  d["meshes"] = meshes;
  d["visuals"] = r.visuals.size();
  d["warnings"] = r.warnings;
  d["mass_matrix_singular"] = r.mass_matrix_singular;
  return d;
}

RobotPtr Named(Call& call) {
  RobotPtr r = call.service.robots().Find(call.params.at(0));
  if (!r) throw NotFound("no robot called \"" + call.params[0] + "\" (GET /robots lists them)");
  return r;
}

}  // namespace

namespace handlers {

void ListRobots(Call& call) {
  nlohmann::json list = nlohmann::json::array();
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

void UploadRobot(Call& call) {
  const httplib::Request& req = call.req;
  if (!req.has_param("name")) throw Invalid("", "the robot's name is the query parameter ?name=NAME");
  const std::string name = req.get_param_value("name");
  std::string urdf_text;
  std::vector<UploadFile> files;
  if (req.is_multipart_form_data()) {
    bool have = false;
    for (const auto& [field, f] : req.files) {
      if (field == "urdf") {
        urdf_text = f.content;
        have = true;
      } else {
        UploadFile u;
        u.path = f.filename.empty() ? field : f.filename;
        u.content = f.content;
        files.push_back(std::move(u));
      }
    }
    if (!have) throw Invalid("", "the multipart body has no part named \"urdf\"");
    // Every file is written and fsynced with its folder (1,000 tiny files took 5 s), so a 64 MB
    // body of 500,000 empty parts would hold a thread for minutes and use up inodes.
    const std::size_t max_files = call.service.limits().max_upload_files;
    if (files.size() > max_files)
      throw LimitExceeded("", "the upload has " + std::to_string(files.size()) + " mesh files, more than the limit of " +
                                  std::to_string(max_files),
                          "max-upload-files", static_cast<double>(max_files));
  } else {
    const std::string ct = req.get_header_value("Content-Type");
    if (!ct.empty() && ct.find("xml") == std::string::npos && ct.find("text/plain") == std::string::npos)
      throw ApiError(415, "unsupported-media-type", "unsupported media type",
                     "upload a URDF as application/xml, or multipart/form-data with a \"urdf\" part and mesh files");
    urdf_text = req.body;
  }
  if (urdf_text.empty()) throw Invalid("", "the URDF is empty");
  RobotPtr r;
  try {
    r = call.service.robots().Upload(name, urdf_text, files);
  } catch (const urdf::UrdfError& e) {
    throw Invalid("", std::string("invalid URDF: ") + e.what());
  }
  call.service.metrics().robots_uploaded.fetch_add(1);
  call.res.set_header("Location", "/robots/" + r->name);
  Writer w = call.MakeWriter(4096);
  w.Json(Describe(*r));
  call.Reply(w, 201);
}

void DeleteRobot(Call& call) {
  call.service.robots().Delete(call.params.at(0));
  call.res.status = 204;
}

}  // namespace handlers
}  // namespace chaindyn::api
