// chaindyn/api/wire/query.cpp — the robot and loads of a dynamics query.
#include "api/wire/query.hpp"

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

const Value& BatchStates(Call& call, ObjectReader& top) {
  const Value* states = top.Get("states");
  if (!states || !states->is_array()) throw Invalid("/states", "states must be an array of state objects");
  const Limits& limits = call.service.limits();
  if (states->size > limits.max_batch)
    throw LimitExceeded("/states", "states has " + std::to_string(states->size) + " entries, the limit is " +
                                       std::to_string(limits.max_batch),
                        "max-batch", static_cast<double>(limits.max_batch));
  for (const char* single : {"q", "qd", "qdd", "tau", "target", "q0"})
    if (top.Has(single))
      throw Invalid("/" + std::string(single), std::string("give either \"") + single +
                                                   "\" at the top level or \"states\", not both");
  top.Finish();
  return *states;
}

}  // namespace chaindyn::api
