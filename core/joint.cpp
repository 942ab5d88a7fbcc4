#include "core/joint.hpp"

namespace chaindyn {

const char* JointTypeName(JointType t) {
  switch (t) {
    case JointType::kRevolute: return "revolute";
    case JointType::kContinuous: return "continuous";
    case JointType::kPrismatic: return "prismatic";
  }
  return "unknown";
}

void ClassifyJoint(Joint& j) {
  const std::string where = "joint '" + j.name + "'";
  if (!j.A.allFinite()) throw InvalidArgument("A", where + ": screw axis is not finite");
  const Vector3d w = j.A.head<3>(), v = j.A.tail<3>();
  constexpr double kTiny = 1e-12;
  if (j.type == JointType::kPrismatic) {
    if (w.norm() > kTiny || v.norm() < 1e-9)
      throw InvalidArgument("A", where + ": a prismatic screw axis must be (0, v) with v != 0");
    j.A.head<3>().setZero();
    j.scale = v.norm();
    j.unit = j.A / j.scale;
    j.kind = JointMotionKind::kTranslation;
    return;
  }
  if (w.norm() < 1e-9) throw InvalidArgument("A", where + ": a revolute screw axis needs omega != 0");
  j.scale = w.norm();
  j.unit = j.A / j.scale;
  const Vector3d wn = j.unit.head<3>(), vn = j.unit.tail<3>();
  if (std::abs(wn.dot(vn)) > 1e-9 * std::max(1.0, vn.norm()))
    throw InvalidArgument("A", where + ": a revolute screw axis must have pitch zero (omega . v = 0)");
  if (vn.norm() > kTiny) {
    j.kind = JointMotionKind::kScrew;
    return;
  }
  j.sign = 1;
  j.kind = JointMotionKind::kRotation;
  for (int a = 0; a < 3; ++a) {
    if (wn[a] * wn[a] == 1.0) {  // exactly +-e_a
      j.kind = static_cast<JointMotionKind>(a);
      j.sign = wn[a] > 0 ? 1 : -1;
    }
  }
}

}  // namespace chaindyn
