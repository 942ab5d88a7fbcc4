#include "core/model.hpp"

#include <algorithm>

namespace chaindyn {

int Model::FindFrame(const std::string& n) const {
  for (size_t k = 0; k < frames.size(); ++k)
    if (frames[k].name == n) return static_cast<int>(k);
  return -1;
}

int Model::FindJoint(const std::string& n) const {
  for (size_t k = 0; k < joints.size(); ++k)
    if (joints[k].name == n) return static_cast<int>(k);
  return -1;
}

int Model::FrameIndex(const std::string& n, const std::string& argument) const {
  const int k = FindFrame(n);
  if (k < 0) throw InvalidArgument(argument, argument + ": robot '" + name + "' has no frame '" + n + "'");
  return k;
}

double Model::TotalMass() const {
  double m = 0;
  for (const auto& I : inertia) m += I.mass;
  return m;
}

bool Model::InSubtree(int i, int j) const {
  while (j > i) j = parent[j];
  return j == i;
}

ModelBuilder::ModelBuilder(std::string robot_name, std::string base_name) {
  model_.name = std::move(robot_name);
  model_.base_name = base_name;
  model_.frames.push_back(Frame{base_name, -1, SE3()});
}

namespace {
void CheckFinite(const SE3& X, const std::string& arg, const std::string& what) {
  if (!X.R.allFinite() || !X.p.allFinite()) throw InvalidArgument(arg, what + " is not finite");
  if ((X.R.transpose() * X.R - Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || X.R.determinant() < 0)
    throw InvalidArgument(arg, what + " is not a rotation");
}
void CheckInertia(const SpatialInertia& I, const std::string& what) {
  if (!std::isfinite(I.mass) || !I.com.allFinite() || !I.inertia_com.allFinite())
    throw InvalidArgument("inertia", what + ": inertia is not finite");
  if (I.mass < 0) throw InvalidArgument("inertia", what + ": mass is negative");
}
}  // namespace

int ModelBuilder::AddBody(const JointSpec& spec, const SpatialInertia& I, const std::string& body_name) {
  const int n = model_.dof();
  if (spec.parent < -1 || spec.parent >= n)
    throw InvalidArgument("parent", "joint '" + spec.name + "': parent body " + std::to_string(spec.parent) +
                                        " does not exist (bodies so far: " + std::to_string(n) + ")");
  if (model_.FindJoint(spec.name) >= 0)
    throw InvalidArgument("name", "joint '" + spec.name + "' is defined twice");
  if (model_.FindFrame(body_name) >= 0)
    throw InvalidArgument("name", "frame '" + body_name + "' is defined twice");
  CheckFinite(spec.origin, "origin", "joint '" + spec.name + "' origin");
  CheckInertia(I, "body '" + body_name + "'");
  if (spec.damping < 0 || !std::isfinite(spec.damping))
    throw InvalidArgument("damping", "joint '" + spec.name + "': damping must be finite and >= 0");
  if (spec.friction < 0 || !std::isfinite(spec.friction))
    throw InvalidArgument("friction", "joint '" + spec.name + "': friction must be finite and >= 0");

  Joint j;
  j.name = spec.name;
  j.type = spec.type;
  j.A = spec.A;
  j.limits = spec.limits;
  j.damping = spec.damping;
  j.friction = spec.friction;
  ClassifyJoint(j);

  model_.joints.push_back(j);
  model_.body_names.push_back(body_name);
  model_.parent.push_back(spec.parent);
  model_.M.push_back(spec.origin);
  model_.inertia.push_back(I);
  model_.frames.push_back(Frame{body_name, n, SE3()});
  return n;
}

int ModelBuilder::AddFrame(const std::string& name, int body, const SE3& placement) {
  if (body < -1 || body >= model_.dof())
    throw InvalidArgument("body", "frame '" + name + "': body " + std::to_string(body) + " does not exist");
  if (model_.FindFrame(name) >= 0) throw InvalidArgument("name", "frame '" + name + "' is defined twice");
  CheckFinite(placement, "placement", "frame '" + name + "' placement");
  model_.frames.push_back(Frame{name, body, placement});
  return static_cast<int>(model_.frames.size()) - 1;
}

void ModelBuilder::AddFixedInertia(int body, const SE3& placement, const SpatialInertia& I) {
  if (body < -1 || body >= model_.dof())
    throw InvalidArgument("body", "fixed inertia: body " + std::to_string(body) + " does not exist");
  CheckInertia(I, "fixed link on body " + std::to_string(body));
  if (body == -1) {  // a link fixed to the root link
    model_.base_inertia = model_.base_inertia + I.Transformed(placement);
    return;
  }
  model_.inertia[body] = model_.inertia[body] + I.Transformed(placement);
}

void ModelBuilder::SetBaseInertia(const SpatialInertia& I) {
  CheckInertia(I, "root link '" + model_.base_name + "'");
  model_.base_inertia = I;
}

Model WithBase(const Model& model, bool floating) {
  Model m = model;
  m.floating = floating;
  return m;
}

int ResolveTipFrame(const Model& model, int tip_frame) {
  const int tip = tip_frame >= 0 ? tip_frame : (model.tip_frame >= 0 ? model.tip_frame : 0);
  if (tip >= static_cast<int>(model.frames.size()) || tip_frame < -1)
    throw InvalidArgument("tip_frame", "tip_frame index " + std::to_string(tip_frame) +
                                           " is out of range (the robot has " + std::to_string(model.frames.size()) +
                                           " frames)");
  return tip;
}

void ModelBuilder::SetTipFrame(const std::string& name) {
  model_.tip_frame = model_.FrameIndex(name, "tip_frame");
  tip_set_ = true;
}

void ModelBuilder::SetGravity(const Vector3d& g) {
  if (!g.allFinite()) throw InvalidArgument("gravity", "gravity is not finite");
  model_.gravity = g;
}

Model ModelBuilder::Build() const {
  Model m = model_;
  const int n = m.dof();
  m.G.clear();
  for (const auto& I : m.inertia) m.G.emplace_back(I);
  m.base_G = BodyInertia(m.base_inertia);
  m.children.assign(n, {});
  m.children_of_base.clear();
  for (int i = 0; i < n; ++i) (m.parent[i] < 0 ? m.children_of_base : m.children[m.parent[i]]).push_back(i);
  if (!tip_set_) {
    // Deepest body of the longest chain; then the last frame attached to it (a tool frame
    // from a merged fixed link, if any), else the body frame itself.
    int best = -1, best_depth = -1;
    std::vector<int> depth(n, 0);
    for (int i = 0; i < n; ++i) {
      depth[i] = m.parent[i] < 0 ? 1 : depth[m.parent[i]] + 1;
      if (depth[i] > best_depth) best_depth = depth[i], best = i;
    }
    m.tip_frame = 0;
    for (size_t k = 0; k < m.frames.size(); ++k)
      if (m.frames[k].body == best) m.tip_frame = static_cast<int>(k);
  }
  return m;
}

Model ModelFromBookLists(const std::vector<Matrix4d>& Mlist, const std::vector<Matrix6d>& Glist,
                         const Matrix6Xd& Slist, const std::string& name) {
  const int n = static_cast<int>(Slist.cols());
  if (static_cast<int>(Glist.size()) != n)
    throw InvalidArgument("Glist", "Glist has " + std::to_string(Glist.size()) + " entries, Slist has " +
                                       std::to_string(n) + " columns");
  if (static_cast<int>(Mlist.size()) != n + 1)
    throw InvalidArgument("Mlist", "Mlist has " + std::to_string(Mlist.size()) + " entries, expected n+1 = " +
                                       std::to_string(n + 1));
  ModelBuilder b(name, "base");
  SE3 M0i;  // M_{0,i}
  for (int i = 0; i < n; ++i) {
    const SE3 Mi(Mlist[i]);
    M0i = M0i * Mi;
    JointSpec spec;
    spec.name = "joint" + std::to_string(i + 1);
    spec.parent = i - 1;
    spec.origin = Mi;
    // A_i = [Ad_{M_{0,i}^-1}] S_i   (book 8.3.2)
    spec.A = M0i.AdInv(Slist.col(i));
    spec.type = spec.A.head<3>().norm() > 1e-9 ? JointType::kRevolute : JointType::kPrismatic;
    b.AddBody(spec, SpatialInertia::FromMatrix(Glist[i]), "link" + std::to_string(i + 1));
  }
  b.AddFrame("tip", n - 1, SE3(Mlist[n]));
  b.SetTipFrame("tip");
  return b.Build();
}

}  // namespace chaindyn
